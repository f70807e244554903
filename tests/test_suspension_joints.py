"""Suspension joints: the polynomial joint's pose, Jacobians and their derivatives (eqs. 1-12)."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mltp.spatial import SE3, rot_zxy, vee_se3
from mltp.vehicle.joints import (
    CUBIC_MONOMIALS,
    CubicPolynomial2D,
    PolynomialSuspension,
    PrismaticSuspension,
)

RNG = np.random.default_rng(42)


def arr(x) -> np.ndarray:
    return np.asarray(ca.DM(x), dtype=float)


def random_polynomial_suspension(rng, hub=(0.8, 0.6, -0.1)) -> PolynomialSuspension:
    """Cubic kinematics of realistic size: d_bh = hub + O(z, delta), z = d_bh,3, small angles."""

    def cubic(a0, scale, a_z=None):
        a = rng.normal(scale=scale, size=10)
        a[0] = a0
        if a_z is not None:
            a[1] = a_z
        return CubicPolynomial2D(tuple(a))

    q = [cubic(hub[0], 0.05), cubic(hub[1], 0.05)]
    q.append(CubicPolynomial2D((hub[2], 1.0) + (0.0,) * 8))
    q += [cubic(0.0, 0.2), cubic(-0.02, 0.2), cubic(0.0, 0.2)]
    return PolynomialSuspension(tuple(q), cubic(0.3, 0.3, a_z=-0.8))


def test_cubic_polynomial_values_and_derivatives():
    p = CubicPolynomial2D(tuple(RNG.normal(size=10)))
    z, d = 0.037, -0.21

    def value(z, d):
        return sum(a * z**r * d**s for a, (r, s) in zip(p.coeffs, CUBIC_MONOMIALS, strict=True))

    h = 1e-4
    assert np.isclose(float(p(z, d)), value(z, d), rtol=1e-14)
    dz_fd = (value(z + h, d) - value(z - h, d)) / (2 * h)
    assert np.isclose(float(p.derivative(1, 0, z, d)), dz_fd)
    dd_fd = (value(z, d + h) - value(z, d - h)) / (2 * h)
    assert np.isclose(float(p.derivative(0, 1, z, d)), dd_fd)
    assert np.isclose(
        float(p.derivative(1, 1, z, d)),
        (value(z + h, d + h) - value(z + h, d - h) - value(z - h, d + h) + value(z - h, d - h))
        / (4 * h * h),
        rtol=1e-6,
    )
    assert float(p.derivative(3, 1, z, d)) == 0.0
    assert np.isclose(float(p.derivative(0, 3, z, d)), 6 * p.coeffs[9])


def test_cubic_polynomial_from_matrix_and_validation():
    a = np.zeros((4, 4))
    a[1, 2], a[0, 0] = 2.0, 1.0
    p = CubicPolynomial2D.from_matrix(a)
    assert np.isclose(float(p(0.5, 2.0)), 1.0 + 2.0 * 0.5 * 4.0)
    a[2, 2] = 1.0
    with pytest.raises(ValueError):
        CubicPolynomial2D.from_matrix(a)
    with pytest.raises(ValueError):
        CubicPolynomial2D((1.0, 2.0))


def test_polynomial_pose_is_coordinates_through_poe():
    joint = random_polynomial_suspension(RNG)
    z, d = 0.02, 0.15
    q = [float(p(z, d)) for p in joint.q_bh]
    assert np.allclose(arr(joint.g_bh(z, d)), arr(SE3(rot_zxy(q[3:]), q[:3])), atol=1e-14)
    assert np.isclose(q[2], -0.1 + z)  # z = d_bh,3


def test_polynomial_jacobians_by_finite_differences():
    """V_bh = J_bh_z zdot + J_bh_delta deltadot (eq. 6) against vee(g^-1 g_dot); J_dot (eqs. 10, 11)
    against central differences of J along (z(t), delta(t)); Vdot_bh (eq. 12) likewise."""
    h = 1e-6
    for _ in range(10):
        joint = random_polynomial_suspension(RNG)
        z, zd, zdd = RNG.uniform(-0.04, 0.04), RNG.normal(scale=0.5), RNG.normal(scale=20.0)
        d, dd, ddd = RNG.uniform(-0.4, 0.4), RNG.normal(scale=1.0), RNG.normal(scale=10.0)

        def at(t):
            return (
                z + zd * t + 0.5 * zdd * t * t,
                zd + zdd * t,
                d + dd * t + 0.5 * ddd * t * t,
                dd + ddd * t,
            )

        J_z, J_d, Jdot_z, Jdot_d = (arr(a) for a in joint.jacobians(z, zd, d, dd))
        g = arr(joint.g_bh(z, d))
        g_p, g_m = joint.g_bh(at(h)[0], at(h)[2]), joint.g_bh(at(-h)[0], at(-h)[2])
        g_dot = (arr(g_p) - arr(g_m)) / (2 * h)
        V_bh_fd = arr(vee_se3(np.linalg.inv(g) @ g_dot))
        assert np.allclose(J_z * zd + J_d * dd, V_bh_fd, atol=1e-8)

        # J(z(t), delta(t)) with the rates held: only the configuration moves
        Jp, Jm = joint.jacobians(*at(h)), joint.jacobians(*at(-h))
        assert np.allclose(Jdot_z, (arr(Jp[0]) - arr(Jm[0])) / (2 * h), atol=1e-7)
        assert np.allclose(Jdot_d, (arr(Jp[1]) - arr(Jm[1])) / (2 * h), atol=1e-7)

        kin = joint.kinematics(z, zd, d, dd, ddd)
        Vdot_bh = arr(kin.J_bh_z) * zdd + arr(kin.Vdot_bh_bias)

        def V_bh(t):
            zt, zdt, dt, ddt = at(t)
            k = joint.kinematics(zt, zdt, dt, ddt, ddd)
            return arr(k.J_bh_z) * zdt + arr(k.J_bh_delta) * ddt

        assert np.allclose(Vdot_bh, (V_bh(h) - V_bh(-h)) / (2 * h), atol=1e-6)


def test_rear_joint_without_steer_has_no_delta_terms():
    q = [CubicPolynomial2D((c, 1.0 if i == 2 else 0.01 * i) + (0.0,) * 8) for i, c in
         enumerate((-0.75, 0.6, -0.1, 0.0, -0.02, 0.0))]
    joint = PolynomialSuspension(tuple(q), CubicPolynomial2D((0.3, -0.8) + (0.0,) * 8))
    kin = joint.kinematics(0.01, 0.2, 0.3, 1.0, 5.0)
    assert np.allclose(arr(kin.J_bh_delta), 0.0)
    assert np.allclose(arr(kin.g_bh), arr(joint.g_bh(0.01, -0.3)))


def test_spring_generalised_force_is_minus_gradient_of_spring_energy():
    joint = random_polynomial_suspension(RNG)
    k_s, l_0, c_d = 3.0e4, 0.31, 0.0
    z, d, h = 0.012, 0.1, 1e-6

    def energy(z):
        return 0.5 * k_s * (float(joint.spring_length(z, d)) - l_0) ** 2

    tau = float(joint.spring_generalised_force(z, 0.0, d, 0.0, k_s, l_0, c_d))
    assert np.isclose(tau, -(energy(z + h) - energy(z - h)) / (2 * h), rtol=1e-6)
    # a damper dissipates: tau zdot <= 0 at the spring's rest length
    l_z = float(joint.spring_length.derivative(1, 0, z, d))
    l0 = float(joint.spring_length(z, d))
    tau_d = float(joint.spring_generalised_force(z, 0.7, d, 0.0, 0.0, l0, 2.0e3))
    assert np.isclose(tau_d, -2.0e3 * l_z * l_z * 0.7)


def test_prismatic_joint():
    joint = PrismaticSuspension((0.8, -0.6, -0.1), steer=0.2)
    kin = joint.kinematics(0.03, 0.5, 0.4, 1.0, 2.0)
    g = arr(kin.g_bh)
    assert np.allclose(g[:3, 3], [0.8, -0.6, -0.07])
    assert np.allclose(g[:3, 2], [0.0, 0.0, 1.0])
    assert np.isclose(g[1, 0], np.sin(0.2))
    assert np.allclose(arr(kin.J_bh_z).ravel(), [0, 0, 1, 0, 0, 0])
    assert np.allclose(arr(kin.J_bh_delta), 0.0) and np.allclose(arr(kin.Vdot_bh_bias), 0.0)
