"""Acceptance test of the ABA: the prismatic-suspension tree against Pinocchio's ABA.

The same tree is built in Pinocchio: a free-flyer root (chassis {B}), per corner a prismatic-Z
joint placed at the hub offset with a fixed steer rotation about z (knuckle {H}), and a revolute-Y
joint (wheel {W}, spin angle theta). Pinocchio's free-flyer velocity is the body twist (v; w) of
{B}, i.e. V_gb; its configuration is (d_gb, quaternion of R_gb). External forces go in each
joint's local frame: W_be in {B}, W_he in {H}, and W_we (given in {H}) moved to {W} by
Ad(g_hw)^T. Random states, wrenches and suspension forces; accelerations agree to 1e-8 relative.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mltp.spatial import Ry, rot_zyx, rotation, translation
from mltp.vehicle.joints import PrismaticSuspension
from mltp.vehicle.multibody import MultibodyParams, aba, aba_function, q_gb_dot, tree_kinematics

pin = pytest.importorskip("pinocchio")

RNG = np.random.default_rng(7)
HUBS = ((0.80, 0.62, -0.12), (0.80, -0.62, -0.12), (-0.75, 0.60, -0.10), (-0.75, -0.60, -0.10))
STEERS = (0.21, -0.13, 0.0, 0.0)
RTOL = 1e-8


def make_params(**overrides) -> MultibodyParams:
    I_b = np.array([[60.0, 0.0, -4.0], [0.0, 110.0, 0.0], [-4.0, 0.0, 130.0]])
    kw = dict(
        chassis_mass=230.0,
        chassis_inertia=I_b,
        wheel_mass=9.0,
        wheel_spin_inertia=0.45,
        wheel_transverse_inertia=0.26,
        joints=tuple(PrismaticSuspension(h, s) for h, s in zip(HUBS, STEERS, strict=True)),
        knuckle_mass=3.0,
        knuckle_inertia=np.diag([0.02, 0.03, 0.025]),
        gravity=(0.3, -0.2, -9.81),
    )
    kw.update(overrides)
    return MultibodyParams(**kw)


def pinocchio_model(p: MultibodyParams):
    model = pin.Model()
    model.gravity = pin.Motion(np.array(p.gravity), np.zeros(3))
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "chassis")
    model.appendBodyToJoint(
        root,
        pin.Inertia(p.chassis_mass, np.zeros(3), np.array(p.chassis_inertia)),
        pin.SE3.Identity(),
    )
    knuckles, wheels = [], []
    for k, joint in enumerate(p.joints):
        placement = pin.SE3(np.asarray(ca.DM(rotation(joint.g_bh(0.0)))), np.array(joint.d_bh0))
        jk = model.addJoint(root, pin.JointModelPZ(), placement, f"knuckle_{k}")
        model.appendBodyToJoint(
            jk,
            pin.Inertia(p.knuckle_mass, np.zeros(3), np.array(p.knuckle_inertia)),
            pin.SE3.Identity(),
        )
        jw = model.addJoint(jk, pin.JointModelRY(), pin.SE3.Identity(), f"wheel_{k}")
        I_t, I_s = p.wheel_transverse_inertia, p.wheel_spin_inertia
        I_w = np.diag([I_t, I_s, I_t])
        model.appendBodyToJoint(jw, pin.Inertia(p.wheel_mass, np.zeros(3), I_w), pin.SE3.Identity())
        knuckles.append(jk)
        wheels.append(jw)
    return model, knuckles, wheels


def random_case(rng):
    x = np.zeros(24)
    x[0:3] = rng.normal(size=3)
    x[3:6] = rng.uniform(-1.2, 1.2, 3)  # yaw, pitch, roll away from the ZYX singularity
    x[6:9] = rng.normal(scale=10.0, size=3)
    x[9:12] = rng.normal(scale=1.5, size=3)
    x[12:16] = rng.normal(scale=0.03, size=4)
    x[16:20] = rng.normal(scale=0.5, size=4)
    x[20:24] = rng.normal(scale=60.0, size=4)
    theta = rng.uniform(-np.pi, np.pi, 4)  # wheel spin angles, irrelevant to our model
    tau = rng.normal(scale=800.0, size=4)
    W_be = rng.normal(scale=300.0, size=6)
    W_he = rng.normal(scale=100.0, size=(6, 4))
    W_we = rng.normal(scale=500.0, size=(6, 4))
    return x, theta, tau, W_be, W_he, W_we


def pinocchio_accelerations(model, knuckles, wheels, x, theta, tau, W_be, W_he, W_we):
    """(Vdot_gb, zddot, omegadot) from pinocchio.aba with fext in the joints' local frames."""
    data = model.createData()
    quat = pin.Quaternion(np.asarray(ca.DM(rot_zyx(x[3:6]))))
    q = np.zeros(model.nq)
    q[0:3] = x[0:3]
    q[3:7] = quat.coeffs()  # (x, y, z, w)
    v = np.zeros(model.nv)
    v[0:6] = x[6:12]
    u = np.zeros(model.nv)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    fext[1] = pin.Force(W_be)
    for k in range(4):
        jk, jw = model.joints[knuckles[k]], model.joints[wheels[k]]
        q[jk.idx_q], v[jk.idx_v], u[jk.idx_v] = x[12 + k], x[16 + k], tau[k]
        q[jw.idx_q], v[jw.idx_v] = theta[k], x[20 + k]
        fext[knuckles[k]] = pin.Force(W_he[:, k])
        g_hw = pin.SE3(np.asarray(ca.DM(Ry(theta[k]))), np.zeros(3))
        fext[wheels[k]] = g_hw.actInv(pin.Force(W_we[:, k]))
    a = pin.aba(model, data, q, v, u, fext, pin.Convention.LOCAL)
    zddot = np.array([a[model.joints[j].idx_v] for j in knuckles])
    omegadot = np.array([a[model.joints[j].idx_v] for j in wheels])
    return a[0:6], zddot, omegadot


def ours(f, x, tau, W_be, W_he, W_we):
    x_dot = np.asarray(f(x, 0.37, -0.8, 2.5, tau, W_be, W_he, W_we)).ravel()
    return x_dot[6:12], x_dot[16:20], x_dot[20:24]


def assert_close(mine, theirs, rtol=RTOL):
    for a, b in zip(mine, theirs, strict=True):
        scale = max(np.linalg.norm(b), 1.0)
        assert np.linalg.norm(a - b) <= rtol * scale, (a, b)


@pytest.mark.parametrize("knuckle_mass", [3.0, 0.0], ids=["knuckle_mass", "massless_knuckle"])
def test_aba_matches_pinocchio(knuckle_mass):
    inertia = np.diag([0.02, 0.03, 0.025]) if knuckle_mass else np.zeros((3, 3))
    p = make_params(knuckle_mass=knuckle_mass, knuckle_inertia=inertia)
    model, knuckles, wheels = pinocchio_model(p)
    f = aba_function(p)
    rng = np.random.default_rng(11)
    for _ in range(25):
        x, theta, tau, W_be, W_he, W_we = random_case(rng)
        assert_close(
            ours(f, x, tau, W_be, W_he, W_we),
            pinocchio_accelerations(model, knuckles, wheels, x, theta, tau, W_be, W_he, W_we),
        )


def test_comparison_detects_a_model_mismatch():
    """The check can fail: a 1 % change of one inertia in our model breaks the agreement."""
    p = make_params()
    model, knuckles, wheels = pinocchio_model(p)
    f_wrong = aba_function(make_params(wheel_transverse_inertia=0.26 * 1.01))
    x, theta, tau, W_be, W_he, W_we = random_case(np.random.default_rng(3))
    mine = ours(f_wrong, x, tau, W_be, W_he, W_we)
    theirs = pinocchio_accelerations(model, knuckles, wheels, x, theta, tau, W_be, W_he, W_we)
    with pytest.raises(AssertionError):
        assert_close(mine, theirs, rtol=1e-6)


def test_dm_and_callable_wrenches_match_function():
    """aba() on DM input, with the wheel wrench as a callable of the kinematics, equals the SX
    Function; the kinematic rows follow eq. 22."""
    p = make_params()
    f = aba_function(p)
    x, _, tau, W_be, W_he, W_we = random_case(np.random.default_rng(5))
    seen = {}

    def wheel_wrenches(kin):
        seen["g_gh"] = kin.corners[0].g_gh
        return W_we

    x_dot = aba(p, ca.DM(x), 0.37, -0.8, 2.5, tau, W_be, W_he, wheel_wrenches)
    assert np.allclose(np.asarray(x_dot), np.asarray(f(x, 0.37, -0.8, 2.5, tau, W_be, W_he, W_we)))
    g_gb = np.asarray(ca.DM(tree_kinematics(p, x, 0.0, 0.0, 0.0).g_gb))
    expected_hub = g_gb[:3, :3] @ (np.array(HUBS[0]) + [0.0, 0.0, x[12]]) + x[0:3]
    assert np.allclose(np.asarray(translation(seen["g_gh"])).ravel(), expected_hub)
    kinematic_rows = np.asarray(q_gb_dot(x[0:6], x[6:12])).ravel()
    assert np.allclose(np.asarray(x_dot[0:6]).ravel(), kinematic_rows)
    assert np.allclose(np.asarray(x_dot[12:16]).ravel(), x[16:20])


def test_static_equilibrium_load_split_on_flat_ground():
    """At rest, vertical forces on the wheels that balance the weight with the lever rule
    (moments about the CoM vanish) give zero accelerations everywhere."""
    p = make_params(gravity=(0.0, 0.0, -9.81), knuckle_mass=0.0, knuckle_inertia=np.zeros((3, 3)))
    f = aba_function(p)
    g = 9.81
    m_tot = p.chassis_mass + 4 * p.wheel_mass
    hubs = np.array(HUBS)
    # wheel-centre forces F_k with sum F = m_tot g, and zero moment about the total CoM
    com = (p.wheel_mass * hubs).sum(axis=0) / m_tot
    A = np.vstack([np.ones(4), hubs[:, 0] - com[0], hubs[:, 1] - com[1], [1, -1, -1, 1]])
    F = np.linalg.solve(A, [m_tot * g, 0.0, 0.0, 0.0])
    W_we = np.zeros((6, 4))
    W_we[2] = F
    # the chassis pushes each knuckle down by the tyre force less the unsprung weight
    tau = p.wheel_mass * g - F
    x_dot = np.asarray(f(np.zeros(24), 0.0, 0.0, 0.0, tau, np.zeros(6), np.zeros((6, 4)), W_we))
    assert np.allclose(x_dot, 0.0, atol=1e-10)
    assert np.isclose(F.sum(), m_tot * g)
    assert F[0] + F[1] < F[2] + F[3]  # the CoM (at the origin of {B}) is nearer the rear axle
