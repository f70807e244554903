"""Solve one case: mesh -> double-track -> (multibody warm-started from it) -> result.

The double-track NLP is solved on the configured track-frame mesh. With `solver.continuation`
(the default; meshes of COARSE_FACTOR * COARSE_MIN_INTERVALS intervals or more) a mesh with a
quarter of the intervals is solved first from the quasi-steady guess, and its solution, resampled
in arc length, starts the fine mesh: primal and dual where its multipliers, resampled too, are
nearly stationary there (`start_multipliers`), else as a primal warm start pushed 1e-2 into its
bounds (`mltp.ocp.solver.PUSHED_BOUND_PUSH`). Continuation is the default because it usually reaches
the same optimum in fewer iterations than a cold start on the fine mesh, though not on every case
(see docs/performance.md). Otherwise the quasi-steady guess starts the configured mesh.
`--warm-start FILE.h5` resamples an earlier solution instead.

`--model aba` solves the double-track first, maps its solution node by node onto the multibody
model's initial guess (`mltp.ocp.model_mapping.dt_to_aba`: chassis pose and twist, static suspension
travel, wheel speeds) and solves the multibody NLP on the same mesh; both land in the result. On
meshes finer than `solver.multibody_coarse_spacing_m` the mapping starts a coarser mesh and the
multibody climbs a ladder of meshes, each with twice the intervals (`multibody_start`), each mesh
after the first started from the one before, primal and, where `start_multipliers` keeps them,
dual. With `--warm-start FILE.h5` the double-track starts from the file's /dt and the multibody
from its /aba when the file has one on the same mesh (else from the mapping).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from mltp import driveability
from mltp.config import LoadedRun
from mltp.config.build import build_suspension
from mltp.config.errors import InputError, Problem
from mltp.resources import check_memory
from mltp.ocp.model_mapping import dt_to_aba
from mltp.ocp.projection import Projection, project_states
from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.settings import RunSettings
from mltp.ocp.sensitivity import envelope_sensitivities, parameter_index, parameter_nlp
from mltp.ocp.solver import CONVERGED, IterationInfo, Solver, SolverOutput
from mltp.ocp.transcription import Trajectory, Transcription, transcribe
from mltp.ocp.violation import RowViolation, worst_rows
from mltp.ocp.warmstart import cold_trajectory, resample, resample_multipliers
from mltp.results.h5io import read_trajectory
from mltp.results.result import Channel, ModelResult, SolveResult
from mltp.track.frames import TrackFrames
from mltp.track.mesh import place_nodes
from mltp.track.ribbon import Ribbon
from mltp.vehicle import double_track, multibody_model
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams
from mltp.vehicle.scales import car_scales

COARSE_FACTOR = 4  # continuation: the coarse mesh has N / COARSE_FACTOR intervals
COARSE_MIN_INTERVALS = 40
#: the continuation's coarse mesh only starts the fine one: its control-rate weights are this many times
#: the run's, to damp the interval-to-interval sawtooth that constant controls on long intervals admit
COARSE_RATE_WEIGHT_FACTOR = 10.0
MODELS = ("dt", "aba")

Progress = Callable[[str, IterationInfo], None]


#: solve statuses after which `_stage` does not retry: solved, or out of wall time
NO_RETRY = (CONVERGED, "Solved_To_Acceptable_Level", "Maximum_WallTime_Exceeded")


@dataclass
class StageOutput:
    tr: Transcription
    out: SolverOutput
    traj: Trajectory
    first_try: tuple[str, int] | None = None  # (status, iterations) of a failed first try (`_stage`)
    projection: Projection | None = None  # of a start not solved on this mesh (`start_vector`)
    dual_start: dict | None = None  # the multipliers resampled from another mesh (`start_multipliers`)
    worst: list[RowViolation] = dataclasses.field(default_factory=list)  # a failed solve's largest violations


def mesh_frames(run: LoadedRun, nodes: int | None = None) -> TrackFrames:
    mesh = run.settings.mesh
    if nodes is not None:
        s = place_nodes(run.ribbon, nodes=nodes, placement=mesh.placement, curvature_weight=mesh.curvature_weight)
    else:
        s = place_nodes(run.ribbon, nodes=mesh.nodes, spacing=mesh.spacing, placement=mesh.placement,
                        curvature_weight=mesh.curvature_weight)
    return run.ribbon.frames(s)


def _transcribe(model: VehicleModel, car: CarParams, frames: TrackFrames, settings: RunSettings) -> Transcription:
    h_scale = float(np.mean(np.diff(frames.s))) / car_scales(car).speed  # an interval at the car's speed scale
    return transcribe(model, frames, settings.mesh, settings.start, settings.objective, car.half_width, h_scale,
                      settings.solver.threads)


def _stage(model, car, frames, settings, guess: Trajectory, p, stage: str, progress: Progress | None,
           primal_warm: bool = False, project: bool = False, pushed: bool = False,
           source: StageOutput | None = None) -> StageOutput:
    """One NLP solved from `guess`. A primal warm start (`Solver.solve(primal_warm=True)`) that fails
    is retried once from the same guess with the cold-start options (barrier 0.1, the start pushed
    into its bounds), unless it ran out of wall time: a primal start that has left its
    neighbourhood (stopped in the restoration phase, `mltp.ocp.solver.PRIMAL_MAX_RESTO_ITER`) is
    better restarted cold than continued (see docs/performance.md). The iterations reported are
    both tries' (`first_try` keeps the failed one's status and count).
    With `project`, the guess is projected first (`start_vector`); `pushed` (a start some way from
    this NLP's optimum) takes the primal start with `Solver.solve(pushed=True)`. `source`, the stage
    on another mesh that `guess` was resampled from, may start the multipliers too (`start_multipliers`)."""
    tr = _transcribe(model, car, frames, settings)
    report = None if progress is None else (lambda info: progress(stage, info))
    solver = Solver(tr, settings.solver)
    w0, projection = start_vector(tr, solver, guess, p, project)
    duals, dual_start = start_multipliers(tr, solver, w0, p, source) if primal_warm else (None, None)
    out, first_try = _solve_or_retry_cold(_solve_from(solver, w0, p, duals, pushed, report), primal_warm)
    worst = [] if out.converged else worst_rows(tr, solver.jacobian(out.w, p)[0])
    return StageOutput(tr, out, tr.unpack(out.w), first_try, projection, dual_start, worst)


def _solve_from(solver: Solver, w0: np.ndarray, p: np.ndarray, duals: tuple[np.ndarray, np.ndarray] | None,
                pushed: bool, report) -> Callable[[bool], SolverOutput]:
    """`solve_once(warm)` for `_solve_or_retry_cold`: a warm try starts from w0 and `duals` (lam_w,
    lam_g) where given, else primal only; the other try is the cold start."""
    def solve_once(warm: bool) -> SolverOutput:
        if warm and duals is not None:
            return solver.solve(w0, p, lam_w0=duals[0], lam_g0=duals[1], progress=report)
        return solver.solve(w0, p, primal_warm=warm, pushed=pushed, progress=report)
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


def _solve_or_retry_cold(solve_once: Callable[[bool], SolverOutput],
                         primal_warm: bool) -> tuple[SolverOutput, tuple[str, int] | None]:
    """`solve_once(primal_warm)`, and when a primal warm start fails (see `_stage`), `solve_once(False)`."""
    out = solve_once(primal_warm)
    if not primal_warm or out.status in NO_RETRY:
        return out, None
    first_try = (out.status, out.iterations)
    out = solve_once(False)
    return dataclasses.replace(out, iterations=out.iterations + first_try[1]), first_try


def solve_model(model: VehicleModel, car: CarParams, ribbon: Ribbon, frames: TrackFrames, settings: RunSettings,
                p: np.ndarray, *, warm: tuple[Trajectory, np.ndarray, Collocation] | None = None,
                progress: Progress | None = None) -> tuple[StageOutput, dict]:
    """Solve `model` on `frames`; returns the fine-mesh stage and facts about the start."""
    col = collocation(settings.mesh.scheme, settings.mesh.degree)
    info = {"coarse_iterations": 0, "coarse_nodes": 0}
    v0 = settings.start.speed
    primal_warm = False
    coarse = None
    if warm is not None:
        traj, s_old, col_old = warm
        guess = resample(traj, s_old, col_old, frames.s, col)
    elif settings.solver.continuation and frames.n_intervals >= COARSE_FACTOR * COARSE_MIN_INTERVALS:
        n_coarse = frames.n_intervals // COARSE_FACTOR
        s_coarse = np.interp(np.linspace(0, frames.n_intervals, n_coarse + 1),
                             np.arange(frames.n_intervals + 1), frames.s)
        coarse_frames = ribbon.frames(s_coarse)
        coarse = _stage(model, car, coarse_frames, coarse_settings(settings),
                        cold_trajectory(model, car, coarse_frames, col, v0), p, f"{model.name} coarse", progress)
        info.update(coarse_iterations=coarse.out.iterations, coarse_nodes=n_coarse + 1,
                    coarse_status=coarse.out.status)
        guess = resample(coarse.traj, coarse_frames.s, col, frames.s, col)
        primal_warm = True
    else:
        guess = cold_trajectory(model, car, frames, col, v0)
    return _stage(model, car, frames, settings, guess, p, model.name, progress, primal_warm=primal_warm,
                  pushed=primal_warm, source=coarse), info


def coarse_settings(settings: RunSettings) -> RunSettings:
    """The settings of the continuation's coarse mesh: rate weights COARSE_RATE_WEIGHT_FACTOR times the run's."""
    o = settings.objective
    return dataclasses.replace(settings, objective=dataclasses.replace(
        o, steer_rate_weight=COARSE_RATE_WEIGHT_FACTOR * o.steer_rate_weight,
        torque_rate_weight=COARSE_RATE_WEIGHT_FACTOR * o.torque_rate_weight))


def node_channels(model: VehicleModel, stage: StageOutput, p: np.ndarray) -> dict[str, Channel]:
    """The contract's per-node datasets (DESIGN.md sec. 1.2) plus the model's extra outputs."""
    tr, traj = stage.tr, stage.traj
    frames, N = tr.frames, tr.N
    u_node = np.vstack([traj.u, traj.u[-1:]])
    roads = tr.roads_nodes
    outs = model.outputs.map(N + 1)(traj.x.T, traj.zn.T, u_node.T, roads, np.tile(p[:, None], (1, N + 1)))
    speed, vx, vy, yaw_rate, fz, extra = (np.array(o) for o in outs)
    fmat = np.column_stack([frames.s, frames.origin, frames.rotation.transpose(0, 2, 1).reshape(-1, 9)]).T
    ds, n = (np.array(v).ravel() for v in model.track_position.map(N + 1)(traj.x.T, fmat))
    # the racing line: the road point under the CoM, o_k + ds x_s + n y_s of each node's frame
    line = frames.origin + ds[:, None] * frames.rotation[:, :, 0] + n[:, None] * frames.rotation[:, :, 1]
    t = np.concatenate([[0.0], np.cumsum(traj.h)])
    ch = {
        "t": Channel(t, "s"),
        "s": Channel(frames.s.copy(), "m"),
        "n": Channel(n, "m"),
        "line": Channel(line, "m", ("x", "y", "z")),
        "speed": Channel(speed.ravel(), "m/s"),
        "vx": Channel(vx.ravel(), "m/s"),
        "vy": Channel(vy.ravel(), "m/s"),
        "yaw_rate": Channel(yaw_rate.ravel(), "rad/s"),
        "controls/torque": Channel(traj.u[:, 0].copy(), "N m"),
        "controls/steer": Channel(traj.u[:, 1].copy(), "rad"),
        "controls/all": Channel(traj.u.copy(), "SI", model.control_names, model.control_units),
        "tyres/Fz": Channel(fz.T.copy(), "N", ("FL", "FR", "RL", "RR")),
        "states": Channel(traj.x.copy(), "SI", model.state_names, model.state_units),
        "nlp/h": Channel(traj.h.copy(), "s"),
        "nlp/xc": Channel(traj.xc.copy(), "SI"),
        "nlp/zc": Channel(traj.zc.copy(), "SI"),
        "nlp/zn": Channel(traj.zn.copy(), "SI", model.alg_names),
    }
    for i, (name, unit) in enumerate(zip(model.output_extra_names, model.output_extra_units)):
        ch[f"extra/{name}"] = Channel(extra[i].copy(), unit)
    return ch


def setup_vector(car: CarParams) -> np.ndarray:
    """The NLP parameter vector p of a car (order PARAMETER_FIELDS, as the models expect)."""
    return np.array([getattr(car, f) for f in PARAMETER_FIELDS], dtype=float)


def _model_result(model: VehicleModel, stage: StageOutput, p, wall: float, info: dict, settings: RunSettings,
                  source: str, sensitivities: dict[str, float] | None = None) -> ModelResult:
    return ModelResult(
        model=model.name, status=stage.out.status, lap_time=float(np.sum(stage.traj.h)),
        iterations=stage.out.iterations, solve_wall_s=wall, n_variables=stage.tr.n_variables,
        n_constraints=stage.tr.n_constraints, nodes=stage.tr.N + 1,
        linear_solver=settings.solver.linear_solver, warm_started_from=source,
        channels=node_channels(model, stage, p),
        sensitivities=dict(sensitivities or {}),
        attrs={"objective": stage.out.objective, "stage_wall_s": stage.out.wall_s, **info, **_first_try_attrs(stage),
               **projection_attrs(stage.projection), **(stage.dual_start or {}), **violation_attrs(stage.worst),
               "collocation": f"{settings.mesh.scheme}-{settings.mesh.degree}", "road": settings.mesh.road,
               **{f"time_{k}_s": v for k, v in stage.out.timings.items()}},
    )


def _first_try_attrs(stage: StageOutput) -> dict:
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


def _multibody(run: LoadedRun) -> VehicleModel:
    suspension = build_suspension(run.car_file)
    if suspension is None:
        raise InputError([Problem(source=str(run.car_source), key="suspension", value=None,
                                  expected="a suspension: section (double-wishbone hardpoints, springs, "
                                           "dampers) for the multibody model")])
    return multibody_model.build(run.car, suspension)


def _check_model(run: LoadedRun, name: str) -> None:
    if name not in MODELS:
        raise InputError([Problem(source=str(run.config_path), key="model", value=name,
                                  expected=f"one of {', '.join(MODELS)}")])


@dataclass(frozen=True)
class Optimize:
    """A setup parameter (config path, e.g. car.brakes.balance) made a decision variable in [lo, hi]."""

    key: str
    lo: float
    hi: float


def solve_case(run: LoadedRun, *, model: str | None = None, warm_start: Path | None = None,
               progress: Progress | None = None, optimize: Optimize | None = None) -> SolveResult:
    """Solve the run's case with the requested model; the result holds every model solved."""
    name = model or run.settings.model
    _check_model(run, name)
    check_memory(run, name)
    frames = mesh_frames(run)
    driveability.check(run.car, frames, run.settings.start.speed, str(run.car_source), str(run.track_source),
                       str(run.config_path), run.settings.start.n)
    result = SolveResult(config_yaml=run.resolved_yaml, config_sha256=run.sha256, track=frames)
    dt = double_track.build(run.car)
    aba = _multibody(run) if name == "aba" else None  # before any solve: a car without a suspension is refused
    p = setup_vector(run.car)
    warm, source = None, ""
    if warm_start is not None:
        warm = _warm_trajectory(warm_start, "dt", dt, frames)
        source = f"{warm_start}:/dt"
    t0 = time.perf_counter()
    if optimize is not None and name == "dt":
        result.models["dt"] = _solve_optimized(
            run, dt, frames, p, optimize, source, progress,
            lambda p_start: solve_model(dt, run.car, run.ribbon, frames, run.settings, p_start, warm=warm,
                                        progress=progress))
        return result
    stage, info = solve_model(dt, run.car, run.ribbon, frames, run.settings, p, warm=warm, progress=progress)
    sens = envelope_sensitivities(stage.out.lam_p, run.run.sensitivities, dt.param_names)
    result.models["dt"] = _model_result(dt, stage, p, time.perf_counter() - t0, info, run.settings, source, sens)
    if name == "aba":
        earlier = _earlier_solution(warm_start, "aba")
        if earlier is not None and not _same_mesh(earlier[1], frames.s):
            earlier = None  # on another mesh the mapping is the better start (see docs/performance.md)
        aba_source = f"{warm_start}:/aba" if earlier is not None else "dt"
        if optimize is not None:  # the double-track above stays at the configured setup: it starts the multibody
            result.models["aba"] = _solve_optimized(
                run, aba, frames, p, optimize, aba_source, progress,
                lambda p_start: _multibody_stage(run, frames, dt, stage, aba, p_start, progress, earlier))
        else:
            result.models["aba"] = _solve_multibody(run, frames, dt, stage, aba, progress, earlier, aba_source)
    return result


def _warm_trajectory(path: Path, model: str, vehicle: VehicleModel,
                     frames: TrackFrames) -> tuple[Trajectory, np.ndarray, Collocation]:
    """The /`model` trajectory of a warm-start file; InputError when the file is not a result of
    this model (not HDF5, truncated, another model's states) on this track (its mesh spans
    another length)."""
    try:
        warm = read_trajectory(path, model)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError([Problem(source="--warm-start", key="", value=str(path),
                                  expected=f"an mltp result file with a /{model} solution ({exc})")]) from None
    if warm[0].x.shape[1] != vehicle.nx or warm[0].u.shape[1] != vehicle.nu:
        raise InputError([Problem(source="--warm-start", key=f"/{model}/states", value=str(path),
                                  expected=f"{vehicle.nx} states and {vehicle.nu} controls per node")])
    span = float(warm[1][-1] - warm[1][0])
    if abs(span - (frames.s[-1] - frames.s[0])) > 1e-6 * frames.length + 1e-6:
        raise InputError([Problem(source="--warm-start", key=f"/{model}/s", value=str(path),
                                  expected=f"a result on this track ({frames.s[-1] - frames.s[0]:.1f} m; "
                                           f"this one spans {span:.1f} m)")])
    return warm


def _earlier_solution(path: Path | None, model: str) -> tuple[Trajectory, np.ndarray, Collocation] | None:
    """`model`'s trajectory in an earlier result file, or None when there is no file or no such group."""
    if path is None:
        return None
    try:
        return read_trajectory(path, model)
    except KeyError:
        return None


def _mapped(dt_traj: Trajectory, frames: TrackFrames, dt: VehicleModel, aba: VehicleModel, car: CarParams,
            col: Collocation, settings: RunSettings) -> Trajectory:
    """The multibody's start from a double-track solution (balanced per point for Radau)."""
    return dt_to_aba(dt_traj, frames, dt, aba, car, col, balance=settings.mesh.scheme == "radau",
                     road=settings.mesh.road)


def ladder_nodes(n_intervals: int, length: float, coarse_spacing: float | None) -> list[int]:
    """Interval counts of the multibody's mesh ladder, coarse to fine, ending with `n_intervals`: halved
    as long as the mean node spacing stays within `coarse_spacing` [m] and at least
    COARSE_MIN_INTERVALS intervals remain (None: the configured mesh only)."""
    levels = [n_intervals]
    while coarse_spacing and levels[-1] // 2 >= COARSE_MIN_INTERVALS \
            and length / (levels[-1] // 2) <= coarse_spacing * (1.0 + 1e-9):
        levels.append(levels[-1] // 2)
    return levels[::-1]


def multibody_start(run: LoadedRun, frames: TrackFrames, dt: VehicleModel, dt_traj: Trajectory,
                    aba: VehicleModel, p: np.ndarray,
                    progress: Progress | None) -> tuple[Trajectory, dict, StageOutput | None]:
    """The multibody's start on `frames` from the double-track solution there, facts about it, and
    the last level solved (whose multipliers may start the fine mesh: `start_multipliers`).

    Mapped node by node onto the fine mesh, the double-track is a poor start for the stiff multibody
    NLP (see docs/performance.md). So the mapping starts the coarsest mesh of `ladder_nodes` (under
    a uniform mesh its nodes in equal double-track times: `level_frames`), and each solution,
    resampled, starts the mesh with twice the intervals. A coarse level that does not converge ends
    the ladder and the fine mesh starts from the mapping. Each level's start is pushed into its
    bounds, the fine mesh's is not (`mltp.ocp.solver.PUSHED_BOUND_PUSH`), and each level stops at
    looser tolerances (`level_settings`).

    With the default coarse spacing, 2.5 m, a 1 m mesh has one level, 2 m, which the mapping starts
    directly; the default was chosen over a coarser ladder (levels 4 m and 2 m from 5 m) by
    measurement (see docs/performance.md)."""
    settings = run.settings
    col = collocation(settings.mesh.scheme, settings.mesh.degree)
    levels = ladder_nodes(frames.n_intervals, float(frames.s[-1] - frames.s[0]),
                          settings.solver.multibody_coarse_spacing)
    info = {"coarse_iterations": 0, "coarse_nodes": 0}
    traj = s = last = None
    iterations = []
    for n in levels[:-1]:
        level = level_frames(run, frames, dt_traj, n)
        if traj is None:
            guess = _mapped(resample(dt_traj, frames.s, col, level.s, col), level, dt, aba, run.car, col, settings)
        else:
            guess = resample(traj, s, col, level.s, col)
        stage = _stage(aba, run.car, level, level_settings(settings), guess, p, f"aba {n} intervals", progress,
                       primal_warm=True, project=True, pushed=True, source=last)
        if traj is None:
            info.update({f"ladder_{k}": v for k, v in projection_attrs(stage.projection).items()})
        iterations.append(stage.out.iterations)
        info.update(coarse_iterations=sum(iterations), coarse_nodes=levels[0] + 1,
                    ladder_nodes=np.array(levels[:len(iterations)]) + 1, ladder_iterations=np.array(iterations),
                    ladder_status=stage.out.status)
        if not stage.out.converged:
            return _mapped(dt_traj, frames, dt, aba, run.car, col, settings), info, None
        traj, s, last = stage.traj, level.s, stage
    if traj is None:
        return _mapped(dt_traj, frames, dt, aba, run.car, col, settings), info, None
    return resample(traj, s, col, frames.s, col), info, last


#: IPOPT's termination tolerances on the multibody's coarse levels (`level_settings`)
LEVEL_TOLERANCES = {"tol": 1e-3, "constr_viol_tol": 1e-1, "compl_inf_tol": 1e-3}


def level_settings(settings: RunSettings) -> RunSettings:
    """The settings of a coarse level of `multibody_start`: IPOPT stops at LEVEL_TOLERANCES (or at
    the run's own, where looser), because the level only starts the next mesh, whose resampled
    start differs from the level's optimum by far more than these tolerances. IPOPT options the
    user set explicitly keep their values. LEVEL_TOLERANCES are the loosest that still leave a level
    close enough to its optimum to start the next mesh well (see docs/performance.md)."""
    solver = settings.solver
    tol = max(solver.tol, LEVEL_TOLERANCES["tol"])
    extra = {k: v for k, v in LEVEL_TOLERANCES.items() if k != "tol"} | dict(solver.extra_options)
    return dataclasses.replace(settings, solver=dataclasses.replace(
        solver, tol=tol, acceptable_tol=max(solver.acceptable_tol, tol), extra_options=extra))


def level_frames(run: LoadedRun, frames: TrackFrames, dt_traj: Trajectory, n: int) -> TrackFrames:
    """A coarse level of `multibody_start` with n intervals. Under a uniform mesh its nodes split the
    double-track's solution on `frames` into equal times, so that slow corners get short intervals
    where the wheels' vertical dynamics are stiffest against the interval's duration; under a
    curvature placement (dense in the corners already) it is placed like the run's mesh.

    Both rules were chosen by measurement: equal arc lengths let the suspension rates sawtooth in
    slow hairpins, and equal times on a curvature mesh leave multipliers that `start_multipliers`
    rejects (see docs/performance.md)."""
    if run.settings.mesh.placement != "uniform":
        return mesh_frames(run, nodes=n)
    t = np.concatenate([[0.0], np.cumsum(dt_traj.h)])
    return run.ribbon.frames(np.interp(np.linspace(0.0, t[-1], n + 1), t, frames.s))


def _same_mesh(s_old: np.ndarray, s_new: np.ndarray) -> bool:
    return s_old.shape == s_new.shape and bool(np.allclose(s_old, s_new, rtol=0.0, atol=1e-9))


def _multibody_stage(run: LoadedRun, frames: TrackFrames, dt: VehicleModel, dt_stage: StageOutput,
                     aba: VehicleModel, p: np.ndarray, progress: Progress | None,
                     earlier: tuple[Trajectory, np.ndarray, Collocation] | None) -> tuple[StageOutput, dict]:
    """The multibody NLP on the double-track's mesh, started from an earlier multibody solution on
    the same mesh (`--warm-start` of a file with an /aba group), else from the double-track solution
    mapped node by node (quasi-static suspension, pitch and roll balanced at every collocation
    point, through the mesh ladder of `multibody_start`). Either start is primal only (`Solver.solve(primal_warm=True)`)."""
    settings = run.settings
    if earlier is not None:
        traj, s_old, col_old = earlier
        col = collocation(settings.mesh.scheme, settings.mesh.degree)
        guess = resample(traj, s_old, col_old, frames.s, col)  # the identity on the same mesh and scheme
        info, source = {"coarse_iterations": 0, "coarse_nodes": 0}, None
    else:
        guess, info, source = multibody_start(run, frames, dt, dt_stage.traj, aba, p, progress)
    return _stage(aba, run.car, frames, settings, guess, p, "aba", progress, primal_warm=True,
                  project=earlier is None, source=source), info


def _solve_multibody(run: LoadedRun, frames: TrackFrames, dt: VehicleModel, dt_stage: StageOutput,
                     aba: VehicleModel, progress: Progress | None,
                     earlier: tuple[Trajectory, np.ndarray, Collocation] | None, source: str) -> ModelResult:
    t0 = time.perf_counter()
    p = setup_vector(run.car)
    stage, info = _multibody_stage(run, frames, dt, dt_stage, aba, p, progress, earlier)
    sens = envelope_sensitivities(stage.out.lam_p, run.run.sensitivities, aba.param_names)
    return _model_result(aba, stage, p, time.perf_counter() - t0, info, run.settings, source, sens)


def _solve_optimized(run: LoadedRun, model: VehicleModel, frames: TrackFrames, p: np.ndarray, opt: Optimize,
                     source: str, progress: Progress | None,
                     fixed_solve: Callable[[np.ndarray], tuple[StageOutput, dict]]) -> ModelResult:
    """The NLP extended by the parameter `opt.key` in [opt.lo, opt.hi], warm-started (primal and dual)
    from the fixed-parameter solution (`fixed_solve`) at the nominal value clipped into the bounds, so
    that the optimum lies in that solution's basin (a cold start of the extended NLP can land in a
    slower local optimum)."""
    settings = run.settings
    t0 = time.perf_counter()
    tr = _transcribe(model, run.car, frames, settings)
    ext = parameter_nlp(tr, opt.key, opt.lo, opt.hi, settings.solver.threads, settings.solver.compile)
    index = parameter_index(opt.key, model.param_names)
    p_start = p.copy()
    p_start[index] = float(np.clip(p[index], opt.lo, opt.hi))
    fixed, _ = fixed_solve(p_start)
    report = None if progress is None else (lambda info: progress(f"{model.name} opt", info))
    out = Solver(ext, settings.solver, jac_g=ext.jac_g, hess_lag=ext.hess_lag).solve(
        ext.pack(fixed.out.w, p_start[index]), p, lam_w0=np.append(fixed.out.lam_w, 0.0),
        lam_g0=fixed.out.lam_g, progress=report)
    w, value = ext.split(out.w)
    p_opt = p.copy()
    p_opt[index] = value
    stage = StageOutput(tr, dataclasses.replace(out, w=w, lam_w=out.lam_w[:-1]), tr.unpack(w))
    keys = list(dict.fromkeys([opt.key, *run.run.sensitivities]))
    sens = ext.sensitivities(out.w, out.lam_w, out.lam_p, keys)
    res = _model_result(model, stage, p_opt, time.perf_counter() - t0, {"coarse_iterations": 0, "coarse_nodes": 0},
                        settings, source, sens)
    res.attrs.update({"optimized_parameter": opt.key, "optimized_value": value,
                      "optimized_bounds": np.array([opt.lo, opt.hi]), "fixed_iterations": fixed.out.iterations})
    return res


@dataclass
class WarmStart:
    """A solution of a `CaseSolver`'s NLP, primal and dual (scaled NLP vectors)."""

    w: np.ndarray
    lam_w: np.ndarray
    lam_g: np.ndarray


Starts = dict[str, WarmStart]  # model name -> its solution, as a `CaseSolver` passes it on
Guesses = dict[str, tuple[Trajectory, np.ndarray, Collocation]]  # model name -> a solved trajectory


def models_solved(model: str) -> tuple[str, ...]:
    """The models a case with `model` solves, in order: the multibody stands on the double-track."""
    return ("dt", "aba") if model == "aba" else ("dt",)


@dataclass
class _KeptNLP:
    model: VehicleModel
    tr: Transcription
    solver: Solver


class CaseSolver:
    """One run's NLPs on its mesh (the double-track's, and the multibody's for model "aba"), built once
    and re-solved for other setups of the same case.

    Runs given to `solve` must differ from the run it was built from only in the setup parameters
    (`SETUP_PARAMETERS`, which enter the NLP as p); the sweep planner guarantees that.
    """

    def __init__(self, run: LoadedRun, model: str = "dt"):
        _check_model(run, model)
        self.settings = run.settings
        self.frames = mesh_frames(run)
        self.colloc = collocation(run.settings.mesh.scheme, run.settings.mesh.degree)
        self.nlps: dict[str, _KeptNLP] = {}
        for name in models_solved(model):
            vehicle = double_track.build(run.car) if name == "dt" else _multibody(run)
            tr = _transcribe(vehicle, run.car, self.frames, run.settings)
            self.nlps[name] = _KeptNLP(vehicle, tr, Solver(tr, run.settings.solver))

    def solve(self, run: LoadedRun, *, warm: Starts | None = None, guess: Guesses | None = None,
              source: str = "", progress: Progress | None = None) -> tuple[SolveResult, Starts]:
        """Solve `run`'s setup; each model from `warm[name]` (primal and dual), else from `guess[name]`
        resampled (primal), else cold: the double-track from its quasi-steady guess, the multibody
        from the double-track solution just found, mapped (`dt_to_aba`) through `multibody_start`."""
        p = setup_vector(run.car)
        result = SolveResult(config_yaml=run.resolved_yaml, config_sha256=run.sha256, track=self.frames)
        solutions: Starts = {}
        dt_traj = None
        for name, kept in self.nlps.items():
            t0 = time.perf_counter()
            report = None if progress is None else (lambda it, name=name: progress(name, it))
            info, projection, level, dual_start = {"coarse_iterations": 0, "coarse_nodes": 0}, None, None, None
            if warm is not None and name in warm:
                start = warm[name]
                out = kept.solver.solve(start.w, p, lam_w0=start.lam_w, lam_g0=start.lam_g, progress=report)
                first_try = None
            else:
                mapped = name == "aba" and (guess is None or name not in guess)
                if guess is not None and name in guess:
                    traj, s_old, col_old = guess[name]
                    trajectory = resample(traj, s_old, col_old, self.frames.s, self.colloc)
                elif name == "aba":
                    trajectory, info, level = multibody_start(run, self.frames, self.nlps["dt"].model, dt_traj,
                                                              kept.model, p, progress)
                else:
                    trajectory = cold_trajectory(kept.model, run.car, self.frames, self.colloc,
                                                 self.settings.start.speed)
                w0, projection = start_vector(kept.tr, kept.solver, trajectory, p, project=mapped)
                duals, dual_start = start_multipliers(kept.tr, kept.solver, w0, p, level)
                out, first_try = _solve_or_retry_cold(
                    _solve_from(kept.solver, w0, p, duals, False, report), name == "aba")
            stage = StageOutput(kept.tr, out, kept.tr.unpack(out.w), first_try, projection, dual_start)
            if name == "dt":
                dt_traj = stage.traj
            sens = envelope_sensitivities(out.lam_p, run.run.sensitivities, kept.model.param_names)
            result.models[name] = _model_result(
                kept.model, stage, p, time.perf_counter() - t0, info, self.settings, source, sens)
            solutions[name] = WarmStart(out.w, out.lam_w, out.lam_g)
        return result, solutions
