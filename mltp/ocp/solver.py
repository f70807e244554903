"""The one place that calls IPOPT (through casadi's nlpsol, exact Hessian, MUMPS by default).

Non-convergence is data, not an exception: `solve` returns IPOPT's return status.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np
import scipy.sparse as sp

from mltp import interrupt
from mltp.ocp.derivatives import constraint_jacobian, constraint_residuals, lagrangian_hessian
from mltp.ocp.linear_solver_runtime import tune_process
from mltp.ocp.settings import SolverSettings
from mltp.ocp.transcription import Transcription

CONVERGED = "converged"


@dataclass(frozen=True)
class IterationInfo:
    iteration: int
    objective: float
    inf_pr: float  # max constraint violation (scaled NLP) at the iterate
    elapsed_s: float


@dataclass
class SolverOutput:
    w: np.ndarray
    lam_w: np.ndarray
    lam_g: np.ndarray
    objective: float
    status: str  # "converged" or IPOPT's return status
    iterations: int
    wall_s: float
    timings: dict = field(default_factory=dict)  # seconds in function evaluations vs the rest
    lam_p: np.ndarray = field(default_factory=lambda: np.zeros(0))  # casadi's lam_p = -d(objective)/dp

    @property
    def converged(self) -> bool:
        return self.status == CONVERGED


class _ProgressCallback(ca.Callback):
    """Forwards each IPOPT iterate to a Python function (the CLI draws the progress)."""

    def __init__(self, n_w: int, n_g: int, n_p: int, lbg, ubg, report: Callable[[IterationInfo], None]):
        ca.Callback.__init__(self)
        self._dims = {"x": n_w, "g": n_g, "p": n_p, "lam_x": n_w, "lam_g": n_g, "lam_p": n_p, "f": 1}
        self._lbg, self._ubg = lbg, ubg
        self._report = report
        self._iteration = 0
        self._t0 = time.perf_counter()
        self.construct("progress", {})

    def restart(self, lbg, ubg) -> None:
        """Count iterations and time from zero again (a kept solver instance, a new solve)."""
        self._lbg, self._ubg = lbg, ubg
        self._iteration = 0
        self._t0 = time.perf_counter()

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._dims[ca.nlpsol_out(i)], 1)

    def eval(self, arg):
        if interrupt.requested():
            return [1]  # non-zero: IPOPT stops with User_Requested_Stop; `solve` then raises KeyboardInterrupt
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        viol = np.maximum(np.maximum(self._lbg - g, g - self._ubg), 0.0)
        self._report(IterationInfo(self._iteration, float(arg[ca.nlpsol_out().index("f")]),
                                   float(viol.max(initial=0.0)), time.perf_counter() - self._t0))
        self._iteration += 1
        return [0]


#: IPOPT's starts: "cold" (barrier 0.1, the start pushed 1e-2 into its bounds, least-squares duals),
#: "warm" (the given primal and dual point, barrier 1e-4), "primal" (the warm options with zero
#: duals, and at most PRIMAL_MAX_RESTO_ITER successive restoration iterations; see `Solver.solve`) and
#: "pushed" (the primal options with the start pushed PUSHED_BOUND_PUSH into its bounds)
STARTS = ("cold", "warm", "primal", "pushed")

#: How far the "pushed" start is pushed into its bounds, for primal and dual variables alike (IPOPT's
#: warm_start_*bound_push). It is for starts that are not yet the optimum of this NLP:
#: - the double-track's fine mesh from its 4 m continuation mesh, at 1 m, the same optimum each time
#:   (to 1e-7 relative): the hill-climb 141 iterations (76-80 s) with the primal start's 1e-6, 97
#:   (50 s) with 1e-3, 75 (36 s) with 1e-2; Mount Panorama s = 2000-4000 m 31 (13.8 s), 82 (40 s)
#:   and 18 (8.1 s);
#: - the multibody's coarse levels (`mltp.pipeline.multibody_start`): from the mapped double-track
#:   on Panorama's 2 m level, 53 iterations instead of 90 (1e-6), the same optimum (46.468348), the
#:   hill-climb's 58 instead of 61; at 1e-6 the first iterations crawl, alpha_pr 3e-5 to 4e-2, cut
#:   by the fraction-to-the-boundary rule at variables that sit 1e-6 from their bounds.
#: The multibody's fine mesh keeps 1e-6: its start resampled from the 2 m level, pushed, sent the
#: hill-climb's 1 m mesh to an objective of 53.5 and a barrier of 10^1.5 in its first step, and it
#: was still at inf_pr 29 after 75 iterations (288 s), stopped soon after; at 1e-6 it took 79 in all.
#: With the 25 N m torque split, from the same 2 m solutions: Panorama 48 iterations at 1e-6, 39 at
#: 1e-2, 147 at 1e-4; the hill-climb 54 at 1e-6, 99 at 1e-2 (the same optima).
PUSHED_BOUND_PUSH = 1e-2

#: A primal start that falls into IPOPT's restoration phase has left its neighbourhood: on the closed
#: skidpad lap of the multibody at N = 40 the mapped double-track did so at iteration 5 and spent 210
#: iterations there, 380 in all, and ended in either the steady optimum (4.7030 s) or a non-steady
#: one (4.7134 s) depending on the rounding inside MUMPS's BLAS; stopped after this many, the cold
#: retry (`mltp.pipeline._solve_or_retry_cold`) converges to the steady one, 28 iterations in all
#: (16 + 12), with one BLAS thread and with two.
PRIMAL_MAX_RESTO_ITER = 10


def ipopt_options(settings: SolverSettings, start: str) -> dict:
    """casadi's nlpsol options for IPOPT from the settings, for one of the `STARTS`."""
    if start not in STARTS:
        raise ValueError(f"start: expected one of {STARTS}, got {start!r}")
    opts = {
        "ipopt.linear_solver": settings.linear_solver,
        "ipopt.hessian_approximation": "exact",
        "ipopt.max_iter": settings.max_iter,
        "ipopt.tol": settings.tol,
        "ipopt.acceptable_tol": settings.acceptable_tol,
        "ipopt.max_wall_time": settings.max_wall_time,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.mu_strategy": "adaptive",
        "ipopt.nlp_scaling_method": "gradient-based",
        "print_time": False,
    }
    if settings.linear_solver == "mumps":
        # quasi-dense approximate minimum degree ordering (ICNTL(7) = 6) with a pivot tolerance of 1e-3:
        # on the multibody at 1 m on Mount Panorama, 6 iterations from one start spent 40 s in the KKT
        # solves with MUMPS's own choice (METIS) and IPOPT's pivot tolerance 1e-6, 24 s with METIS and
        # 1e-4, 10 s with this. The ordering at 1e-6 left the double-track on the short sector at N = 80
        # at 3,000 iterations (72 with METIS, 71 with this); at 1e-4 a warm-started multibody at N = 40
        # in test_sensitivity ended Infeasible_Problem_Detected. Over 10 iterations from the 2 m level's
        # solution (KKT wall, one run each, or the median of three): AMD (0) 15.4 s, AMF (2) 24.7, PORD
        # (4) 19.7, METIS (5) 19.3, this 15.0 (of 3); without MUMPS's maximum-weight matching
        # (mumps_permuting_scaling = 0) 12.1 s (of 3), but end to end that changed the iterates enough to
        # take the Panorama 2 m level 53 iterations instead of 35 (184 s against 159 s in all, the same
        # hour) and the hill-climb's 2 m level past 150 instead of 110, so it is left at MUMPS's choice.
        # MKL PARDISO instead (PyPI `mkl`, loaded through IPOPT's `pardisolib` by a shim to the
        # pardiso-project calling convention, not kept): 0.42-0.68 s per numerical factorization of the
        # hill-climb's 1 m KKT pattern (310,957 rows, 21-26 M factor entries), but 26-53 perturbed pivots
        # each time despite its matching and scaling, and on the demo's KKT matrices wrong inertia and
        # back-solves with relative residuals up to 91; IPOPT with it stopped on the demo's coarse mesh
        # after 3,164 iterations (Invalid_Number_Detected).
        opts["ipopt.mumps_pivot_order"] = 6
        opts["ipopt.mumps_pivtol"] = 1e-3
    if start != "cold":
        opts.update({
            "ipopt.warm_start_init_point": "yes",
            "ipopt.mu_init": 1e-4,
            "ipopt.warm_start_bound_push": 1e-6,
            "ipopt.warm_start_slack_bound_push": 1e-6,
            "ipopt.warm_start_mult_bound_push": 1e-6,
        })
    if start in ("primal", "pushed"):
        opts["ipopt.max_resto_iter"] = PRIMAL_MAX_RESTO_ITER
    if start == "pushed":
        opts.update({f"ipopt.warm_start_{k}bound_push": PUSHED_BOUND_PUSH for k in ("", "slack_", "mult_")})
    opts.update({f"ipopt.{k}": v for k, v in settings.extra_options.items()})
    return opts


class Solver:
    """IPOPT for one NLP, built once and re-solved for any start point and parameter vector p.

    `problem` is a `Transcription` or any object with its `nlp`, `lbw`, `ubw`, `lbg`, `ubg` (read at
    every solve, so bounds may be changed in between); `jac_g` and `hess_lag` are the exact
    derivative Functions nlpsol takes (default: the transcription's block-assembled ones, and then its
    g is assembled from the same, compiled, blocks: `constraint_residuals`). Each of the
    `STARTS` needs its own nlpsol instance; each is built on first use and kept.
    """

    def __init__(self, problem, settings: SolverSettings, *, jac_g: ca.Function | None = None,
                 hess_lag: ca.Function | None = None):
        self.problem = problem
        self.settings = settings
        self._jac_g = jac_g
        self._hess_lag = hess_lag
        self._nlp = problem.nlp  # with a transcription's g assembled from its (compiled) blocks
        self._instances: dict[str, tuple] = {}
        self._grad_f: ca.Function | None = None

    def _derivatives(self) -> None:
        pb, st = self.problem, self.settings
        if self._jac_g is None:
            self._nlp = dict(pb.nlp, g=constraint_residuals(pb, st.threads, st.compile))
            self._jac_g = constraint_jacobian(pb, st.threads, st.compile, g=self._nlp["g"])
        if self._hess_lag is None:
            self._hess_lag = lagrangian_hessian(pb, st.threads, st.compile)

    def jacobian(self, w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, sp.csc_matrix]:
        """The residuals g(w, p) and their Jacobian, from the `jac_g` Function IPOPT uses."""
        self._derivatives()
        g, J = self._jac_g(w, p)
        return np.asarray(g).ravel(), J.sparse()

    def objective_gradient(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """grad f(w, p), the objective's gradient (with `jacobian`, the Lagrangian's gradient
        grad f + J^T lam_g + lam_w in casadi's sign convention)."""
        if self._grad_f is None:
            nlp = self.problem.nlp
            self._grad_f = ca.Function("grad_f", [nlp["x"], nlp["p"]], [ca.gradient(nlp["f"], nlp["x"])])
        return np.asarray(self._grad_f(w, p)).ravel()

    def _instance(self, start: str):
        if start not in self._instances:
            tune_process()
            pb, st = self.problem, self.settings
            self._derivatives()
            opts = ipopt_options(st, start)
            opts["jac_g"], opts["hess_lag"] = self._jac_g, self._hess_lag
            forward = _Forward()
            callback = _ProgressCallback(len(pb.lbw), len(pb.lbg), pb.nlp["p"].numel(), pb.lbg, pb.ubg, forward)
            opts["iteration_callback"] = callback
            self._instances[start] = (ca.nlpsol("mltp", "ipopt", self._nlp, opts), callback, forward)
        return self._instances[start]

    def solve(self, w0: np.ndarray, p: np.ndarray, *, lam_w0: np.ndarray | None = None,
              lam_g0: np.ndarray | None = None, primal_warm: bool = False, pushed: bool = False,
              progress: Callable[[IterationInfo], None] | None = None) -> SolverOutput:
        """Primal start w0; with lam_g0 (and lam_w0) the warm-start options and the multipliers are used.

        `primal_warm=True` without multipliers takes the warm-start options with zero multipliers:
        for a start close to the optimum but with no duals (the multibody from the mapped
        double-track), IPOPT then keeps the start instead of pushing it 1e-2 into the bounds and
        re-estimating the duals by least squares, whose large, wrong values needed Hessian
        regularisation of 1e3-1e4 and drove the barrier parameter up to 1e2 (measured on Mount
        Panorama at 5 m: 76 iterations instead of 497). Such a start stops after PRIMAL_MAX_RESTO_ITER
        successive restoration iterations, for the caller to retry cold. With `pushed` as well (a
        start still some way from this NLP's optimum: a coarser mesh's solution or a mapped one) the
        start is pushed PUSHED_BOUND_PUSH into its bounds, primal and dual."""
        pb = self.problem
        if lam_g0 is not None:
            start = "warm"
        elif primal_warm:
            start = "pushed" if pushed else "primal"
        else:
            start = "cold"
        if start in ("primal", "pushed"):
            lam_g0 = np.zeros(len(pb.lbg))
        solver, callback, forward = self._instance(start)
        callback.restart(pb.lbg, pb.ubg)
        forward.target = progress
        args = {"x0": w0, "p": p, "lbx": pb.lbw, "ubx": pb.ubw, "lbg": pb.lbg, "ubg": pb.ubg}
        if start != "cold":
            args["lam_g0"] = lam_g0
            args["lam_x0"] = lam_w0 if lam_w0 is not None else np.zeros(len(pb.lbw))
        t0 = time.perf_counter()
        try:
            with interrupt.deferred():
                sol = solver(**args)
        finally:
            forward.target = None
        wall = time.perf_counter() - t0
        stats = solver.stats()
        status = CONVERGED if stats.get("return_status") == "Solve_Succeeded" else str(stats.get("return_status"))
        timings = {k[len("t_wall_"):]: float(v) for k, v in stats.items() if k.startswith("t_wall_")}
        return SolverOutput(
            w=np.asarray(sol["x"]).ravel(), lam_w=np.asarray(sol["lam_x"]).ravel(),
            lam_g=np.asarray(sol["lam_g"]).ravel(), objective=float(sol["f"]), status=status,
            iterations=int(stats.get("iter_count", 0)), wall_s=wall, timings=timings,
            lam_p=np.asarray(sol["lam_p"]).ravel(),
        )


class _Forward:
    """The progress target of a kept solver instance, set for the duration of one solve."""

    def __init__(self):
        self.target: Callable[[IterationInfo], None] | None = None

    def __call__(self, info: IterationInfo) -> None:
        if self.target is not None:
            self.target(info)


def solve(tr: Transcription, w0: np.ndarray, p: np.ndarray, settings: SolverSettings, *,
          lam_w0: np.ndarray | None = None, lam_g0: np.ndarray | None = None, primal_warm: bool = False,
          progress: Callable[[IterationInfo], None] | None = None) -> SolverOutput:
    """One solve with a solver built for it (see `Solver` to re-solve without rebuilding)."""
    return Solver(tr, settings).solve(w0, p, lam_w0=lam_w0, lam_g0=lam_g0, primal_warm=primal_warm,
                                      progress=progress)
