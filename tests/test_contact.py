"""Tyre contact of the multibody model: frame {N}, penalty load, camber, slips, conservativeness."""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.linalg import expm

from mltp.spatial import SE3, Rx, Rz
from mltp.vehicle.contact import RoadPlane, TyreContact, tyre_contact
from mltp.vehicle.params import MagicFormula
from mltp.vehicle.tyre import magic_formula

MF = MagicFormula(Fz0=700.0, pCx1=1.6, pDx1=1.65, pDx2=-0.1, pDx3=2.0, pEx1=0.3, pKx1=18.0, pKx3=-0.2,
                  pCy1=1.45, pDy1=1.6, pDy2=-0.12, pDy3=3.0, pEy1=-0.2, pKy1=24.0, pKy2=1.8, pVy3=0.25,
                  rBx1=12.0, rBx2=10.0, rCx1=1.05, rBy1=10.0, rBy2=8.0, rCy1=1.05)
TYRE = TyreContact(MF, radial_stiffness=1e5, radial_damping=0.0, unloaded_radius=0.235, load_eps=20.0)


def evaluate(t, R, c, V_h, omega, origin=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0)):
    out = tyre_contact(t, SE3(ca.DM(R), ca.DM(c)), ca.DM(V_h), omega, RoadPlane(ca.DM(origin), ca.DM(normal)), left=True)
    return {k: np.asarray(ca.DM(getattr(out, k))).ravel() for k in out.__dataclass_fields__}


def test_upright_wheel_load_and_pure_rolling():
    h = 0.228
    out = evaluate(TYRE, np.eye(3), [1.0, 2.0, h], [15.0, 0, 0, 0, 0, 0], 15.0 / 0.228)
    d = 0.235 - h
    assert np.isclose(out["deflection"][0], d)
    assert np.isclose(out["fz"][0], 0.5 * (1e5 * d + np.hypot(1e5 * d, TYRE.load_eps)))
    assert np.allclose([out["slip_ratio"][0], out["slip_angle"][0], out["camber"][0]], 0.0, atol=1e-12)
    f, m = out["W_h"][:3], out["W_h"][3:]
    assert np.allclose(f, [out["fx"][0], out["fy"][0], out["fz"][0]])
    assert np.allclose(m, np.cross([0.0, 0.0, -h], f))  # applied on the road below the centre
    # a tilted, unnormalised road normal gives the same result as the normalised one
    n = np.array([0.1, -0.2, 1.0])
    a = evaluate(TYRE, np.eye(3), [0.0, 0.0, h], [15.0, 1.0, 0, 0, 0, 0], 60.0, normal=n)
    b = evaluate(TYRE, np.eye(3), [0.0, 0.0, h], [15.0, 1.0, 0, 0, 0, 0], 60.0, normal=n / np.linalg.norm(n))
    assert np.allclose(a["W_h"], b["W_h"])


def test_slips_camber_and_the_magic_formula():
    """Spin axis tilted so the top leans left: gamma > 0 (ISO); slips from the hub velocity."""
    g = 0.05
    R = np.asarray(ca.DM(Rz(0.1) @ Rx(-g)))  # steered 0.1 rad, top leaning to +y
    out = evaluate(TYRE, R, [0.0, 0.0, 0.225], [14.0, -0.7, 0.0, 0.0, 0.0, 0.0], 64.0)
    assert np.isclose(out["camber"][0], g, atol=1e-12)
    d = 0.235 * np.cos(g) - 0.225
    loaded = 0.235 - d * np.cos(g)  # hub to contact point, in the wheel plane
    kappa, alpha = (64.0 * loaded - 14.0) / 14.0, np.arctan(0.7 * np.cos(g) / 14.0)  # y_h is tilted
    assert np.isclose(out["slip_ratio"][0], kappa, rtol=1e-9)
    assert np.isclose(out["slip_angle"][0], alpha, rtol=1e-9)
    fx, fy = (float(v) for v in magic_formula(MF, out["fz"][0], kappa, alpha, g))
    assert np.isclose(out["fx"][0], fx) and np.isclose(out["fy"][0], fy)
    assert np.isclose(out["deflection"][0], 0.235 * np.cos(g) - 0.225)


def test_normal_force_is_conservative():
    """Frictionless, undamped: the wrench's power on any knuckle twist equals -dV/dt with
    V(d) the potential of the smoothed penalty (the load acts through the section's lowest point)."""
    t = TyreContact(None, 1e5, 0.0, 0.235, 20.0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        th, c = rng.normal(scale=0.1, size=3), np.r_[rng.normal(size=2), 0.23]
        V = rng.normal(size=6)
        R = np.asarray(ca.DM(Rz(th[0]) @ Rx(th[1])))
        W = evaluate(t, R, c, V, 0.0)["W_h"]
        eps = 1e-6

        def deflection(step):  # pose moved along the body twist: g exp(step V)
            g = np.eye(4)
            g[:3, :3], g[:3, 3] = R, c
            g = g @ expm(step * hat_se3_np(V))
            return evaluate(t, g[:3, :3], g[:3, 3], V, 0.0)["deflection"][0]

        fz = evaluate(t, R, c, V, 0.0)["fz"][0]
        assert np.isclose(W @ V, -fz * (deflection(eps) - deflection(-eps)) / (2 * eps), rtol=1e-6)


def hat_se3_np(V):
    v, w = V[:3], V[3:]
    return np.array([[0.0, -w[2], w[1], v[0]], [w[2], 0.0, -w[0], v[1]], [-w[1], w[0], 0.0, v[2]],
                     [0.0, 0.0, 0.0, 0.0]])


def test_longitudinal_force_never_creates_energy():
    """The contact force's power on the wheel (knuckle twist and spin together) is the force times
    the sliding velocity of the wheel's material point at the contact: never positive in drive or in
    braking, at any load. (With a fixed rolling radius, a tyre compressed below it by downforce made
    drive power: kappa > 0 while the contact point slid forwards.)"""
    rng = np.random.default_rng(1)
    frictionless = TyreContact(None, TYRE.radial_stiffness, TYRE.radial_damping, TYRE.unloaded_radius, TYRE.load_eps)
    for hub_height in (0.228, 0.222, 0.212):  # light, static-like and heavily loaded
        for _ in range(20):
            g, steer = rng.normal(scale=0.03), rng.normal(scale=0.1)
            R = np.asarray(ca.DM(Rz(steer) @ Rx(g)))
            V = np.r_[15.0 + rng.normal(), rng.normal(scale=0.3, size=2), rng.normal(scale=0.2, size=3)]
            omega = 15.0 / 0.22 * (1.0 + rng.normal(scale=0.05))
            out = evaluate(TYRE, R, [0.0, 0.0, hub_height], V, omega)
            normal = evaluate(frictionless, R, [0.0, 0.0, hub_height], V, omega)["W_h"]  # the same F_z alone
            W = out["W_h"] - normal
            power = W @ V + W[4] * omega  # W[4]: the moment about y_h, on the spin
            assert power <= 1e-9 * np.abs(W).sum() * 15.0, (hub_height, power)
            assert np.sign(out["fx"][0]) == np.sign(out["slip_ratio"][0])


def test_the_slip_dependent_friction_power_is_never_positive():
    """`tyre.slip_power`: over 400 random loads, cambers and slips from 1e-5 to 1e-1, the power of the
    force less its zero-slip part (camber thrust, shifts) against the slip velocity is never
    positive; the force's own power F . v is positive at some of them (a small slip against the
    camber thrust), so the split is what makes the audit's sign check hold for a cambered tyre."""
    from mltp.vehicle.tyre import slip_power, slips, wheel_forces

    rng = np.random.default_rng(3)
    v, radius, positive = 15.0, 0.22, 0
    for _ in range(400):
        gamma, fz = rng.uniform(-0.05, 0.05), rng.uniform(300.0, 1500.0)
        slip_x, slip_y = rng.normal(scale=v * 10.0 ** rng.uniform(-5.0, -1.0), size=2)
        kappa, alpha = slips(v, slip_y, (v - slip_x) / radius, radius)
        fx, fy = (float(f) for f in wheel_forces(MF, fz, kappa, alpha, gamma, left=True))
        positive += fx * slip_x + fy * slip_y > 0.0
        assert float(slip_power(MF, fz, gamma, True, fx, fy, slip_x, slip_y)) <= 0.0
    assert positive > 0
