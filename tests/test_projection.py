"""Newton projection of a mapped start onto the vertical subsystem's collocation equations
(mltp.ocp.projection), on the shipped hill-climb's first 120 m (slope, crest) at 2 m."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp
import yaml
from conftest import ROOT, TEST_SOLVER

from mltp.config import load_run
from mltp.ocp.collocation import collocation
from mltp.ocp.projection import project_states, subsystem_indices
from mltp.ocp.solver import Solver
from mltp.ocp.warmstart import cold_trajectory
from mltp.pipeline import build_multibody, setup_vector
from mltp.strategy.continuation import mapped_start, mesh_frames
from mltp.strategy.stage import start_vector, transcribe_stage
from mltp.vehicle import double_track


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    folder = tmp_path_factory.mktemp("projection")
    config = folder / "hill.yaml"
    config.write_text(yaml.safe_dump({"car": str(ROOT / "cars" / "fsae.yaml"),
                                      "track": str(ROOT / "tracks" / "hillclimb.yaml"), "model": "aba",
                                      "mesh": {"spacing_m": 2.0, "placement": "uniform"}}))
    run = load_run(config)
    frames = mesh_frames(run)
    keep = frames.s <= 120.0  # the first 60 intervals
    sector = type(frames)(frames.name, False, float(frames.s[keep][-1]), *(a[keep] for a in (
        frames.s, frames.origin, frames.rotation, frames.euler_zyx, frames.omega, frames.width_left,
        frames.width_right)))
    return run, sector


def _residuals(tr, w, p):
    """g from the transcription's own interval functions (not the Jacobian Function projected with)."""
    return np.asarray(ca.Function("g", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["g"]])(w, p)).ravel()


@pytest.mark.slow
def test_projected_start_solves_the_vertical_collocation_equations_and_keeps_everything_else(case):
    run, frames = case
    dt, aba = double_track.build(run.car), build_multibody(run)
    col = collocation("radau", 3)
    guess = mapped_start(cold_trajectory(dt, run.car, frames, col, 15.0), frames, dt, aba, run.car, col, run.settings)
    tr = transcribe_stage(aba, run.car, frames, run.settings)
    p = setup_vector(run.car)
    solver = Solver(tr, dataclasses.replace(TEST_SOLVER, project_start=True))
    w0 = tr.pack(guess)
    rows, cols = subsystem_indices(tr, aba.vertical_states)
    assert len(rows) == len(cols) == tr.N * 3 * len(aba.vertical_states)
    assert len(np.unique(rows)) == len(rows) and len(np.unique(cols)) == len(cols)
    g0 = _residuals(tr, w0, p)
    assert np.abs(g0[rows]).max() > 1.0  # the point-wise balanced mapping is not a solution along the mesh

    w, info = project_states(tr, w0, p, solver.jacobian, aba.vertical_states)
    g = _residuals(tr, w, p)
    assert np.abs(g[rows]).max() < 1e-8 and info.residual_after < 1e-8 < 1.0 < info.residual_before
    assert 0 < info.iterations <= 12
    others = np.setdiff1d(np.arange(tr.n_variables), cols)
    assert np.array_equal(w[others], w0[others])  # planar motion, wheel speeds, controls, times, node 0
    assert np.all(w[cols] >= tr.lbw[cols]) and np.all(w[cols] <= tr.ubw[cols])

    same, none = start_vector(tr, solver, guess, p, project=False)
    assert none is None and np.array_equal(same, w0)
    projected, again = start_vector(tr, solver, guess, p, project=True)
    assert np.array_equal(projected, w) and again == info
    off = Solver(tr, TEST_SOLVER)  # the setting's default: no projection
    same, none = start_vector(tr, off, guess, p, project=True)
    assert not TEST_SOLVER.project_start and none is None and np.array_equal(same, w0)


@pytest.mark.slow
def test_subsystem_of_a_legendre_mesh_includes_the_continuity_rows(case):
    run, frames = case
    aba = build_multibody(run)
    settings = dataclasses.replace(run.settings, mesh=dataclasses.replace(run.settings.mesh, scheme="legendre"))
    tr = transcribe_stage(aba, run.car, frames, settings)
    rows, cols = subsystem_indices(tr, aba.vertical_states)
    n = len(aba.vertical_states)
    assert len(rows) == len(cols) == tr.N * 4 * n
    solver = Solver(tr, TEST_SOLVER)
    _, J = solver.jacobian(np.zeros(tr.n_variables), setup_vector(run.car))
    A = J.tocsr()[rows][:, cols]
    assert A.shape == (len(rows), len(cols))
    # each interval's block: its 3 points' collocation rows and its continuity rows, in its own columns
    k = 7
    block = A[k * 4 * n:(k + 1) * 4 * n]
    assert set(block.nonzero()[1]) <= set(range(k * 4 * n - n, (k + 1) * 4 * n))


class _Scalar:
    """A transcription of one interval with one state and no own collocation points (variables: the
    state at node 0 and node 1; one collocation row), for a residual with a known Newton failure."""

    n_variables = 2
    lbw, ubw = np.full(2, -1e3), np.full(2, 1e3)

    def state_variables(self):
        return np.array([[0], [1]]), np.zeros((1, 0, 1), dtype=int)

    def state_rows(self):
        return np.zeros((1, 1, 1), dtype=int)


def test_levenberg_marquardt_takes_over_where_no_fraction_of_newtons_step_helps():
    """r(v) = arctan(v1 - 1) from v1 - 1 = 1000: Newton's step lands at -1.6e6 and every fraction of
    it down to 1/256 still lands where |r| is larger (as on the hill-climb's 1 m mesh), so the damped
    Newton method alone stops at once; the Levenberg-Marquardt steps must carry on to the root, with
    the node-0 variable untouched."""
    def jacobian(v, p):
        x = v[1] - 1.0
        return np.array([np.arctan(x)]), sp.csr_matrix(np.array([[0.0, 1.0 / (1.0 + x * x)]]))

    w0 = np.array([5.0, 1001.0])
    x0 = w0[1] - 1.0
    newton = np.arctan(x0) * (1.0 + x0 * x0)
    assert all(abs(np.arctan(x0 - newton / 2**k)) > np.arctan(x0) for k in range(9))
    w, info = project_states(_Scalar(), w0, np.zeros(0), jacobian, (0,))
    assert abs(w[1] - 1.0) < 1e-8 and info.residual_after < 1e-8 and info.residual_before == np.arctan(x0)
    assert w[0] == 5.0 and 0 < info.iterations < 30
