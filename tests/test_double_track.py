"""Double-track model (mltp.vehicle.double_track): static loads, load transfers, slope and crest,
and two closed-form laps solved by the OCP (steady skidpad, power-limited straight)."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from conftest import ROOT, G, ideal_car, solve_frames, straight_ribbon
from mltp.config import load_track
from mltp.ocp.transcription import road_vectors
from mltp.track.mesh import place_nodes
from mltp.track.ribbon import Ribbon
from mltp.vehicle import double_track, tyre
from mltp.vehicle.scales import car_scales

FL, FR, RL, RR = range(4)


def flat_road(model, omega=(0.0, 0.0, 0.0), gravity=(0.0, 0.0, -G)) -> np.ndarray:
    """A road vector (model.py: omega (3), gravity in {S} (3), then whatever else the interface carries)."""
    frames = straight_ribbon(20.0).frames(np.array([0.0, 10.0]))
    road = road_vectors(frames)[0].copy()
    assert road.size == model.dynamics.size1_in(3)
    road[0:3], road[3:6] = omega, gravity
    return road


def loads(model, car, *, v=1.0, X=0.0, Y=0.0, road=None, p=None):
    x = np.zeros(model.nx)
    x[model.state_names.index("vx")] = v
    x[6:10] = v / car.wheel_radius
    road = flat_road(model) if road is None else road
    out = model.outputs(x, [X, Y], [0.0, 0.0], road, model.param_values if p is None else p)
    return np.asarray(out[4]).ravel(), np.asarray(out[5]).ravel()


def test_static_loads_flat_road(car):
    c = replace(car, cl=0.0)
    model = double_track.build(c)
    fz, _ = loads(model, c)
    w = c.mass * G
    assert fz.sum() == pytest.approx(w, rel=1e-12)
    assert (fz[FL] + fz[FR]) / w == pytest.approx(c.b / c.wheelbase, rel=1e-12)
    assert fz[FL] == pytest.approx(fz[FR], rel=1e-12) and fz[RL] == pytest.approx(fz[RR], rel=1e-12)


def test_aero_loads_split_by_balance(car):
    model = double_track.build(car)
    v = 25.0
    fz, _ = loads(model, car, v=v)
    lift = 0.5 * car.rho_air * car.frontal_area * car.cl * v**2
    w = car.mass * G
    assert fz.sum() == pytest.approx(w + lift, rel=1e-12)
    assert fz[FL] + fz[FR] == pytest.approx(w * car.b / car.wheelbase + car.aero_balance * lift, rel=1e-12)
    # the balance is an NLP parameter: changing p changes the split, not the total
    p = model.param_values.copy()
    p[model.param_names.index("aero_balance")] = 0.2
    fz2, _ = loads(model, car, v=v, p=p)
    assert fz2.sum() == pytest.approx(fz.sum(), rel=1e-12)
    assert fz2[FL] + fz2[FR] == pytest.approx(w * car.b / car.wheelbase + 0.2 * lift, rel=1e-12)


def test_load_transfer_signs_and_sizes(car):
    c = replace(car, cl=0.0)
    model = double_track.build(c)
    fz0, _ = loads(model, c)
    h, l = c.cog_height, c.wheelbase
    X = -0.8 * c.mass * G  # braking
    fz, _ = loads(model, c, X=X)
    assert fz.sum() == pytest.approx(fz0.sum(), rel=1e-12)
    d_front = (fz[FL] + fz[FR]) - (fz0[FL] + fz0[FR])
    assert d_front > 0 and d_front == pytest.approx(-h * X / l, rel=1e-12)  # braking loads the front
    Y = 1.2 * c.mass * G  # left turn: centripetal force to +y
    fz, _ = loads(model, c, Y=Y)
    assert fz[FR] > fz[FL] and fz[RR] > fz[RL]  # the outside (right) wheels are loaded
    # roll balance: the side-to-side differences carry the overturning moment h Y
    moment = (fz[FR] - fz[FL]) * c.track_front / 2 + (fz[RR] - fz[RL]) * c.track_rear / 2
    assert moment == pytest.approx(h * Y, rel=1e-12)
    share = (fz[FR] - fz[FL]) * c.track_front / 2 / moment
    assert share == pytest.approx(c.roll_stiffness_front, rel=1e-12)


def test_grade_and_crest(car):
    c = replace(car, cl=0.0, cd=0.0)
    model = double_track.build(c)
    # a real 10 % climb from the ribbon: normal load m g cos(theta), gravity decelerates by g sin(theta)
    x = np.linspace(0.0, 100.0, 51)
    zero = np.zeros_like(x)
    ribbon = Ribbon.from_samples(
        x, zero, 0.1 * x, zero, zero + 3, zero + 3, closed=False, name="grade")
    frames = ribbon.frames(np.array([40.0, 60.0]))
    road = road_vectors(frames)[0]
    theta = math.atan(0.1)
    fz, extra = loads(model, c, road=road)
    assert fz.sum() == pytest.approx(c.mass * G * math.cos(theta), rel=1e-9)
    assert extra[0] == pytest.approx(-G * math.sin(theta), rel=1e-9)  # ax with X = 0, no drag
    # a crest of radius 50 m (omega_y = +1/50 per metre) at 15 m/s unloads by m v^2 / R
    v, radius = 15.0, 50.0
    fz, _ = loads(model, c, v=v, road=flat_road(model, omega=(0.0, 1 / radius, 0.0)))
    assert fz.sum() == pytest.approx(c.mass * (G - v**2 / radius), rel=1e-12)
    fz, _ = loads(model, c, v=v, road=flat_road(model, omega=(0.0, -1 / radius, 0.0)))  # a dip loads
    assert fz.sum() == pytest.approx(c.mass * (G + v**2 / radius), rel=1e-12)


def test_skidpad_steady_state(car):
    """Closed skidpad lap against T = 2 pi sqrt(R_path / (mu g)) for a point mass on a friction circle.

    Car: `ideal_car` (load-insensitive, camber-free tyre, mu_x = mu_y = 1.6, no aero) with the CoM on the
    ground (h = 0: no load transfer, so the open differential's equal rear drive forces do not strand
    grip on the unloaded inner wheel; with h = 0.28 m the lap is 5.6 % slower than the closed form).
    Tolerance, from the solution's tyre budget: the rear axle must supply, besides its lateral share
    (yaw balance a F_yf = b F_yr), the drive force X = m a_c |beta| + F_yf sin(delta) ~ 0.25 mu F_zr
    (the car is yawed into the turn and the steered front wheels' force has a rearward component), and
    at that slip the Magic Formula's cosine weights put the rear resultant ~2 % inside mu F_z: a_c is ~5 %
    below mu g, T ~2.6 % above the closed form. Lower bound: no tyre resultant exceeds mu Fz by more than
    1.2e-4 (test_tyre), so T >= T0 (1 - 1e-4).
    """
    mu = 1.6
    c = replace(ideal_car(car, mu), cog_height=0.0)
    model = double_track.build(c)
    ribbon = load_track(ROOT / "tracks" / "skidpad.yaml")
    frames = ribbon.frames(place_nodes(ribbon, nodes=50))
    sol = solve_frames(model, c, frames, nodes_speed=None)
    assert sol.status == "converged"
    x = sol.traj.x
    n = x[:, 1]
    n_inner = frames.width_left - c.half_width  # anticlockwise: the inside is to the left (+n)
    np.testing.assert_allclose(n, n_inner, atol=1e-5)  # drives the inner limit
    r_path = float(np.mean(1.0 / frames.omega[:, 2] - n))
    t0 = 2 * math.pi * math.sqrt(r_path / (mu * G))
    ratio = sol.time / t0
    assert 1 - 1e-4 <= ratio <= 1.035, f"skidpad lap {sol.time:.4f} s vs closed form {t0:.4f} s"
    # steady state: constant speed; the lap is the circle at that speed, and a_c = v^2 / R_path
    speed = np.hypot(x[:, 3], x[:, 4])
    assert np.ptp(speed) < 1e-3 * speed.mean()
    assert sol.time == pytest.approx(2 * math.pi * r_path / speed.mean(), rel=1e-4)
    road = road_vectors(frames)
    u_node = np.vstack([sol.traj.u, sol.traj.u[-1:]])
    out = model.outputs.map(frames.n_intervals + 1)(x.T, sol.traj.zn.T, u_node.T, road.T,
                                                     np.tile(model.param_values[:, None], frames.n_intervals + 1))
    extra = np.asarray(out[5])
    a_c = np.hypot(extra[0], extra[1])
    np.testing.assert_allclose(a_c, speed**2 / r_path, rtol=2e-3)
    fx, fy, fz = extra[2:6], extra[6:10], np.asarray(out[4])
    use = np.hypot(fx, fy) / (mu * fz)
    assert np.all(use[2:] > 0.96) and np.all(use <= 1 + 2e-4)  # the rear axle is at its limit


def test_power_limited_straight(car):
    """600 m straight, start at v_top = (2 P / (rho cd A))^(1/3): the car can only hold full power.

    The slip of the driven wheels costs power, T+ w = F v (1 + kappa), and so does the smoothed split
    of eq. 18: T+ = (T + sqrt(T^2 + eps^2)) / 2 leaves T - T+ = -eps^2 / (4 T+) of brake torque, so the
    net torque is T = T+ - eps^2 / (4 T+). The speed relaxes from v_top towards v_eq with
    T(v_eq) = q v_eq^2 R and T+ w = P. Reference: the 1D quasi-steady model
    m_eff v dv/ds = T / R - q v^2 (m_eff = m + 4 I_w / R^2) with T+ = P R / (v (1 + kappa(v))), kappa
    from the pure-slip Magic Formula at the rear loads (static + h X / l) and the rear wheels' share
    of T. Tolerance 0.2 % on the time: the free initial
    wheel speeds of the open start (see test_transcription) give the car up to ~1.5 kJ of wheel energy
    (0.5 % of its kinetic energy), which the 1D model lacks; collocation error on this smooth
    solution is far smaller.
    """
    c = replace(car, cl=0.0, camber_front=0.0, camber_rear=0.0)
    model = double_track.build(c)
    q = 0.5 * c.rho_air * c.cd * c.frontal_area
    v_top = (c.max_power / q) ** (1 / 3)
    ribbon = straight_ribbon(600.0)
    frames = ribbon.frames(np.linspace(0.0, ribbon.length, 61))
    sol = solve_frames(model, c, frames, nodes_speed=v_top, start_n=0.0)
    assert sol.status == "converged"

    eps, R = car_scales(c).torque_split_eps, c.wheel_radius

    def drive(T):  # T+ of the net torque T
        return 0.5 * (T + math.sqrt(T * T + eps * eps))

    def kappa(v):
        T = q * v**2 * R  # steady: net wheel torque = drag
        fx = (0.5 * drive(T) + 0.5 * (1 - c.brake_balance) * (T - drive(T))) / R  # per rear wheel
        fz = 0.5 * (c.mass * G * c.a + c.cog_height * q * v**2) / c.wheelbase
        return brentq(lambda k: float(tyre.pure_longitudinal(c.tyre, fz, k, 0.0)) - fx, 0.0, 0.5)

    def net_force(v):
        t_drive = c.max_power * R / (v * (1 + kappa(v)))
        return (t_drive - eps**2 / (4 * t_drive)) / R

    v_eq = brentq(lambda v: net_force(v) - q * v**2, 0.9 * v_top, v_top)
    m_eff = c.mass + 4 * c.wheel_inertia / c.wheel_radius**2
    ode = solve_ivp(lambda s, y: [(net_force(y[0]) - q * y[0] ** 2) / (m_eff * y[0]), 1 / y[0]],
                    (0.0, ribbon.length), [v_top, 0.0], rtol=1e-10, atol=1e-10)
    t_ref = ode.y[1, -1]
    vx = sol.traj.x[:, 3]
    assert np.all(vx <= v_top + 1e-6) and vx[-1] == pytest.approx(ode.y[0, -1], abs=0.02)
    assert v_eq < vx[-1] < v_eq + 0.05
    assert ribbon.length / v_top < sol.time
    assert sol.time == pytest.approx(t_ref, rel=2e-3), (sol.time, t_ref, ribbon.length / v_top)
    np.testing.assert_allclose(sol.traj.x[:, 1], 0.0, atol=0.05)  # straight ahead
