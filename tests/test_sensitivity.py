"""Envelope-theorem sensitivities against central finite differences of re-solves, and the
setup optimisation against a sweep over the same range."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mltp.config import load_run
from mltp.case_solver import CaseSolver
from mltp.pipeline import Optimize, solve_case

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "configs" / "demo.yaml"
BASE = ["mesh.nodes=40", "mesh.spacing_m=null", "solver.tol=1e-10",
        "sensitivities=[car.brakes.balance, car.aero.balance, car.aero.cl, car.chassis.mass_kg]"]


@pytest.fixture(scope="module")
def nominal():
    run = load_run(DEMO, BASE)
    solver = CaseSolver(run)
    result, warm = solver.solve(run)
    assert result.converged
    return run, solver, result.models["dt"], warm


@pytest.mark.parametrize("key, field", [("car.brakes.balance", "brake_balance"), ("car.aero.balance", "aero_balance")])
def test_envelope_matches_central_differences(nominal, key, field):
    run, solver, res, warm = nominal
    h = 1e-3
    objective, lap = [], []
    for sign in (1, -1):
        point = load_run(DEMO, [*BASE, f"{key}={getattr(run.car, field) + sign * h}"])
        r, _ = solver.solve(point, warm=warm)
        m = r.models["dt"]
        assert m.converged
        objective.append(m.attrs["objective"])
        lap.append(m.lap_time)
    fd = (objective[0] - objective[1]) / (2 * h)
    assert res.sensitivities[key] == pytest.approx(fd, rel=1e-4, abs=1e-6)
    # the control-rate penalties move too, so the sector time's own slope differs, but not in sign
    fd_lap = (lap[0] - lap[1]) / (2 * h)
    assert np.sign(fd_lap) == np.sign(res.sensitivities[key])


def test_sensitivities_are_written_and_only_those_marked(nominal, tmp_path):
    import h5py

    from mltp.results.h5io import write_result

    run = load_run(DEMO, [*BASE[:2], "sensitivities=[car.aero.cl]"])
    result = solve_case(run)
    assert set(result.models["dt"].sensitivities) == {"car.aero.cl"}
    assert result.models["dt"].sensitivities["car.aero.cl"] < 0  # more downforce, faster
    path = write_result(tmp_path / "r.h5", result)
    with h5py.File(path) as f:
        assert f["dt/sensitivities"].attrs["car.aero.cl"] == result.models["dt"].sensitivities["car.aero.cl"]


@pytest.mark.slow
def test_optimum_beats_the_sweep_and_is_stationary(nominal):
    run, solver, _, warm = nominal
    lo, hi = 0.35, 0.55
    best = solve_case(run, optimize=Optimize("car.aero.balance", lo, hi)).models["dt"]
    assert best.converged
    value = best.attrs["optimized_value"]
    assert lo + 1e-3 < value < hi - 1e-3  # interior on this sector
    assert abs(best.sensitivities["car.aero.balance"]) < 1e-6
    for v in np.linspace(lo, hi, 5):
        r, _ = solver.solve(load_run(DEMO, [*BASE, f"car.aero.balance={v}"]), warm=warm)
        assert best.attrs["objective"] <= r.models["dt"].attrs["objective"] + 1e-6, v


@pytest.mark.slow
def test_multibody_optimum_beats_its_sweep_and_is_stationary():
    """`--optimize` with the multibody model: the double-track stays at the configured setup (it starts
    the multibody), the multibody's aero balance becomes a decision variable. Solved to tol 1e-8: at
    an interior optimum the parameter's multiplier is a stationarity residual, of the order of the
    dual tolerance (2.1e-6 measured at the default 1e-6). On the demo's own node placement (N = 40):
    the uniform 40-interval mesh does not resolve the banked corner for the multibody, whose
    optimisation there ends in a slower local optimum."""
    base = [*BASE[:2], "solver.tol=1e-8", "sensitivities=[car.aero.balance]"]
    run = load_run(DEMO, base)
    lo, hi = 0.25, 0.55
    result = solve_case(run, model="aba", optimize=Optimize("car.aero.balance", lo, hi))
    best = result.models["aba"]
    assert best.converged and result.models["dt"].converged
    assert "optimized_parameter" not in result.models["dt"].attrs
    value = best.attrs["optimized_value"]
    assert lo + 1e-3 < value < hi - 1e-3
    assert abs(best.sensitivities["car.aero.balance"]) < 1e-6
    solver = CaseSolver(run, "aba")
    warm = None
    for v in (lo, value - 0.05, value + 0.05, hi):
        r, warm = solver.solve(load_run(DEMO, [*base, f"car.aero.balance={v}"]), warm=warm)
        assert r.models["aba"].converged
        assert best.attrs["objective"] <= r.models["aba"].attrs["objective"] + 1e-6, v
