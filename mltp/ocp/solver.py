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
from mltp.ocp.derivatives import compile_blocks, constraint_jacobian, constraint_residuals, lagrangian_hessian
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
#: duals, and at most PRIMAL_MAX_RESTO_ITER successive restoration iterations; see `Solver.solve`);
#: for a start not solved on this NLP (mapped from another model or resampled from another mesh)
#: "resampled" (warm) and "mapped" (primal) decrease the barrier monotonically, and "pushed" (the
#: mapped options) pushes the start PUSHED_BOUND_PUSH into its bounds. The monotone barrier (the
#: Fiacco-McCormick rule of Waechter and Biegler 2006, sec. 2.1) keeps such a start from being
#: pulled back to a larger barrier by the adaptive rule, which re-chooses it from each iterate's
#: complementarity; from this NLP's own earlier solution the adaptive rule does better (see
#: docs/performance.md).
STARTS = ("cold", "warm", "resampled", "primal", "mapped", "pushed")

#: How far the "pushed" start is pushed into its bounds, for primal and dual variables alike (IPOPT's
#: warm_start_*bound_push). It is for starts that are not yet the optimum of this NLP: the
#: double-track's fine mesh from its continuation mesh, and the multibody's coarse levels
#: (`mltp.strategy.continuation.multibody_start`). At the primal start's 1e-6 their first iterations crawl, the
#: steps cut by the fraction-to-the-boundary rule at variables that sit 1e-6 from their bounds.
#: The multibody's fine mesh keeps the primal start's 1e-6: pushed, a start resampled from the last
#: level is thrown far from the optimum in the first step. The value 1e-2 and both uses were chosen
#: by measurement (see docs/performance.md).
PUSHED_BOUND_PUSH = 1e-2

#: A primal start that falls into IPOPT's restoration phase has left its neighbourhood, and where
#: the restoration leads can depend on the rounding inside MUMPS's BLAS; after this many successive
#: restoration iterations the solve stops, for the cold retry (`mltp.strategy.stage.solve_or_retry_cold`),
#: which reaches the optimum reproducibly (see docs/performance.md).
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
        # the fastest KKT solves on the multibody's meshes that kept both models converging; MUMPS's
        # maximum-weight matching (mumps_permuting_scaling) stays at MUMPS's choice, since turning it
        # off changes the iterates for the worse. MKL PARDISO is not offered: on these KKT matrices
        # it perturbs pivots and reports wrong inertia (see docs/performance.md).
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
    if start in ("primal", "mapped", "pushed"):
        opts["ipopt.max_resto_iter"] = PRIMAL_MAX_RESTO_ITER
    if start in ("resampled", "mapped", "pushed"):
        opts["ipopt.mu_strategy"] = "monotone"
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
        if self._jac_g is not None and self._hess_lag is not None:
            return
        loaded = compile_blocks(pb) if st.compile else None
        if self._jac_g is None:
            self._nlp = dict(pb.nlp, g=constraint_residuals(pb, st.threads, st.compile, loaded))
            self._jac_g = constraint_jacobian(pb, st.threads, st.compile, g=self._nlp["g"], loaded=loaded)
        if self._hess_lag is None:
            self._hess_lag = lagrangian_hessian(pb, st.threads, st.compile, loaded)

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
              mapped: bool = False, progress: Callable[[IterationInfo], None] | None = None) -> SolverOutput:
        """Primal start w0; with lam_g0 (and lam_w0) the warm-start options and the multipliers are used.

        `primal_warm=True` without multipliers takes the warm-start options with zero multipliers:
        for a start close to the optimum but with no duals (the multibody from the mapped
        double-track), IPOPT then keeps the start instead of pushing it 1e-2 into the bounds and
        re-estimating the duals by least squares, whose large, wrong values force heavy Hessian
        regularisation and drive the barrier parameter up (see docs/performance.md). Such a start
        stops after PRIMAL_MAX_RESTO_ITER successive restoration iterations, for the caller to retry
        cold. `mapped` (a start not solved on this NLP, with or without multipliers) keeps the
        barrier monotone; with `pushed` as well (a start still some way from this NLP's optimum: a
        coarser mesh's solution or a mapped one) the start is pushed PUSHED_BOUND_PUSH into its
        bounds, primal and dual."""
        pb = self.problem
        if lam_g0 is not None:
            start = "resampled" if mapped else "warm"
        elif primal_warm:
            start = "pushed" if pushed else "mapped" if mapped else "primal"
        else:
            start = "cold"
        if start in ("primal", "mapped", "pushed"):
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
