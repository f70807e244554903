"""Shared fixtures: the double-track physics and transcription solves, and the demo result.

Solves use casadi's SX virtual machine (`compile=False`, one thread), so the tests need no C compiler
and leave no cache behind; solved sectors are cached per session so that the mesh-refinement,
re-simulation and scheme-comparison tests share them.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from mltp.config import load_car, load_track
from mltp.ocp.collocation import collocation
from mltp.ocp.settings import MeshSettings, ObjectiveSettings, SolverSettings, StartSettings
from mltp.ocp.solver import solve
from mltp.ocp.transcription import Trajectory, Transcription, transcribe
from mltp.ocp.warmstart import cold_trajectory, resample
from mltp.track.ribbon import Ribbon
from mltp.vehicle import double_track
from mltp.vehicle.params import CarParams

ROOT = Path(__file__).resolve().parents[1]
G = 9.81
TEST_SOLVER = SolverSettings(compile=False, threads=1, max_iter=1000)


@pytest.fixture(scope="session")
def car() -> CarParams:
    return load_car(ROOT / "cars" / "fsae.yaml")


def ideal_car(car: CarParams, mu: float = 1.6) -> CarParams:
    """The reference car with a load-insensitive, camber-free tyre of equal peak mu in x and y, no aero.

    Load-insensitive in the strong sense: the force at given slips is proportional to Fz (peak D = mu Fz,
    pDx2 = pDy2 = 0; slip stiffness K_x = pKx1 Fz with pKx3 = 0; cornering stiffness
    pKy1 Fz0 sin(2 atan(Fz / (pKy2 Fz0))) ~ 2 pKy1 / pKy2 Fz = 24 Fz / rad with pKy2 = 100), so the peak slip
    is the same on every wheel.
    """
    tyre = replace(car.tyre, pDx1=mu, pDy1=mu, pDx2=0.0, pDy2=0.0, pDx3=0.0, pDy3=0.0, pVy3=0.0,
                   pKx3=0.0, pKy2=100.0, pKy1=24.0 * 100.0 / 2.0)
    return replace(car, cl=0.0, cd=0.0, camber_front=0.0, camber_rear=0.0, tyre=tyre)


def straight_ribbon(length: float, width: float = 3.0) -> Ribbon:
    x = np.linspace(0.0, length, int(length / 2.0) + 1)
    zero = np.zeros_like(x)
    return Ribbon.from_samples(x, zero, zero, zero, zero + width, zero + width, closed=False, name="straight")


@dataclass
class Solved:
    tr: Transcription
    traj: Trajectory
    status: str
    iterations: int
    wall_s: float

    @property
    def time(self) -> float:
        return float(self.traj.h.sum())


def solve_frames(model, car, frames, *, nodes_speed: float | None, scheme: str = "radau", road: str = "interpolated",
                 start_n: float | None = None, warm: Solved | None = None,
                 solver: SolverSettings = TEST_SOLVER) -> Solved:
    N = frames.n_intervals
    mesh = MeshSettings(nodes=N, scheme=scheme, road=road)
    col = collocation(scheme, mesh.degree)
    v_nom = nodes_speed if nodes_speed is not None else 15.0
    h_scale = frames.length / N / v_nom
    start = StartSettings(speed=nodes_speed if nodes_speed is not None else 15.0, n=start_n)
    tr = transcribe(model, frames, mesh, start, ObjectiveSettings(), car.half_width, h_scale)
    if warm is not None:
        guess = resample(warm.traj, warm.tr.frames.s, warm.tr.colloc, frames.s, col)
    else:
        guess = cold_trajectory(model, car, frames, col, None if frames.closed else nodes_speed)
    out = solve(tr, tr.pack(guess), model.param_values, solver)
    return Solved(tr, tr.unpack(out.w), out.status, out.iterations, out.wall_s)


SECTOR_SPEED = 15.0  # [m/s] start speed on tracks/short.yaml


@pytest.fixture(scope="session")
def sector_solver(car):
    """solve(N, scheme, road) on tracks/short.yaml (uniform mesh, cold start), cached for the session."""
    ribbon = load_track(ROOT / "tracks" / "short.yaml")
    model = double_track.build(car)
    cache: dict = {}

    def get(N: int, scheme: str = "radau", road: str = "interpolated") -> Solved:
        key = (N, scheme, road)
        if key not in cache:
            frames = ribbon.frames(np.linspace(0.0, ribbon.length, N + 1))
            cache[key] = solve_frames(model, car, frames, nodes_speed=SECTOR_SPEED, scheme=scheme, road=road)
        return cache[key]

    get.model = model
    get.ribbon = ribbon
    return get


@pytest.fixture(scope="session")
def demo60(tmp_path_factory) -> Path:
    """The shipped demo solved through the CLI on 60 intervals (shared by the CLI, plot and report tests)."""
    from typer.testing import CliRunner

    from mltp.cli import app

    out = tmp_path_factory.mktemp("demo60") / "short.h5"
    result = CliRunner().invoke(app, ["solve", str(ROOT / "configs" / "demo.yaml"), "--nodes", "60",
                                      "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    return out
