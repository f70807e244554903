"""Any car: the shipped car library solves, the numerics are car-relative (a car scaled by k gives
the same lap), random plausible cars converge, and the quasi-steady start balances the car."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from mltp.config import load_car, load_run
from mltp.ocp.collocation import collocation
from mltp.ocp.settings import MeshSettings, ObjectiveSettings, SolverSettings, StartSettings
from mltp.ocp.solver import solve
from mltp.ocp.transcription import transcribe
from mltp.ocp.warmstart import cold_trajectory, corridor_middle
from mltp.pipeline import solve_case
from mltp.track.ribbon import Ribbon
from mltp.vehicle import double_track, tyre
from mltp.vehicle.params import CarParams
from mltp.vehicle.scales import car_scales

ROOT = Path(__file__).resolve().parents[1]
CARS = sorted((ROOT / "cars").glob("*.yaml"))
SOLVER = SolverSettings(compile=False, threads=1, max_iter=1000, continuation=False)


def scaled(car: CarParams, k: float) -> CarParams:
    """Every mass, inertia, force, torque, power, frontal area and the tyre's Fz0 times k: the same
    accelerations at every state (Magic Formula forces are proportional to Fz at fixed Fz/Fz0)."""
    return replace(car, mass=k * car.mass, inertia_xx=k * car.inertia_xx, inertia_yy=k * car.inertia_yy,
                   inertia_zz=k * car.inertia_zz, wheel_inertia=k * car.wheel_inertia, wheel_mass=k * car.wheel_mass,
                   frontal_area=k * car.frontal_area, max_brake_torque=k * car.max_brake_torque,
                   max_drive_torque=k * car.max_drive_torque, max_power=k * car.max_power,
                   tyre=replace(car.tyre, Fz0=k * car.tyre.Fz0))


def oval(length_straight: float = 120.0, radius: float = 30.0, width: float = 10.0) -> Ribbon:
    """A closed flat oval: two straights joined by half circles."""
    ds = 2.0
    n_s, n_c = int(length_straight / ds), int(np.pi * radius / ds)
    pts = []
    for i in range(n_s):
        pts.append((i * ds, -radius))
    for i in range(n_c):
        a = -np.pi / 2 + np.pi * i / n_c
        pts.append((length_straight + radius * np.cos(a), radius * np.sin(a)))
    for i in range(n_s):
        pts.append((length_straight - i * ds, radius))
    for i in range(n_c):
        a = np.pi / 2 + np.pi * i / n_c
        pts.append((radius * np.cos(a), radius * np.sin(a)))
    x, y = np.array(pts).T
    zero = np.zeros_like(x)
    return Ribbon.from_samples(x, y, zero, zero, zero + width / 2, zero + width / 2, closed=True, name="oval")


def lap_nlp(car: CarParams, ribbon: Ribbon, nodes: int):
    """The closed-lap NLP of `car` on `ribbon` and its quasi-steady start (scaled variables)."""
    model = double_track.build(car)
    frames = ribbon.frames(np.linspace(0.0, ribbon.length, nodes + 1))
    mesh = MeshSettings(nodes=nodes)
    h_scale = ribbon.length / nodes / car_scales(car).speed
    tr = transcribe(model, frames, mesh, StartSettings(), ObjectiveSettings(), car.half_width, h_scale)
    return tr, model, tr.pack(cold_trajectory(model, car, frames, collocation("radau", 3), None))


def solve_lap(car: CarParams, ribbon: Ribbon, nodes: int):
    tr, model, w0 = lap_nlp(car, ribbon, nodes)
    out = solve(tr, w0, model.param_values, SOLVER)
    return out, float(np.sum(tr.unpack(out.w).h))


@pytest.mark.slow
@pytest.mark.parametrize("path", CARS, ids=[p.stem for p in CARS])
def test_every_shipped_car_solves_a_closed_lap(path, tmp_path):
    """Each car of the library validates (its hardpoints against its chassis) and drives a closed lap
    of the shipped circuit, through the whole pipeline, at a lap speed below its top speed."""
    cfg = {"car": str(path), "track": str(ROOT / "tracks" / "circuit.yaml"), "model": "dt",
           "mesh": {"nodes": 120, "placement": "uniform"},
           "solver": {"compile": False, "threads": 1, "continuation": False}}
    (tmp_path / "run.yaml").write_text(yaml.safe_dump(cfg))
    run = load_run(tmp_path / "run.yaml")
    m = solve_case(run).models["dt"]
    assert m.status == "converged", (path.stem, m.status, m.iterations)
    speed = np.asarray(m.channels["speed"].data)
    assert car_scales(run.car).top_speed > speed.max() > speed.min() > 5.0
    mean_speed = run.ribbon.length / m.lap_time
    assert 10.0 < mean_speed < 80.0


@pytest.mark.slow
def test_scaled_car_gives_the_same_lap():
    """The FSAE car scaled by k = 0.5 and 5 gives the lap of k = 1 to 1e-6 relative: every width,
    scale and bound is relative to the car, so the scaled NLP (bounds, objective and rows at the
    start) is the same to rounding, and at k = 0.5 (exact in binary) the same bit for bit, to
    the iteration. The iteration count at k = 5 is not compared: IPOPT's path from this cold start
    turns on the last bits (docs/performance.md, 2026-12-24)."""
    car = load_car(ROOT / "cars" / "fsae.yaml")
    ribbon = oval()
    base, t_base = solve_lap(car, ribbon, 100)
    assert base.status == "converged"
    tr1, model1, w1 = lap_nlp(car, ribbon, 100)
    f1, g1 = _nlp_at(tr1, w1, model1.param_values)
    for k in (0.5, 5.0):
        tr_k, model_k, _ = lap_nlp(scaled(car, k), ribbon, 100)
        for a, b in ((tr_k.lbw, tr1.lbw), (tr_k.ubw, tr1.ubw), (tr_k.lbg, tr1.lbg), (tr_k.ubg, tr1.ubg)):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0.0)
        f_k, g_k = _nlp_at(tr_k, w1, model_k.param_values)
        assert f_k == pytest.approx(f1, rel=1e-12)
        np.testing.assert_allclose(g_k, g1, rtol=1e-9, atol=1e-9 * np.max(np.abs(g1)))
        out, t_k = solve_lap(scaled(car, k), ribbon, 100)
        assert out.status == "converged"
        assert abs(t_k - t_base) <= 1e-6 * t_base, (k, t_k, t_base)
        if k == 0.5:
            assert out.iterations == base.iterations and t_k == t_base


def _nlp_at(tr, w, p):
    import casadi as ca

    nlp = tr.nlp
    fg = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    f, g = fg(w, p)
    return float(f), np.asarray(g).ravel()


def _random_car(rng: np.random.Generator, cars: list[CarParams]) -> CarParams:
    """A plausible car between two library cars: each figure drawn between the two cars' values."""
    a, b = rng.choice(len(cars), size=2, replace=False)
    ca_, cb = cars[a], cars[b]
    t = rng.uniform()

    def mix(x, y):
        return float(np.exp((1 - t) * np.log(x) + t * np.log(y))) if x > 0 and y > 0 else (1 - t) * x + t * y
    fields = {f: mix(getattr(ca_, f), getattr(cb, f)) for f in (
        "mass", "inertia_xx", "inertia_yy", "inertia_zz", "cog_height", "wheelbase", "track_front", "track_rear",
        "half_width", "wheel_radius", "wheel_inertia", "wheel_mass", "steering_ratio", "max_steer",
        "frontal_area", "cd", "cl", "max_brake_torque", "max_drive_torque", "max_power")}
    fields["a"] = (ca_.a / ca_.wheelbase * (1 - t) + cb.a / cb.wheelbase * t) * fields["wheelbase"]
    tyre_mix = {f: mix(getattr(ca_.tyre, f), getattr(cb.tyre, f)) for f in ("Fz0", "pDx1", "pDy1", "pKx1", "pKy1")}
    return replace(ca_, name="random", tyre=replace(ca_.tyre, **tyre_mix), **fields)


@pytest.mark.slow
def test_random_plausible_cars_converge():
    """Cars drawn between the library's classes (seeded) each converge on a closed oval."""
    rng = np.random.default_rng(29)
    cars = [load_car(p) for p in CARS]
    ribbon = oval()
    for _ in range(4):
        car = _random_car(rng, cars)
        out, lap = solve_lap(car, ribbon, 60)
        assert out.status == "converged", (car.mass, car.max_power, out.status, out.iterations)
        assert ribbon.length / lap < car_scales(car).top_speed


def test_quasi_steady_start_balances_the_wheels_and_forces():
    """The trim's slips give, through the Magic Formula, the tyre forces that hold the car: each wheel's
    F_x equals its torque over R (quasi-static spin), and the lateral forces sum to m v^2 kappa."""
    car = load_car(ROOT / "cars" / "gt.yaml")
    ribbon = oval(radius=60.0)
    frames = ribbon.frames(np.linspace(0.0, ribbon.length, 81))
    model = double_track.build(car)
    v = np.full(81, 25.0)
    kappa = frames.omega[:, 2]
    ax = np.where(kappa == 0, 2.0, 0.0)
    x, z, u = model.initial_guess(frames, v, kappa, ax)
    xdot, alg = (np.asarray(a) for a in model.dynamics.map(81)(
        x.T, z.T, u.T, _roads(frames), np.tile(model.param_values[:, None], (1, 81))))
    weight = car.mass * 9.81
    assert np.max(np.abs(alg)) < 0.02 * weight  # X, Y residuals: the combined-slip loss only
    wheel_rate = xdot[6:10] * car.wheel_inertia  # I omega_dot = T_i - R F_x,i
    assert np.max(np.abs(wheel_rate)) < 0.02 * car_scales(car).torque


def _roads(frames):
    from mltp.ocp.transcription import road_vectors
    return road_vectors(frames).T


def test_guess_keeps_to_the_corridor():
    """Where the centre line lies closer to an edge than the car's half-width, the guess moves in."""
    ribbon = oval()
    frames = ribbon.frames(np.linspace(0.0, ribbon.length, 41))
    frames = replace(frames, width_left=np.full(41, 0.5), width_right=np.full(41, 9.5))
    n = corridor_middle(frames, 1.0)
    assert np.allclose(n, -0.5)
    wide = replace(frames, width_left=np.full(41, 5.0), width_right=np.full(41, 5.0))
    assert np.allclose(corridor_middle(wide, 1.0), 0.0)


def test_peak_slip_is_where_the_force_peaks():
    car = load_car(ROOT / "cars" / "fsae.yaml")
    k_peak = tyre.peak_slip_ratio(car.tyre, (1.0, 1.0))
    f = [float(tyre.pure_longitudinal(car.tyre, car.tyre.Fz0, k, 0.0)) for k in (k_peak - 0.01, k_peak, k_peak + 0.01)]
    assert f[1] >= f[0] and f[1] >= f[2]
