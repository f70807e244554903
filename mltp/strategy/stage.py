"""One NLP solved on one mesh from a start: the start vector (projected where it was not solved on
this mesh), multipliers resampled from another mesh where they are nearly stationary, and a cold
retry when a primal warm start fails. The step that every solve of `mltp.pipeline` and every
level of `mltp.strategy.continuation` is made of."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

import numpy as np

from mltp.ocp.projection import Projection, project_states
from mltp.ocp.settings import RunSettings
from mltp.ocp.solver import CONVERGED, IterationInfo, Solver, SolverOutput
from mltp.ocp.transcription import Trajectory, Transcription, transcribe
from mltp.ocp.violation import RowViolation, worst_rows
from mltp.ocp.warmstart import resample_multipliers
from mltp.track.frames import TrackFrames
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.params import CarParams
from mltp.vehicle.scales import car_scales

Progress = Callable[[str, IterationInfo], None]

#: solve statuses after which `solve_stage` does not retry: solved, or out of wall time
NO_RETRY = (CONVERGED, "Solved_To_Acceptable_Level", "Maximum_WallTime_Exceeded")


@dataclass
class StageOutput:
    tr: Transcription
    out: SolverOutput
    traj: Trajectory
    first_try: tuple[str, int] | None = None  # (status, iterations) of a failed first try (`solve_stage`)
    projection: Projection | None = None  # of a start not solved on this mesh (`start_vector`)
    dual_start: dict | None = None  # the multipliers resampled from another mesh (`start_multipliers`)
    worst: list[RowViolation] = dataclasses.field(default_factory=list)  # a failed solve's largest violations


def transcribe_stage(model: VehicleModel, car: CarParams, frames: TrackFrames, settings: RunSettings) -> Transcription:
    """The NLP of `model` on `frames`, interval durations scaled by one interval at the car's speed scale."""
    h_scale = float(np.mean(np.diff(frames.s))) / car_scales(car).speed  # an interval at the car's speed scale
    return transcribe(model, frames, settings.mesh, settings.start, settings.objective, car.half_width, h_scale,
                      settings.solver.threads)


def solve_stage(model, car, frames, settings, guess: Trajectory, p, stage: str, progress: Progress | None,
           primal_warm: bool = False, project: bool = False, pushed: bool = False,
           source: StageOutput | None = None, mapped: bool = False) -> StageOutput:
    """One NLP solved from `guess`. A primal warm start (`Solver.solve(primal_warm=True)`) that fails
    is retried once from the same guess with the cold-start options (barrier 0.1, the start pushed
    into its bounds), unless it ran out of wall time: a primal start that has left its
    neighbourhood (stopped in the restoration phase, `mltp.ocp.solver.PRIMAL_MAX_RESTO_ITER`) is
    better restarted cold than continued (see docs/performance.md). The iterations reported are
    both tries' (`first_try` keeps the failed one's status and count).
    With `project`, the guess is projected first (`start_vector`); `mapped` (a guess not solved on
    this NLP) takes the mapped start options (`Solver.solve(mapped=True)`); `pushed` (a start some way from
    this NLP's optimum) takes the primal start with `Solver.solve(pushed=True)`. `source`, the stage
    on another mesh that `guess` was resampled from, may start the multipliers too (`start_multipliers`)."""
    tr = transcribe_stage(model, car, frames, settings)
    report = None if progress is None else (lambda info: progress(stage, info))
    solver = Solver(tr, settings.solver)
    w0, projection = start_vector(tr, solver, guess, p, project)
    duals, dual_start = start_multipliers(tr, solver, w0, p, source) if primal_warm else (None, None)
    out, first_try = solve_or_retry_cold(solve_from(solver, w0, p, duals, pushed, report, mapped),
                                         primal_warm)
    worst = [] if out.converged else worst_rows(tr, solver.jacobian(out.w, p)[0])
    return StageOutput(tr, out, tr.unpack(out.w), first_try, projection, dual_start, worst)


def solve_from(solver: Solver, w0: np.ndarray, p: np.ndarray, duals: tuple[np.ndarray, np.ndarray] | None,
                pushed: bool, report, mapped: bool) -> Callable[[bool], SolverOutput]:
    """`solve_once(warm)` for `solve_or_retry_cold`: a warm try starts from w0 and `duals` (lam_w,
    lam_g) where given, else primal only (`mapped`: a start not solved on this NLP, see
    `mltp.ocp.solver.STARTS`); the other try is the cold start."""
    def solve_once(warm: bool) -> SolverOutput:
        if warm and duals is not None:
            return solver.solve(w0, p, lam_w0=duals[0], lam_g0=duals[1], mapped=mapped, progress=report)
        return solver.solve(w0, p, primal_warm=warm, pushed=pushed, mapped=mapped, progress=report)
    return solve_once


#: `start_multipliers` keeps the resampled multipliers when their Lagrangian gradient at the start is
#: at most this many times the objective's (the zero multipliers')
DUAL_START_RATIO = 10.0


def start_multipliers(tr: Transcription, solver: Solver, w0: np.ndarray, p: np.ndarray,
                      source: StageOutput | None) -> tuple[tuple[np.ndarray, np.ndarray] | None, dict | None]:
    """The multipliers of `source` (a solution on another mesh) resampled onto `tr`
    (`mltp.ocp.warmstart.resample_multipliers`) for a warm start (`Solver.solve` with lam_g0), if
    they are nearly stationary at w0; else None (the primal start keeps zero multipliers). Returns
    them and the facts: the ratio of the two Lagrangian gradients and whether they were kept.

    The ratio test (DUAL_START_RATIO) keeps multipliers that save iterations and rejects those far
    from stationary, such as sign-alternating multipliers of a sawtoothed coarse solution, with
    which IPOPT regularises the Hessian heavily and raises the barrier (see docs/performance.md)."""
    if source is None:
        return None, None
    lam_w, lam_g = resample_multipliers(source.tr, source.out.lam_w, source.out.lam_g, tr)
    grad_f = solver.objective_gradient(w0, p)
    _, J = solver.jacobian(w0, p)
    ratio = np.max(np.abs(grad_f + J.T @ lam_g + lam_w)) / max(np.max(np.abs(grad_f)), 1e-300)
    kept = ratio <= DUAL_START_RATIO
    return ((lam_w, lam_g) if kept else None), {"start_multipliers": "resampled" if kept else "zero",
                                                "start_multiplier_ratio": float(ratio)}


def start_vector(tr: Transcription, solver: Solver, guess: Trajectory, p: np.ndarray,
                 project: bool) -> tuple[np.ndarray, Projection | None]:
    """The NLP start of `guess`. With `project` (a guess not solved on this mesh: mapped from the
    double-track, or resampled from another mesh) and the solver setting `project_start`, the
    model's vertical subsystem (`VehicleModel.vertical_states`) is re-solved on its collocation
    equations first (`mltp.ocp.projection`): the mapping balances it point by point, not along the
    mesh, and interpolation does not keep its stiff dynamics either.

    Off by default: it changes IPOPT's path more than the work, helping on some tracks and leading
    to a slower path on others (see docs/performance.md)."""
    w0 = tr.pack(guess)
    if not project or not solver.settings.project_start or not tr.model.vertical_states:
        return w0, None
    return project_states(tr, w0, p, solver.jacobian, tr.model.vertical_states)


def solve_or_retry_cold(solve_once: Callable[[bool], SolverOutput],
                         primal_warm: bool) -> tuple[SolverOutput, tuple[str, int] | None]:
    """`solve_once(primal_warm)`, and when a primal warm start fails (see `solve_stage`), `solve_once(False)`."""
    out = solve_once(primal_warm)
    if not primal_warm or out.status in NO_RETRY:
        return out, None
    first_try = (out.status, out.iterations)
    out = solve_once(False)
    return dataclasses.replace(out, iterations=out.iterations + first_try[1]), first_try


def first_try_attrs(stage: StageOutput) -> dict:
    if stage.first_try is None:
        return {}
    return {"first_try_status": stage.first_try[0], "first_try_iterations": stage.first_try[1]}


def violation_attrs(worst: list[RowViolation]) -> dict:
    """Where a failed solve's constraint violation is largest: arc length, row kind and name, size."""
    if not worst:
        return {}
    w = worst[0]
    return {"worst_violation_s": w.s, "worst_violation_row": f"{w.kind} {w.name}", "worst_violation": w.violation}


def projection_attrs(projection: Projection | None) -> dict:
    """A start's projection (`start_vector`): the vertical subsystem's largest collocation residual
    before and after, and the Newton iterations."""
    if projection is None:
        return {}
    return {"start_residual": projection.residual_before,
            "start_residual_projected": projection.residual_after,
            "start_projection_iterations": projection.iterations}


def stage_attrs(stage: StageOutput) -> dict:
    """How a stage was started and, if it failed, where: the result's attributes (DESIGN.md sec. 1.2)."""
    return {**first_try_attrs(stage), **projection_attrs(stage.projection), **(stage.dual_start or {}),
            **violation_attrs(stage.worst)}
