"""Benchmark: IPOPT with MUMPS (what mltp uses) against fatrop, the Riccati-based interior-point
solver for optimal control problems that ships with casadi, on a synthetic collocation OCP with the
multibody's stage dimensions.

Why: MUMPS is about 70 % of the multibody's final 1 m solve (`bench_aba.py`), and a solver that
exploits the stage structure is the obvious candidate to replace it. fatrop needs the NLP in stage
order with explicit gap-closing constraints x_{k+1} = F(x_k, u_k), so a Radau interval becomes one
stage whose "controls" are the 2 inputs, the 2 x 24 interior collocation states and the 24-state end
point (74 per stage), with the 72 collocation equations as stage equality constraints. That is the
form a fatrop port of `mltp.ocp.transcription` would take; this script measures what it would buy
per iteration before anyone writes it.

The OCP: x' = -x + tanh(A x) / 2 + B u + 0.1 sin(x) (u_1 + u_2) (damped), A and B random (seed 0),
24 states, 2 inputs in [-1, 1], Radau IIA degree 3 on a fixed step, x_0 = 0.5, cost
sum |x_k|^2 + 0.1 |u_k|^2. Both solvers
get the same NLP (same variables, the same constraint rows, the same start); the time is the
solver call alone (building the NLP and the solver is not counted), after
`mltp.ocp.linear_solver_runtime.tune_process()` as in every mltp solve.
Measured here (2 cores), 500 stages (49,024 variables), the same objective: IPOPT 10 iterations,
0.76 s each; fatrop 11, 0.59 s each (1.3x per iteration, 1.16x in all). At 2,000 stages (the
multibody's 1 m mesh), with the MUMPS options only (before this script took mltp's), IPOPT took
3.15 s per iteration; the fatrop process was killed by the system before it printed a result.
Prints one line per solver:
BENCH solver=S stages=N variables=NV constraints=NG iterations=K wall_s=T per_iteration_s=t status=S
Usage: python benchmarks/bench_stage_solvers.py [--stages 500] [--solvers ipopt,fatrop]
"""
from __future__ import annotations

import argparse
import sys
import time

import casadi as ca
import numpy as np

from mltp.ocp.collocation import collocation
from mltp.ocp.linear_solver_runtime import tune_process
from mltp.ocp.settings import SolverSettings
from mltp.ocp.solver import ipopt_options

NX, NU, DEGREE, STEP = 24, 2, 3, 0.05


def stage_ocp(n_stages: int) -> tuple[dict, np.ndarray, np.ndarray, list[bool]]:
    """The NLP in stage order: w = (x_0, v_0, x_1, v_1, ..., x_N) with v_k = (u_k, interior collocation
    states, end point); g = (x_0 - 0.5, then per stage: x_{k+1} - end point, the collocation
    equations, u_k). Returns the nlp dict, lbg, ubg and which rows are equalities."""
    rng = np.random.default_rng(0)
    A = ca.DM(rng.normal(size=(NX, NX)) / np.sqrt(NX))
    B = ca.DM(rng.normal(size=(NX, NU)))
    col = collocation("radau", DEGREE)
    nv = NU + NX * DEGREE
    w, g, lbg, ubg = [], [], [], []

    def row(expr, lo: float, hi: float) -> None:
        g.append(expr)
        lbg.extend([lo] * expr.numel())
        ubg.extend([hi] * expr.numel())

    x = [ca.SX.sym(f"x{k}", NX) for k in range(n_stages + 1)]
    cost = 0
    row(x[0] - 0.5, 0.0, 0.0)
    for k in range(n_stages):
        v = ca.SX.sym(f"v{k}", nv)
        w += [x[k], v]
        u = v[:NU]
        pts = [x[k]] + [v[NU + NX * j:NU + NX * (j + 1)] for j in range(DEGREE)]
        row(x[k + 1] - pts[-1], 0.0, 0.0)
        for j in range(1, DEGREE + 1):
            slope = sum(col.C[r, j] * pts[r] for r in range(DEGREE + 1))
            f = -pts[j] + 0.5 * ca.tanh(A @ pts[j]) + B @ u + 0.1 * ca.sin(pts[j]) * (u[0] + u[1])
            row(slope - STEP * f, 0.0, 0.0)
        row(u, -1.0, 1.0)
        cost += ca.sumsqr(x[k]) + 0.1 * ca.sumsqr(u)
    w.append(x[n_stages])
    cost += ca.sumsqr(x[n_stages])
    lbg, ubg = np.array(lbg), np.array(ubg)
    return {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*g)}, lbg, ubg, list(lbg == ubg)


def solver_options(name: str, equality: list[bool]) -> dict:
    """IPOPT: mltp's own cold-start options (`mltp.ocp.solver.ipopt_options`, default settings);
    fatrop: its automatic stage-structure detection with the same iteration limit."""
    settings = SolverSettings()
    if name == "ipopt":
        return ipopt_options(settings, "cold")
    if name == "fatrop":
        return {"structure_detection": "auto", "equality": equality, "print_time": False,
                "fatrop.max_iter": settings.max_iter, "fatrop.print_level": 0}
    raise ValueError(f"unknown solver {name!r}: expected ipopt or fatrop")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--stages", type=int, default=500)
    ap.add_argument("--solvers", default="ipopt,fatrop")
    args = ap.parse_args()
    tune_process()
    nlp, lbg, ubg, equality = stage_ocp(args.stages)
    n_w = nlp["x"].numel()
    failed = False
    for name in args.solvers.split(","):
        if not ca.has_nlpsol(name):
            print(f"note: this casadi has no {name}, skipped", file=sys.stderr)
            continue
        solver = ca.nlpsol(name, name, nlp, solver_options(name, equality))
        t0 = time.perf_counter()
        res = solver(x0=np.zeros(n_w), lbg=lbg, ubg=ubg)
        wall = time.perf_counter() - t0
        st = solver.stats()
        its = st.get("iter_count", 0)
        print(f"BENCH solver={name} stages={args.stages} variables={n_w} constraints={len(lbg)} iterations={its} "
              f"wall_s={wall:.2f} per_iteration_s={wall / max(its, 1):.3f} status={st['return_status']} "
              f"objective={float(res['f']):.8g}", flush=True)
        failed |= not st.get("success", False)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
