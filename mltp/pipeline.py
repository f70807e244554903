"""Solve one case, the paper's Fig. 1 flow: mesh -> double-track -> multibody warm-started from it
-> result, both models in one result.

The mesh is the run's (`mltp.strategy.continuation.mesh_frames`); the car must be able to drive it
(`mltp.driveability`). The double-track starts from its quasi-steady guess, through the coarse
continuation mesh, or from `--warm-start FILE.h5`'s /dt; the multibody from the double-track
solution through its mesh ladder, or from the file's /aba on the same mesh
(`mltp.strategy.continuation`). `--optimize KEY=LO:HI` makes one setup parameter a decision
variable, started from the fixed-setup solution.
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
from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.sensitivity import envelope_sensitivities, parameter_index, parameter_nlp
from mltp.ocp.settings import RunSettings
from mltp.ocp.solver import Solver
from mltp.ocp.transcription import Trajectory
from mltp.ocp.warmstart import resample
from mltp.resources import check_memory
from mltp.results.h5io import read_trajectory
from mltp.results.result import Channel, ModelResult, SolveResult
from mltp.strategy.continuation import mesh_frames, multibody_start, solve_model
from mltp.strategy.stage import Progress, StageOutput, solve_stage, stage_attrs, transcribe_stage
from mltp.track.frames import TrackFrames
from mltp.vehicle import double_track, multibody_model
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams

MODELS = ("dt", "aba")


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


def model_result(model: VehicleModel, stage: StageOutput, p, wall: float, info: dict, settings: RunSettings,
                  source: str, sensitivities: dict[str, float] | None = None) -> ModelResult:
    return ModelResult(
        model=model.name, status=stage.out.status, lap_time=float(np.sum(stage.traj.h)),
        iterations=stage.out.iterations, solve_wall_s=wall, n_variables=stage.tr.n_variables,
        n_constraints=stage.tr.n_constraints, nodes=stage.tr.N + 1,
        linear_solver=settings.solver.linear_solver, warm_started_from=source,
        channels=node_channels(model, stage, p),
        sensitivities=dict(sensitivities or {}),
        attrs={"objective": stage.out.objective, "stage_wall_s": stage.out.wall_s, **info, **stage_attrs(stage),
               "collocation": f"{settings.mesh.scheme}-{settings.mesh.degree}", "road": settings.mesh.road,
               **{f"time_{k}_s": v for k, v in stage.out.timings.items()}},
    )



def build_multibody(run: LoadedRun) -> VehicleModel:
    suspension = build_suspension(run.car_file)
    if suspension is None:
        raise InputError([Problem(source=str(run.car_source), key="suspension", value=None,
                                  expected="a suspension: section (double-wishbone hardpoints, springs, "
                                           "dampers) for the multibody model")])
    return multibody_model.build(run.car, suspension)


def check_model(run: LoadedRun, name: str) -> None:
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
    check_model(run, name)
    check_memory(run, name)
    frames = mesh_frames(run)
    driveability.check(run.car, frames, run.settings.start.speed, str(run.car_source), str(run.track_source),
                       str(run.config_path), run.settings.start.n)
    result = SolveResult(config_yaml=run.resolved_yaml, config_sha256=run.sha256, track=frames)
    dt = double_track.build(run.car)
    aba = build_multibody(run) if name == "aba" else None  # before any solve: a car without a suspension is refused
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
    result.models["dt"] = model_result(dt, stage, p, time.perf_counter() - t0, info, run.settings, source, sens)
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
    return solve_stage(aba, run.car, frames, settings, guess, p, "aba", progress, primal_warm=True,
                  project=earlier is None, source=source, mapped=earlier is None), info


def _solve_multibody(run: LoadedRun, frames: TrackFrames, dt: VehicleModel, dt_stage: StageOutput,
                     aba: VehicleModel, progress: Progress | None,
                     earlier: tuple[Trajectory, np.ndarray, Collocation] | None, source: str) -> ModelResult:
    t0 = time.perf_counter()
    p = setup_vector(run.car)
    stage, info = _multibody_stage(run, frames, dt, dt_stage, aba, p, progress, earlier)
    sens = envelope_sensitivities(stage.out.lam_p, run.run.sensitivities, aba.param_names)
    return model_result(aba, stage, p, time.perf_counter() - t0, info, run.settings, source, sens)


def _solve_optimized(run: LoadedRun, model: VehicleModel, frames: TrackFrames, p: np.ndarray, opt: Optimize,
                     source: str, progress: Progress | None,
                     fixed_solve: Callable[[np.ndarray], tuple[StageOutput, dict]]) -> ModelResult:
    """The NLP extended by the parameter `opt.key` in [opt.lo, opt.hi], warm-started (primal and dual)
    from the fixed-parameter solution (`fixed_solve`) at the nominal value clipped into the bounds, so
    that the optimum lies in that solution's basin (a cold start of the extended NLP can land in a
    slower local optimum)."""
    settings = run.settings
    t0 = time.perf_counter()
    tr = transcribe_stage(model, run.car, frames, settings)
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
    res = model_result(model, stage, p_opt, time.perf_counter() - t0, {"coarse_iterations": 0, "coarse_nodes": 0},
                        settings, source, sens)
    res.attrs.update({"optimized_parameter": opt.key, "optimized_value": value,
                      "optimized_bounds": np.array([opt.lo, opt.hi]), "fixed_iterations": fixed.out.iterations})
    return res
