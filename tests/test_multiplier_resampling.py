"""Multipliers carried from one mesh to another (`mltp.ocp.warmstart.resample_multipliers`) and the
dual warm start built on them (`mltp.strategy.stage.start_multipliers`)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import ROOT, TEST_SOLVER
from mltp.config import load_track
from mltp.ocp.collocation import collocation
from mltp.ocp.settings import MeshSettings, ObjectiveSettings, StartSettings
from mltp.ocp.solver import Solver
from mltp.ocp.transcription import transcribe
from mltp.ocp.warmstart import cold_trajectory, resample, resample_multipliers
from mltp.strategy.stage import StageOutput, start_multipliers
from mltp.vehicle import double_track

V0 = 12.0


def _sector(car, N: int, scheme: str = "radau", track: str = "short", graded: bool = False):
    """The double-track on the first 150 m of the short sector (or the whole skidpad lap), N intervals
    (`graded`: three times denser at the end than at the start), h_scale the mean interval time at V0."""
    ribbon = load_track(ROOT / "tracks" / f"{track}.yaml")
    length = ribbon.length if track == "skidpad" else 150.0
    u = np.linspace(0.0, 1.0, N + 1)
    frames = ribbon.frames(length * ((2 * u - u**2 / 1.5) / (2 - 1 / 1.5) if graded else u))
    model = double_track.build(car)
    tr = transcribe(model, frames, MeshSettings(nodes=N, scheme=scheme), StartSettings(speed=V0),
                    ObjectiveSettings(), car.half_width, length / N / V0)
    return tr, model


def _solved(car, N: int, scheme: str = "radau", track: str = "short", graded: bool = False):
    tr, model = _sector(car, N, scheme, track, graded)
    solver = Solver(tr, TEST_SOLVER)
    w0 = tr.pack(cold_trajectory(model, car, tr.frames, collocation(scheme, 3), V0))
    out = solver.solve(w0, model.param_values)
    assert out.converged
    return tr, model, solver, out


@pytest.mark.parametrize("scheme,track", [("radau", "short"), ("legendre", "short"), ("radau", "skidpad")])
def test_the_same_mesh_gives_the_same_multipliers(car, scheme, track):
    """Onto its own mesh the resampling is the identity (rho = 1), for both schemes and for a closed
    lap's periodicity rows."""
    tr, _, _, out = _solved(car, 30, scheme, track)
    lam_w, lam_g = resample_multipliers(tr, out.lam_w, out.lam_g, tr)
    np.testing.assert_allclose(lam_w, out.lam_w, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lam_g, out.lam_g, rtol=0, atol=1e-15)


@pytest.mark.slow
def test_coarse_multipliers_approximate_the_fine_optimum(car):
    """From N = 40 to N = 80 the resampled multipliers of the collocation rows match the N = 80
    optimum's after the factor rho = 1/2: a least-squares factor within 10 % of 1 (it is near 2 without
    rho) and a relative error below 0.25 (measured: factor 0.995, error 0.024); the bound multiplier of
    the start speed (a pinned state: the costate, not scaled) within 10 % (1.070 against 1.051)."""
    coarse, model, _, out_c = _solved(car, 40)
    fine, _, _, out_f = _solved(car, 80)
    lam_w, lam_g = resample_multipliers(coarse, out_c.lam_w, out_c.lam_g, fine)
    rows = fine.state_rows().ravel()
    a, b = out_f.lam_g[rows], lam_g[rows]
    factor = float(a @ b / (b @ b))
    assert abs(factor - 1.0) < 0.1, factor
    assert np.linalg.norm(a - b) / np.linalg.norm(a) < 0.25
    i_vx = fine.slices["x"].start + model.state_names.index("vx")
    assert fine.lbw[i_vx] == fine.ubw[i_vx]
    assert out_f.lam_w[i_vx] == pytest.approx(lam_w[i_vx], rel=0.1)


@pytest.mark.slow
@pytest.mark.parametrize("graded", [False, True])
def test_dual_warm_start_reaches_the_fine_optimum_in_fewer_iterations(car, graded):
    """The fine mesh started from the coarse solution, primal and dual (`start_multipliers`), keeps the
    multipliers (their Lagrangian gradient is within DUAL_START_RATIO of the objective's) and reaches
    the same optimum as the primal-only warm start, in fewer iterations (measured, uniform coarse mesh:
    gradient ratio 1.44, 8 iterations against 27; the pushed primal start of the double-track's
    continuation 38). From a graded coarse mesh (spacing 3:1 along the sector) the node rows and
    bounds are scaled by the local spacings: gradient ratio 1.25, 10 iterations against 21 (pushed
    19); with the single h_scale ratio of commit 8d8846a the gradient ratio was 2.76."""
    coarse, model, _, out_c = _solved(car, 40, graded=graded)
    fine, _ = _sector(car, 80)
    col = collocation("radau", 3)
    w0 = fine.pack(resample(coarse.unpack(out_c.w), coarse.frames.s, col, fine.frames.s, col))
    solver = Solver(fine, TEST_SOLVER)
    p = model.param_values
    source = StageOutput(coarse, out_c, coarse.unpack(out_c.w))
    duals, facts = start_multipliers(fine, solver, w0, p, source)
    assert facts["start_multipliers"] == "resampled" and duals is not None
    assert facts["start_multiplier_ratio"] < 2.0
    dual = solver.solve(w0, p, lam_w0=duals[0], lam_g0=duals[1])
    primal = solver.solve(w0, p, primal_warm=True)
    assert dual.converged and primal.converged
    assert dual.objective == pytest.approx(primal.objective, rel=1e-7)
    assert dual.iterations < primal.iterations, (dual.iterations, primal.iterations)


@pytest.mark.slow
def test_inconsistent_multipliers_are_dropped(car):
    """Multipliers far from stationary at the start (the coarse ones times 100) are not used."""
    coarse, model, _, out_c = _solved(car, 40)
    fine, _ = _sector(car, 80)
    col = collocation("radau", 3)
    w0 = fine.pack(resample(coarse.unpack(out_c.w), coarse.frames.s, col, fine.frames.s, col))
    bad = StageOutput(coarse, dataclasses.replace(out_c, lam_g=100 * out_c.lam_g), coarse.unpack(out_c.w))
    duals, facts = start_multipliers(fine, Solver(fine, TEST_SOLVER), w0, model.param_values, bad)
    assert duals is None and facts["start_multipliers"] == "zero"
    assert facts["start_multiplier_ratio"] > 10.0


def test_levels_are_placed_in_equal_double_track_times():
    """`level_frames` under a uniform mesh: the level's nodes split the double-track's time into equal
    parts, so a stretch at a third of the speed gets three times the nodes per metre; under the demo's
    curvature placement the level is placed like the mesh."""
    from types import SimpleNamespace

    from mltp.config import load_run
    from mltp.strategy.continuation import level_frames, mesh_frames
    curved = load_run(ROOT / "configs" / "demo.yaml")
    frames = mesh_frames(curved)
    traj = SimpleNamespace(h=np.diff(frames.s) / 20.0)
    np.testing.assert_array_equal(level_frames(curved, frames, traj, 40).s, mesh_frames(curved, nodes=40).s)
    run = load_run(ROOT / "configs" / "demo.yaml", overrides=["mesh.placement=uniform"])
    frames = mesh_frames(run)
    s = frames.s
    mid = 0.5 * (s[:-1] + s[1:])
    v = np.where(mid < 0.5 * s[-1], 30.0, 10.0)
    traj = SimpleNamespace(h=np.diff(s) / v)
    level = level_frames(run, frames, traj, 40)
    t_nodes = np.interp(level.s, s, np.concatenate([[0.0], np.cumsum(traj.h)]))
    np.testing.assert_allclose(np.diff(t_nodes), traj.h.sum() / 40, rtol=1e-9)
    assert level.s[0] == s[0] and level.s[-1] == s[-1]
    fast, slow = np.diff(level.s)[:5].mean(), np.diff(level.s)[-5:].mean()
    assert fast / slow == pytest.approx(3.0, rel=1e-6)
