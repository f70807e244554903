"""Solve one case: mesh -> double-track (coarse then fine) -> result.

The double-track NLP is solved on the configured track-frame mesh from the quasi-steady guess.
With `solver.continuation: true` a mesh with a quarter of the nodes is solved first and its
solution, resampled in arc length, starts the fine mesh (primal only). Measured on the shipped
short sector this needed more fine-mesh iterations than the cold start (387 vs 51), so it is off by
default. `--warm-start FILE.h5` resamples an earlier solution instead.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from mltp.config import LoadedRun
from mltp.config.errors import InputError, Problem
from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.settings import RunSettings
from mltp.ocp.solver import IterationInfo, SolverOutput, solve
from mltp.ocp.transcription import Trajectory, Transcription, road_vectors, transcribe
from mltp.ocp.warmstart import cold_trajectory, resample
from mltp.results.h5io import read_trajectory
from mltp.results.result import Channel, ModelResult, SolveResult
from mltp.track.frames import TrackFrames
from mltp.track.mesh import place_nodes
from mltp.track.ribbon import Ribbon
from mltp.vehicle import double_track
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.params import CarParams

COARSE_FACTOR = 4  # continuation: the coarse mesh has N / COARSE_FACTOR intervals
COARSE_MIN_INTERVALS = 40
MODELS = ("dt",)

Progress = Callable[[str, IterationInfo], None]


@dataclass
class StageOutput:
    tr: Transcription
    out: SolverOutput
    traj: Trajectory


def mesh_frames(run: LoadedRun, nodes: int | None = None) -> TrackFrames:
    mesh = run.settings.mesh
    if nodes is not None:
        s = place_nodes(run.ribbon, nodes=nodes, placement=mesh.placement, curvature_weight=mesh.curvature_weight)
    else:
        s = place_nodes(run.ribbon, nodes=mesh.nodes, spacing=mesh.spacing, placement=mesh.placement,
                        curvature_weight=mesh.curvature_weight)
    return run.ribbon.frames(s)


def _transcribe(model: VehicleModel, car: CarParams, frames: TrackFrames, settings: RunSettings) -> Transcription:
    h_scale = float(np.mean(np.diff(frames.s))) / 20.0
    return transcribe(model, frames, settings.mesh, settings.start, settings.objective, car.half_width, h_scale)


def _stage(model, car, frames, settings, guess: Trajectory, p, stage: str, progress: Progress | None,
           multipliers: tuple | None = None) -> StageOutput:
    tr = _transcribe(model, car, frames, settings)
    report = None if progress is None else (lambda info: progress(stage, info))
    lam_w, lam_g = multipliers if multipliers is not None else (None, None)
    out = solve(tr, tr.pack(guess), p, settings.solver, lam_w0=lam_w, lam_g0=lam_g, progress=report)
    return StageOutput(tr, out, tr.unpack(out.w))


def solve_model(model: VehicleModel, car: CarParams, ribbon: Ribbon, frames: TrackFrames, settings: RunSettings,
                p: np.ndarray, *, warm: tuple[Trajectory, np.ndarray, Collocation] | None = None,
                progress: Progress | None = None) -> tuple[StageOutput, dict]:
    """Solve `model` on `frames`; returns the fine-mesh stage and facts about the start."""
    col = collocation(settings.mesh.scheme, settings.mesh.degree)
    info = {"coarse_iterations": 0, "coarse_nodes": 0}
    v0 = settings.start.speed
    if warm is not None:
        traj, s_old, col_old = warm
        guess = resample(traj, s_old, col_old, frames.s, col)
    elif settings.solver.continuation and frames.n_intervals >= COARSE_FACTOR * COARSE_MIN_INTERVALS:
        n_coarse = frames.n_intervals // COARSE_FACTOR
        s_coarse = np.interp(np.linspace(0, frames.n_intervals, n_coarse + 1),
                             np.arange(frames.n_intervals + 1), frames.s)
        coarse_frames = ribbon.frames(s_coarse)
        coarse = _stage(model, car, coarse_frames, settings, cold_trajectory(model, car, coarse_frames, col, v0),
                        p, f"{model.name} coarse", progress)
        info.update(coarse_iterations=coarse.out.iterations, coarse_nodes=n_coarse + 1,
                    coarse_status=coarse.out.status)
        guess = resample(coarse.traj, coarse_frames.s, col, frames.s, col)
    else:
        guess = cold_trajectory(model, car, frames, col, v0)
    return _stage(model, car, frames, settings, guess, p, model.name, progress), info


def node_channels(model: VehicleModel, stage: StageOutput, p: np.ndarray) -> dict[str, Channel]:
    """The contract's per-node datasets (DESIGN.md sec. 1.2) plus the model's extra outputs."""
    tr, traj = stage.tr, stage.traj
    frames, N = tr.frames, tr.N
    u_node = np.vstack([traj.u, traj.u[-1:]])
    roads = road_vectors(frames).T
    outs = model.outputs.map(N + 1)(traj.x.T, traj.zn.T, u_node.T, roads, np.tile(p[:, None], (1, N + 1)))
    speed, vx, vy, yaw_rate, fz, extra = (np.array(o) for o in outs)
    fmat = np.column_stack([frames.s, frames.origin, frames.rotation.transpose(0, 2, 1).reshape(-1, 9)]).T
    _, n = model.track_position.map(N + 1)(traj.x.T, fmat)
    t = np.concatenate([[0.0], np.cumsum(traj.h)])
    ch = {
        "t": Channel(t, "s"),
        "s": Channel(frames.s.copy(), "m"),
        "n": Channel(np.array(n).ravel(), "m"),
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


def _model_result(model: VehicleModel, stage: StageOutput, p, wall: float, info: dict, settings: RunSettings,
                  source: str) -> ModelResult:
    return ModelResult(
        model=model.name, status=stage.out.status, lap_time=float(np.sum(stage.traj.h)),
        iterations=stage.out.iterations, solve_wall_s=wall, n_variables=stage.tr.n_variables,
        n_constraints=stage.tr.n_constraints, nodes=stage.tr.N + 1,
        linear_solver=settings.solver.linear_solver, warm_started_from=source,
        channels=node_channels(model, stage, p),
        attrs={"coarse_iterations": info["coarse_iterations"], "coarse_nodes": info["coarse_nodes"],
               "collocation": f"{settings.mesh.scheme}-{settings.mesh.degree}", "road": settings.mesh.road,
               **{f"time_{k}_s": v for k, v in stage.out.timings.items()}},
    )


def solve_case(run: LoadedRun, *, model: str | None = None, warm_start: Path | None = None,
               progress: Progress | None = None) -> SolveResult:
    """Solve the run's case with the requested model; the result holds every model solved."""
    name = model or run.settings.model
    if name not in MODELS:
        raise InputError([Problem(source=str(run.config_path), key="model", value=name,
                                  expected=f"one of {', '.join(MODELS)} (the multibody model is not "
                                           "available in this version)")])
    frames = mesh_frames(run)
    result = SolveResult(config_yaml=run.resolved_yaml, config_sha256=run.sha256, track=frames)
    dt = double_track.build(run.car)
    p = dt.param_values
    warm, source = None, ""
    if warm_start is not None:
        warm = read_trajectory(warm_start, "dt")
        source = f"{warm_start}:/dt"
    t0 = time.perf_counter()
    stage, info = solve_model(dt, run.car, run.ribbon, frames, run.settings, p, warm=warm, progress=progress)
    result.models["dt"] = _model_result(dt, stage, p, time.perf_counter() - t0, info, run.settings, source)
    return result
