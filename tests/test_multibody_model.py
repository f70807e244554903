"""The multibody (ABA) vehicle model: static equilibrium, derivatives, simulation, energy."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mltp.config import build_car, read_car_file
from mltp.config.build import build_suspension
from mltp.ocp.transcription import road_vectors
from mltp.spatial import translation
from mltp.track.frames import TrackFrames
from mltp.vehicle.contact import RoadPlane, tyre_contact
from mltp.vehicle.multibody import N_STATES, aba, tree_kinematics
from mltp.vehicle.multibody_model import (
    I_OMEGA,
    I_VX,
    I_Z,
    STATIC_ROWS,
    MultibodyVehicle,
    build,
)
from mltp.vehicle.params import PARAMETER_FIELDS, setup_parameters

CAR_FILE = Path(__file__).resolve().parents[1] / "cars" / "fsae.yaml"
G = 9.81


@pytest.fixture(scope="module")
def car_and_suspension():
    cf = read_car_file(CAR_FILE)
    return build_car(cf), build_suspension(cf)


@pytest.fixture(scope="module")
def model(car_and_suspension):
    return build(*car_and_suspension)


def flat_frames(length=60.0, n=12) -> TrackFrames:
    s = np.linspace(0.0, length, n + 1)
    zeros = np.zeros((n + 1, 3))
    return TrackFrames("flat", False, length, s, np.column_stack([s, 0 * s, 0 * s]),
                       np.repeat(np.eye(3)[None], n + 1, axis=0), zeros, zeros,
                       np.full(n + 1, 4.0), np.full(n + 1, 4.0))


def test_design_preload_static_equilibrium(car_and_suspension):
    """At rest on a flat road the tyres carry m g with the axle split m g b / l, m g a / l, and
    every acceleration of chassis and suspension vanishes at the design position z = 0."""
    car, sus = car_and_suspension
    mv = MultibodyVehicle.from_setup(car, sus)
    l0, x = mv.design_preload()
    F = mv.accelerations_function(friction=False, torques=False)
    x_dot, fz, _ = F(x, [0.0, 0.0], np.zeros(3), [0.0, 0.0, 1.0], mv.setup_values(), l0, 0.0)
    x_dot, fz = np.asarray(x_dot).ravel(), np.asarray(fz).ravel()
    assert np.isclose(fz.sum(), car.mass * G, rtol=1e-9)
    split = car.mass * G / (2 * car.wheelbase) * np.array([car.b, car.b, car.a, car.a])
    assert np.allclose(fz, split, atol=0.5)  # the CoM moves 0.2 mm with the static pitch
    assert np.allclose(x_dot[6:20], 0.0, atol=1e-9)
    # the tyres are deflected by about their load / k_t, the car is level to a milliradian
    assert np.allclose(mv.tyre.unloaded_radius - translation_heights(mv, x), fz / sus.tyre_radial_stiffness,
                       atol=2e-4)
    assert abs(x[4]) < 1e-3 and abs(x[5]) < 1e-12


def test_design_does_not_depend_on_the_brake_balance(car_and_suspension):
    """The design preload is a property of the car at rest, where no wheel torque acts: the same
    for every brake balance (a setup parameter of the NLP, so that a sweep reuses the model and
    its compiled derivatives)."""
    car, sus = car_and_suspension
    designs = [MultibodyVehicle.from_setup(replace(car, brake_balance=k), sus).design_preload() for k in (0.5, 0.7)]
    np.testing.assert_array_equal(designs[0][0], designs[1][0])
    np.testing.assert_array_equal(designs[0][1], designs[1][1])


def translation_heights(mv, x) -> np.ndarray:
    kin = tree_kinematics(mv.tree, x, 0.0, 0.0, 0.0)
    return np.array([float(translation(c.g_gh)[2]) for c in kin.corners])


def test_static_solve_under_downforce(car_and_suspension):
    """The guess's static solve: zero accelerations, the load is weight plus downforce, and the
    downforce compresses the suspension (z > 0) by about its share over the ride rate."""
    car, sus = car_and_suspension
    mv = MultibodyVehicle.from_setup(car, sus)
    l0, x_design = mv.design_preload()
    static = mv.static_solver(l0, x_design)
    assert np.allclose(static(0.0)[I_Z:I_Z + 4], 0.0, atol=1e-5)  # the torque split's residue at T = 0
    v = 20.0
    x = static(v)
    F = mv.accelerations_function(friction=False)
    p = mv.setup_values()
    p[PARAMETER_FIELDS.index("cd")] = 0.0  # the static solve holds the car without drag
    x_dot, fz, _ = F(x, [0.0, 0.0], np.zeros(3), [0.0, 0.0, 1.0], p, l0, v)
    x_dot, fz = np.asarray(x_dot).ravel(), np.asarray(fz).ravel()
    assert np.allclose(x_dot[list(STATIC_ROWS)], 0.0, atol=1e-9)
    lift = 0.5 * car.rho_air * car.frontal_area * car.cl * v**2
    assert np.isclose(fz.sum(), car.mass * G + lift, rtol=1e-6)
    assert np.all(x[I_Z:I_Z + 4] > 0.002) and np.all(x[I_Z:I_Z + 4] < 0.02)


def test_full_model_at_rest_speed_is_in_equilibrium(model):
    """The model's own guess at 1 m/s (zero controls, rolling wheels): chassis and suspension
    accelerations are small (only camber thrust and the torque-split smoothing act)."""
    fr = flat_frames()
    v = np.full(len(fr.s), 1.0)
    X, Z, U = model.initial_guess(fr, v, np.zeros_like(v), np.zeros_like(v))
    road = road_vectors(fr)
    x_dot, alg = model.dynamics(X[3], Z[3], [0.0, 0.0], road[3], model.param_values)
    x_dot = np.asarray(x_dot).ravel()
    assert alg.shape == (0, 1)
    drag = 0.5 * 1.2 * 1.1 * 1.2 * 1.0**2 / 280.0  # cars/fsae.yaml: rho, A, cd; m
    assert np.isclose(x_dot[I_VX], -drag, rtol=0.05)
    assert np.allclose(x_dot[7:12], 0.0, atol=1e-3)
    assert np.allclose(x_dot[16:20], 0.0, atol=0.05)  # 5 mm/s^2 of unsprung accel, < 1 um of travel
    speed, vx, vy, r, fz, extra = (np.asarray(o).ravel() for o in
                                   model.outputs(X[3], Z[3], [0.0, 0.0], road[3], model.param_values))
    assert np.isclose(fz.sum(), 280.0 * G + 0.5 * 1.2 * 1.1 * 3.0, rtol=1e-6)  # weight + lift
    assert np.isclose(vx[0], 1.0) and np.isclose(speed[0], 1.0)


def test_dynamics_symbolic_equals_numeric_and_jacobian(model):
    fr = flat_frames()
    v = np.full(len(fr.s), 15.0)
    X, Z, _ = model.initial_guess(fr, v, np.full(len(fr.s), 0.02), np.zeros_like(v))
    road = road_vectors(fr)[2]
    rng = np.random.default_rng(3)
    x0 = X[2] + 1e-3 * rng.normal(size=N_STATES) * model.state_scale
    u0 = np.array([120.0, 0.3])
    p = model.param_values
    x, u = ca.SX.sym("x", N_STATES), ca.SX.sym("u", 2)
    f_sym, _ = model.dynamics(x, ca.SX(0, 1), u, road, p)
    F = ca.Function("f", [x, u], [f_sym, ca.jacobian(f_sym, ca.vertcat(x, u))])
    f_num = np.asarray(model.dynamics(x0, np.zeros(0), u0, road, p)[0]).ravel()
    f_s, J = (np.asarray(a) for a in F(x0, u0))
    assert np.allclose(f_s.ravel(), f_num, rtol=1e-12, atol=1e-12)
    y0 = np.r_[x0, u0]
    steps = np.r_[model.state_scale, model.control_scale] * 1e-6
    J_fd = np.column_stack([
        (np.asarray(F(*np.split(y0 + e, [N_STATES]))[0]).ravel()
         - np.asarray(F(*np.split(y0 - e, [N_STATES]))[0]).ravel()) / (2 * e[i])
        for i, e in ((i, np.eye(len(y0))[i] * steps[i]) for i in range(len(y0)))
    ])
    scale = np.abs(J).max(axis=1, keepdims=True) + 1e-9
    assert np.max(np.abs(J - J_fd) / scale) < 1e-5
    # setup parameters enter the dynamics: downforce pushes the chassis down (the tyre loads
    # follow through the state), the brake balance moves the braking torque forward
    def xdot(values, u):
        return np.asarray(model.dynamics(x0, np.zeros(0), u, road, values)[0]).ravel()

    p2 = p.copy()
    p2[PARAMETER_FIELDS.index("cl")] *= 2.0
    lift = 0.5 * 1.2 * 1.1 * p[PARAMETER_FIELDS.index("cl")] * x0[I_VX] ** 2
    assert np.isclose(xdot(p2, u0)[8] - xdot(p, u0)[8], -lift / 248.0, rtol=0.01)  # chassis mass
    brake = np.array([-300.0, 0.0])
    p3 = p.copy()
    p3[PARAMETER_FIELDS.index("brake_balance")] += 0.1
    d_omega = xdot(p3, brake)[I_OMEGA:] - xdot(p, brake)[I_OMEGA:]
    assert np.all(d_omega[:2] < -1.0) and np.all(d_omega[2:] > 1.0)


def test_straight_line_simulation_tracks_the_road(model, car_and_suspension):
    """Radau at 15 m/s with a drive torque near the drag: upright, on its lane, no height drift."""
    car, _ = car_and_suspension
    fr = flat_frames(length=200.0, n=4)
    road = road_vectors(fr)[0]
    v = np.full(len(fr.s), 15.0)
    X, _, _ = model.initial_guess(fr, v, np.zeros_like(v), np.zeros_like(v))
    x, u = ca.SX.sym("x", N_STATES), ca.DM([45.0, 0.0])
    f, _ = model.dynamics(x, ca.SX(0, 1), u, road, model.param_values)
    F = ca.Function("f", [x], [f, ca.jacobian(f, x)])
    sol = solve_ivp(lambda t, y: np.asarray(F(y)[0]).ravel(), (0.0, 2.0), X[0], method="Radau",
                    jac=lambda t, y: np.asarray(F(y)[1]), rtol=1e-8, atol=1e-9, max_step=0.05)
    assert sol.success
    y = sol.y
    assert np.max(np.abs(y[2] - X[0, 2])) < 1e-3  # ride height
    assert np.max(np.abs(y[[3, 5]])) < 1e-6  # yaw, roll
    assert np.max(np.abs(y[1])) < 1e-6 and np.max(np.abs(y[I_VX + 1])) < 1e-6  # lane, side slip
    assert np.max(np.abs(y[4] - X[0, 4])) < 2e-3  # pitch
    assert abs(y[I_VX, -1] - 15.0) < 0.5
    assert np.allclose(y[I_OMEGA:I_OMEGA + 4, -1] * car.wheel_radius, y[I_VX, -1], rtol=0.02)
    assert np.all(np.abs(y[I_Z:I_Z + 4, -1] - X[0, I_Z:I_Z + 4]) < 2e-3)


def _tyre_potential(k: float, e: float, d):
    """V(d) with V' = smooth_positive(k d, e) (closed form), V(0) = e^2 asinh(0) = 0."""
    u = k * d
    return (u**2 / 4 + (u * ca.sqrt(u**2 + e**2) + e**2 * ca.asinh(u / e)) / 4) / k


@pytest.mark.slow
def test_energy_conservation_without_dissipation(car_and_suspension):
    """Frictionless tyres, no dampers, no aero, no torques: kinetic + gravity + spring + tyre
    energy is conserved by the ABA with fitted joints (relative drift < 1e-6 over 1 s)."""
    car, sus = car_and_suspension
    sus = replace(sus, damping=(0.0,) * 4, tyre_radial_damping=0.0)
    mv = MultibodyVehicle.from_setup(car, sus)
    l0, x_design = mv.design_preload()
    tyre = mv.frictionless()
    tree = mv.tree
    x = ca.SX.sym("x", N_STATES)
    delta = 0.4
    contacts = []
    tau = ca.vertcat(*[j.spring_generalised_force(x[I_Z + k], x[16 + k], delta, 0.0, sus.spring_rate[k], l0[k], 0.0)
                       for k, j in enumerate(tree.joints)])

    def W_we(kin):
        for k, c in enumerate(kin.corners):
            contacts.append(tyre_contact(tyre, c.g_gh, c.V_h, x[I_OMEGA + k], RoadPlane(ca.DM.zeros(3), ca.DM([0, 0, 1])), left=k % 2 == 0))
        return ca.horzcat(*[c.W_h for c in contacts])

    x_dot = aba(tree, x, delta, 0.0, 0.0, tau, ca.DM.zeros(6), ca.DM.zeros(6, 4), W_we)
    kin = tree_kinematics(tree, x, delta, 0.0, 0.0)
    energy = 0.5 * x[6:12].T @ tree.M_b @ x[6:12] + tree.chassis_mass * G * x[2]
    for k, c in enumerate(kin.corners):
        energy += 0.5 * c.V_w.T @ tree.M_w @ c.V_w + 0.5 * c.V_h.T @ tree.M_h @ c.V_h
        energy += (tree.wheel_mass + tree.knuckle_mass) * G * translation(c.g_gh)[2]
        dl = tree.joints[k].spring_length(x[I_Z + k], delta) - l0[k]
        energy += 0.5 * sus.spring_rate[k] * dl**2
        energy += _tyre_potential(tyre.radial_stiffness, tyre.load_eps, contacts[k].deflection)
    F = ca.Function("f", [x], [x_dot, ca.jacobian(x_dot, x)])
    E = ca.Function("E", [x], [energy])
    x0 = x_design.copy()
    x0[I_VX] = 15.0
    x0[9:12] = [0.3, -0.2, 0.5]  # roll, pitch and yaw rates set the chassis bouncing
    x0[I_OMEGA:I_OMEGA + 4] = [60.0, 70.0, 50.0, 66.0]
    x0[16:20] = [0.1, -0.1, 0.05, 0.2]
    sol = solve_ivp(lambda t, y: np.asarray(F(y)[0]).ravel(), (0.0, 1.0), x0, method="DOP853",
                    rtol=1e-11, atol=1e-12)
    assert sol.success
    e = np.array([float(E(y)) for y in sol.y.T])
    kinetic0 = float(E(x0)) - float(E(np.r_[x0[:6], np.zeros(18)]))
    assert kinetic0 > 1e4
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-6
    assert np.ptp(sol.y[2]) > 1e-3  # the motion is not trivial: the chassis moves vertically


def test_aero_wrench_works_only_through_drag(car_and_suspension):
    """The chassis' aero wrench (wind axes) over a translating chassis: its power is -D |v| with
    D = rho A cd |v|^2 / 2, and the downforce alone (cd = 0) does no work but keeps the magnitude
    rho A cl |v|^2 / 2, for air velocities with vertical and lateral parts in {B} (a pitched or
    heaving car). Body-fixed forces (D against x_b, L against z_b) fail: a heave of -1 m/s under
    2 kN of downforce would deliver 2 kW."""
    car, sus = car_and_suspension
    mv = MultibodyVehicle.from_setup(car, sus)
    l0, x_design = mv.design_preload()
    rng = np.random.default_rng(3)
    rho_area = car.rho_air * car.frontal_area
    for _ in range(5):
        x = x_design.copy()
        x[6:9] = [rng.uniform(10.0, 40.0), rng.uniform(-2.0, 2.0), rng.uniform(-1.5, 1.5)]
        for cd in (car.cd, 0.0):
            p = mv.setup_values()
            p[PARAMETER_FIELDS.index("cd")] = cd
            sp = setup_parameters(p)
            _, W_be, _, _, _, _ = mv.wrenches(ca.DM(x), 0.0, 0.0, RoadPlane(ca.DM.zeros(3), ca.DM([0, 0, 1])), sp,
                                              ca.DM(l0), ca.DM(x[6:9]), mv.tyre)
            W = np.asarray(W_be(tree_kinematics(mv.tree, ca.DM(x), 0.0, 0.0, 0.0))).ravel()
            speed = np.linalg.norm(x[6:9])
            power = W[:3] @ x[6:9]
            assert power == pytest.approx(-0.5 * rho_area * cd * speed**3, rel=1e-9, abs=1e-9)
        lift = 0.5 * rho_area * car.cl * speed**2  # W is the last cd's, 0: downforce alone
        assert np.linalg.norm(W[:3]) == pytest.approx(lift, rel=1e-9)
        assert W[2] < -0.9 * lift  # down in {B}
