"""Where the NLPs start: the double-track's continuation from a coarse mesh and the multibody's
ladder of meshes from the double-track solution mapped onto it.

The double-track, with `solver.continuation` on meshes of COARSE_FACTOR * COARSE_MIN_INTERVALS
intervals or more, first solves a mesh with a quarter of the intervals from the quasi-steady
guess; that solution, resampled in arc length, starts the fine mesh, primal and, where
`start_multipliers` keeps them, dual. The multibody starts from the double-track solution mapped
node by node (`mltp.ocp.model_mapping.dt_to_aba`: chassis pose and twist, static suspension
travel, wheel speeds); on meshes finer than `solver.multibody_coarse_spacing_m` the mapping starts
a coarser mesh and each solution starts the mesh with twice the intervals (`multibody_start`).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from mltp.config import LoadedRun
from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.model_mapping import dt_to_aba
from mltp.ocp.settings import RunSettings
from mltp.ocp.transcription import Trajectory
from mltp.ocp.warmstart import cold_trajectory, resample
from mltp.strategy.stage import Progress, StageOutput, projection_attrs, solve_stage
from mltp.track.frames import TrackFrames
from mltp.track.mesh import place_nodes
from mltp.track.ribbon import Ribbon
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.params import CarParams

COARSE_FACTOR = 4  # continuation: the coarse mesh has N / COARSE_FACTOR intervals
COARSE_MIN_INTERVALS = 40
#: the continuation's coarse mesh only starts the fine one: its control-rate weights are this many times
#: the run's, to damp the interval-to-interval sawtooth that constant controls on long intervals admit
COARSE_RATE_WEIGHT_FACTOR = 10.0


def mesh_frames(run: LoadedRun, nodes: int | None = None) -> TrackFrames:
    """The track frames at the run's mesh nodes, or with `nodes` intervals placed by the same rule."""
    mesh = run.settings.mesh
    if nodes is not None:
        s = place_nodes(run.ribbon, nodes=nodes, placement=mesh.placement, curvature_weight=mesh.curvature_weight)
    else:
        s = place_nodes(run.ribbon, nodes=mesh.nodes, spacing=mesh.spacing, placement=mesh.placement,
                        curvature_weight=mesh.curvature_weight)
    return run.ribbon.frames(s)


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
        coarse = solve_stage(model, car, coarse_frames, coarse_settings(settings),
                        cold_trajectory(model, car, coarse_frames, col, v0), p, f"{model.name} coarse", progress)
        info.update(coarse_iterations=coarse.out.iterations, coarse_nodes=n_coarse + 1,
                    coarse_status=coarse.out.status)
        guess = resample(coarse.traj, coarse_frames.s, col, frames.s, col)
        primal_warm = True
    else:
        guess = cold_trajectory(model, car, frames, col, v0)
    return solve_stage(model, car, frames, settings, guess, p, model.name, progress, primal_warm=primal_warm,
                  pushed=primal_warm, source=coarse, mapped=coarse is not None), info


def coarse_settings(settings: RunSettings) -> RunSettings:
    """The settings of the continuation's coarse mesh: rate weights COARSE_RATE_WEIGHT_FACTOR times the run's."""
    o = settings.objective
    return dataclasses.replace(settings, objective=dataclasses.replace(
        o, steer_rate_weight=COARSE_RATE_WEIGHT_FACTOR * o.steer_rate_weight,
        torque_rate_weight=COARSE_RATE_WEIGHT_FACTOR * o.torque_rate_weight))


def mapped_start(dt_traj: Trajectory, frames: TrackFrames, dt: VehicleModel, aba: VehicleModel, car: CarParams,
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
            guess = mapped_start(resample(dt_traj, frames.s, col, level.s, col), level, dt, aba, run.car, col, settings)
        else:
            guess = resample(traj, s, col, level.s, col)
        stage = solve_stage(aba, run.car, level, level_settings(settings), guess, p, f"aba {n} intervals", progress,
                       primal_warm=True, project=True, pushed=True, source=last, mapped=True)
        if traj is None:
            info.update({f"ladder_{k}": v for k, v in projection_attrs(stage.projection).items()})
        iterations.append(stage.out.iterations)
        info.update(coarse_iterations=sum(iterations), coarse_nodes=levels[0] + 1,
                    ladder_nodes=np.array(levels[:len(iterations)]) + 1, ladder_iterations=np.array(iterations),
                    ladder_status=stage.out.status)
        if not stage.out.converged:
            return mapped_start(dt_traj, frames, dt, aba, run.car, col, settings), info, None
        traj, s, last = stage.traj, level.s, stage
    if traj is None:
        return mapped_start(dt_traj, frames, dt, aba, run.car, col, settings), info, None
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
