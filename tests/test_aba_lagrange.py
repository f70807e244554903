"""ABA with fitted (polynomial) suspension joints against Lagrange's equations.

Independent of the recursion: generalised coordinates q = (d_gb, Phi_gb, z_1..4, theta_1..4),
poses of every body from g_gb, g_bh(z, delta) (eq. 1 with the cubics of eq. 2) and Ry(theta), body
twists by CasADi AD of the poses (delta(t) prescribed), T = sum 0.5 V^T M V, U = -sum m g . p,
generalised forces Q = sum (dV/dq_dot)^T W. For random states, steering motion, wrenches and
suspension forces, the ABA's accelerations satisfy d/dt dT/dq_dot - dT/dq + dU/dq = Q.
"""
from __future__ import annotations


import casadi as ca
import numpy as np
import pytest

from mltp.spatial import SE3, SE3_inv, Ad, Ry, rot_zyx, rotation, translation, vee_se3
from mltp.vehicle.joints import CubicPolynomial2D, PolynomialSuspension
from mltp.vehicle.multibody import MultibodyParams, aba
from mltp.vehicle.params import CarParams, MagicFormula

HUBS = ((0.80, 0.62, -0.12), (0.80, -0.62, -0.12), (-0.75, 0.60, -0.10), (-0.75, -0.60, -0.10))


def random_joint(rng, hub, steered: bool) -> PolynomialSuspension:
    def cubic(a0, scale, a_z=None):
        a = rng.normal(scale=scale, size=10)
        a[0] = a0
        if a_z is not None:
            a[1] = a_z
        if not steered:  # rear: no delta terms
            a[[2, 4, 5, 7, 8, 9]] = 0.0
        return CubicPolynomial2D(tuple(a))

    q = (
        cubic(hub[0], 0.05),
        cubic(hub[1], 0.05),
        CubicPolynomial2D((hub[2], 1.0) + (0.0,) * 8),
        cubic(0.0, 0.3),
        cubic(-0.02, 0.2),
        cubic(0.0, 0.2),
    )
    return PolynomialSuspension(q, cubic(0.3, 0.3, a_z=-0.8))


def make_params(rng, knuckle_mass=2.5) -> MultibodyParams:
    return MultibodyParams(
        chassis_mass=230.0,
        chassis_inertia=np.array([[60.0, 0.0, -4.0], [0.0, 110.0, 0.0], [-4.0, 0.0, 130.0]]),
        wheel_mass=9.0,
        wheel_spin_inertia=0.45,
        wheel_transverse_inertia=0.26,
        joints=tuple(random_joint(rng, h, k < 2) for k, h in enumerate(HUBS)),
        knuckle_mass=knuckle_mass,
        knuckle_inertia=np.diag([0.02, 0.03, 0.025]) if knuckle_mass else np.zeros((3, 3)),
        gravity=(0.3, -0.2, -9.81),
    )


def lagrange_residual_function(p: MultibodyParams) -> ca.Function:
    q, qd, qdd = ca.SX.sym("q", 14), ca.SX.sym("qd", 14), ca.SX.sym("qdd", 14)
    delta, deltad, deltadd = ca.SX.sym("delta"), ca.SX.sym("deltad"), ca.SX.sym("deltadd")
    tau, W_be = ca.SX.sym("tau", 4), ca.SX.sym("W_be", 6)
    W_he, W_we = ca.SX.sym("W_he", 6, 4), ca.SX.sym("W_we", 6, 4)
    conf, rates = ca.vertcat(q, delta), ca.vertcat(qd, deltad)

    def body_twist(g):
        g_dot = ca.reshape(ca.jtimes(ca.vec(g), conf, rates), 4, 4)
        return vee_se3(SE3_inv(g) @ g_dot)

    gravity = ca.DM(p.gravity)
    g_gb = SE3(rot_zyx(q[3:6]), q[0:3])
    V_b = body_twist(g_gb)
    T = 0.5 * V_b.T @ p.M_b @ V_b
    U = -p.chassis_mass * gravity.T @ translation(g_gb)
    Q = ca.jacobian(V_b, qd).T @ W_be
    for k, joint in enumerate(p.joints):
        g_gh = g_gb @ joint.g_bh(q[6 + k], delta)
        g_hw = SE3(Ry(q[10 + k]), ca.DM.zeros(3))
        g_gw = g_gh @ g_hw
        V_h, V_w = body_twist(g_gh), body_twist(g_gw)
        T += 0.5 * V_h.T @ p.M_h @ V_h + 0.5 * V_w.T @ p.M_w @ V_w
        U -= (p.knuckle_mass + p.wheel_mass) * gravity.T @ translation(g_gh)
        Q += ca.jacobian(V_h, qd).T @ W_he[:, k]
        Q += ca.jacobian(V_w, qd).T @ (Ad(g_hw).T @ W_we[:, k])  # wheel wrench from {H} to {W}
    Q[6:10] += tau
    p_mom = ca.gradient(T, qd)
    dp_dt = ca.jtimes(
        p_mom, ca.vertcat(q, qd, delta, deltad), ca.vertcat(qd, qdd, deltad, deltadd)
    )
    residual = dp_dt - ca.gradient(T, q) + ca.gradient(U, q) - Q
    return ca.Function(
        "lagrange",
        [q, qd, qdd, delta, deltad, deltadd, tau, W_be, W_he, W_we],
        [residual, Q],
    )


def aba_generalised_accelerations(p):
    """(q, qd, qdd) of the Lagrange coordinates from the ABA's x and x_dot."""
    x = ca.SX.sym("x", 24)
    theta = ca.SX.sym("theta", 4)
    delta, deltad, deltadd = ca.SX.sym("delta"), ca.SX.sym("deltad"), ca.SX.sym("deltadd")
    tau, W_be = ca.SX.sym("tau", 4), ca.SX.sym("W_be", 6)
    W_he, W_we = ca.SX.sym("W_he", 6, 4), ca.SX.sym("W_we", 6, 4)
    x_dot = aba(p, x, delta, deltad, deltadd, tau, W_be, W_he, W_we)
    qdd_gb = ca.jacobian(x_dot[0:6], x) @ x_dot  # x_dot[0:6] = q_gb_dot(x), eq. 22
    q = ca.vertcat(x[0:6], x[12:16], theta)
    qd = ca.vertcat(x_dot[0:6], x[16:20], x[20:24])
    qdd = ca.vertcat(qdd_gb, x_dot[16:20], x_dot[20:24])
    return ca.Function(
        "aba_q", [x, theta, delta, deltad, deltadd, tau, W_be, W_he, W_we], [q, qd, qdd]
    )


def random_inputs(rng):
    x = np.zeros(24)
    x[0:3] = rng.normal(size=3)
    x[3:6] = rng.uniform(-1.0, 1.0, 3)
    x[6:9] = rng.normal(scale=10.0, size=3)
    x[9:12] = rng.normal(scale=1.5, size=3)
    x[12:16] = rng.uniform(-0.04, 0.04, 4)
    x[16:20] = rng.normal(scale=0.5, size=4)
    x[20:24] = rng.normal(scale=60.0, size=4)
    steer = (rng.uniform(-0.4, 0.4), rng.normal(scale=1.0), rng.normal(scale=10.0))
    return (
        x,
        rng.uniform(-np.pi, np.pi, 4),
        *steer,
        rng.normal(scale=800.0, size=4),
        rng.normal(scale=300.0, size=6),
        rng.normal(scale=100.0, size=(6, 4)),
        rng.normal(scale=500.0, size=(6, 4)),
    )


@pytest.mark.parametrize("knuckle_mass", [2.5, 0.0], ids=["knuckle_mass", "massless_knuckle"])
def test_aba_satisfies_lagrange_equations_with_polynomial_suspension(knuckle_mass):
    rng = np.random.default_rng(2023)
    p = make_params(rng, knuckle_mass)
    lagrange, to_q = lagrange_residual_function(p), aba_generalised_accelerations(p)
    for _ in range(10):
        x, theta, delta, deltad, deltadd, tau, W_be, W_he, W_we = random_inputs(rng)
        q, qd, qdd = to_q(x, theta, delta, deltad, deltadd, tau, W_be, W_he, W_we)
        residual, Q = lagrange(q, qd, qdd, delta, deltad, deltadd, tau, W_be, W_he, W_we)
        scale = np.linalg.norm(np.asarray(Q)) + 9.81 * 270.0
        assert np.linalg.norm(np.asarray(residual)) <= 1e-9 * scale


def test_lagrange_check_detects_a_wrong_acceleration():
    """The check can fail: a 1e-4 relative error in one suspension acceleration shows up."""
    rng = np.random.default_rng(1)
    p = make_params(rng)
    lagrange, to_q = lagrange_residual_function(p), aba_generalised_accelerations(p)
    args = random_inputs(rng)
    q, qd, qdd = to_q(*args)
    qdd = np.asarray(qdd).ravel()
    qdd[6] *= 1.0 + 1e-4
    residual, Q = lagrange(q, qd, qdd, *args[2:])
    assert np.linalg.norm(np.asarray(residual)) > 1e-7 * (np.linalg.norm(np.asarray(Q)) + 2649.0)


def car_params(**overrides) -> CarParams:
    mf = MagicFormula(**{name: 1.0 for name in ("Fz0", "pCx1", "pDx1", "pDx2", "pDx3", "pEx1", "pKx1", "pKx3", "pCy1",
                                                 "pDy1", "pDy2", "pDy3", "pEy1", "pKy1", "pKy2", "pVy3", "rBx1", "rBx2",
                                                 "rCx1", "rBy1", "rBy2", "rCy1")})
    values = dict(
        name="test", mass=300.0, inertia_xx=50.0, inertia_yy=120.0, inertia_zz=140.0,
        cog_height=0.30, wheelbase=1.60, a=0.85, track_front=1.22, track_rear=1.18,
        roll_stiffness_front=0.5, half_width=0.7, wheel_radius=0.23, wheel_inertia=0.4,
        wheel_mass=8.0, steering_ratio=5.0, max_steer=2.0, camber_front=-0.02,
        camber_rear=-0.01, rho_air=1.2, frontal_area=1.1, cd=1.2, cl=3.0, aero_balance=0.45,
        brake_balance=0.6, max_brake_torque=3000.0, max_drive_torque=1500.0, max_power=60e3,
        tyre=mf,
    )
    values.update(overrides)
    return CarParams(**values)


def test_from_car_static_equilibrium_and_load_split():
    """Flat road, at rest: vertical tyre forces at the wheel centres with the axle split
    m g b / l front, m g a / l rear (halved per wheel) balance the car with zero accelerations."""
    car = car_params()
    p = MultibodyParams.from_car(car, knuckle_mass=1.5)
    g = 9.81
    m_u = car.wheel_mass + 1.5
    assert np.isclose(p.chassis_mass + 4 * m_u, car.mass)
    F = np.array([car.b, car.b, car.a, car.a]) / car.wheelbase * car.mass * g / 2
    assert np.isclose(F.sum(), car.mass * g)

    def tyre_wrenches(kin):
        columns = []
        for k, c in enumerate(kin.corners):
            f_h = rotation(c.g_gh).T @ ca.DM([0.0, 0.0, F[k]])  # vertical force at the centre
            columns.append(ca.vertcat(f_h, ca.DM.zeros(3)))
        return ca.horzcat(*columns)

    hubs = p.hub_positions()
    x = np.zeros(24)
    x[2] = car.wheel_radius - hubs[0, 2]  # chassis CoM height with the wheel centres at R
    tau = m_u * g - F
    x_dot = aba(p, x, 0.0, 0.0, 0.0, tau, np.zeros(6), np.zeros((6, 4)), tyre_wrenches)
    assert np.allclose(np.asarray(x_dot), 0.0, atol=1e-10)
    assert np.allclose(hubs[:, 2] + x[2], car.wheel_radius)
    com_height = (p.chassis_mass * x[2] + 4 * m_u * car.wheel_radius) / car.mass
    assert np.isclose(com_height, car.cog_height)
    assert np.isclose(hubs[0, 0] - hubs[2, 0], car.wheelbase)
    # camber: the top of the FL wheel leans inboard (towards -y) for negative camber
    g_bh = np.asarray(ca.DM(p.joints[0].g_bh(0.0, 0.0)))
    assert g_bh[1, 2] < 0.0 and np.isclose(np.arcsin(-g_bh[1, 2]), -car.camber_front)
    # steering: the front wheels turn by delta / steering_ratio
    g_bh = np.asarray(ca.DM(p.joints[1].g_bh(0.0, 0.5)))
    assert np.isclose(np.arctan2(g_bh[1, 0], g_bh[0, 0]), 0.5 / car.steering_ratio)
