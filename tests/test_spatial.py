"""Identities of the spatial algebra on random inputs; symbolic evaluation equals numeric."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from mltp import spatial as sp

RNG = np.random.default_rng(20230517)
N_DRAWS = 20


def arr(x) -> np.ndarray:
    return np.asarray(ca.DM(x), dtype=float)


def random_pose(rng=RNG):
    Phi = rng.uniform(-np.pi, np.pi, 3)
    return sp.SE3(sp.rot_zyx(Phi), rng.normal(size=3))


def random_twist(rng=RNG):
    return ca.DM(rng.normal(size=6))


def test_so3_hat_vee_and_cross_product():
    for _ in range(N_DRAWS):
        w, u = RNG.normal(size=3), RNG.normal(size=3)
        assert np.allclose(arr(sp.hat(w) @ ca.DM(u)).ravel(), np.cross(w, u), atol=1e-14)
        assert np.allclose(arr(sp.vee(sp.hat(w))).ravel(), w, atol=1e-15)


def test_se3_hat_vee_roundtrip():
    for _ in range(N_DRAWS):
        V = RNG.normal(size=6)
        Vhat = arr(sp.hat_se3(V))
        assert np.allclose(Vhat[3], 0.0)
        assert np.allclose(arr(sp.vee_se3(Vhat)).ravel(), V, atol=1e-15)


def test_rotations_orthonormal_and_sequences():
    for _ in range(N_DRAWS):
        a, b, c = RNG.uniform(-np.pi, np.pi, 3)
        for R in (sp.Rx(a), sp.Ry(b), sp.Rz(c)):
            R = arr(R)
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-14)
            assert np.isclose(np.linalg.det(R), 1.0)
        assert np.allclose(arr(sp.Rx(a)), expm(arr(sp.hat([a, 0, 0]))), atol=1e-13)
        assert np.allclose(arr(sp.Ry(b)), expm(arr(sp.hat([0, b, 0]))), atol=1e-13)
        assert np.allclose(arr(sp.Rz(c)), expm(arr(sp.hat([0, 0, c]))), atol=1e-13)
        assert np.allclose(
            arr(sp.rot_zyx([a, b, c])), arr(sp.Rz(a)) @ arr(sp.Ry(b)) @ arr(sp.Rx(c))
        )
        assert np.allclose(
            arr(sp.rot_zxy([a, b, c])), arr(sp.Rz(a)) @ arr(sp.Rx(b)) @ arr(sp.Ry(c))
        )


@pytest.mark.parametrize(
    "rot, E", [(sp.rot_zyx, sp.E_zyx), (sp.rot_zxy, sp.E_zxy)], ids=["zyx", "zxy"]
)
def test_euler_rate_matrices_give_body_angular_velocity(rot, E):
    """omega = vee(R^T R_dot) by central differences along a random angle trajectory."""
    h = 1e-6
    for _ in range(N_DRAWS):
        ang, rate = RNG.uniform(-1.2, 1.2, 3), RNG.normal(size=3)
        R = arr(rot(ang))
        R_dot = (arr(rot(ang + h * rate)) - arr(rot(ang - h * rate))) / (2 * h)
        omega_fd = arr(sp.vee(R.T @ R_dot)).ravel()
        assert np.allclose(arr(E(ang) @ ca.DM(rate)).ravel(), omega_fd, atol=1e-8)


def test_E_zyx_inv_is_inverse():
    for _ in range(N_DRAWS):
        Phi = RNG.uniform(-1.4, 1.4, 3)
        assert np.allclose(arr(sp.E_zyx_inv(Phi)) @ arr(sp.E_zyx(Phi)), np.eye(3), atol=1e-12)


def test_pose_inverse():
    for _ in range(N_DRAWS):
        g = random_pose()
        assert np.allclose(arr(sp.SE3_inv(g)), np.linalg.inv(arr(g)), atol=1e-13)


def test_Ad_is_conjugation():
    """hat(Ad(g) V) = g hat(V) g^-1 (MLS eq. 2.57)."""
    for _ in range(N_DRAWS):
        g, V = random_pose(), random_twist()
        lhs = arr(sp.hat_se3(sp.Ad(g) @ V))
        rhs = arr(g) @ arr(sp.hat_se3(V)) @ np.linalg.inv(arr(g))
        assert np.allclose(lhs, rhs, atol=1e-12)


def test_Ad_composition_and_inverse():
    for _ in range(N_DRAWS):
        g1, g2 = random_pose(), random_pose()
        assert np.allclose(arr(sp.Ad(g1 @ g2)), arr(sp.Ad(g1)) @ arr(sp.Ad(g2)), atol=1e-12)
        assert np.allclose(arr(sp.Ad(sp.SE3_inv(g1))), np.linalg.inv(arr(sp.Ad(g1))), atol=1e-12)
        assert np.allclose(arr(sp.Ad_inv(g1)), np.linalg.inv(arr(sp.Ad(g1))), atol=1e-12)


def test_ad_is_commutator_of_hats():
    for _ in range(N_DRAWS):
        V1, V2 = random_twist(), random_twist()
        H1, H2 = arr(sp.hat_se3(V1)), arr(sp.hat_se3(V2))
        assert np.allclose(
            arr(sp.ad(V1) @ V2).ravel(), arr(sp.vee_se3(H1 @ H2 - H2 @ H1)).ravel(), atol=1e-12
        )
        assert np.allclose(arr(sp.ad_star(V1)), -arr(sp.ad(V1)).T)


def test_ad_is_derivative_of_Ad():
    """d/dt Ad(exp(hat(V) t)) at t = 0 equals ad(V)."""
    h = 1e-6
    for _ in range(N_DRAWS):
        V = arr(random_twist())
        gp, gm = expm(arr(sp.hat_se3(V)) * h), expm(-arr(sp.hat_se3(V)) * h)
        dAd = (arr(sp.Ad(gp)) - arr(sp.Ad(gm))) / (2 * h)
        assert np.allclose(dAd, arr(sp.ad(V)), atol=1e-8)


def test_coadjoint_duality_and_power_invariance():
    """Ad_star(g) = Ad(g)^-T; W^a = Ad_star(g_ab) W^b and V^a = Ad(g_ab) V^b keep W . V."""
    for _ in range(N_DRAWS):
        g, V_b, W_b = random_pose(), random_twist(), random_twist()
        assert np.allclose(arr(sp.Ad_star(g)), np.linalg.inv(arr(sp.Ad(g))).T, atol=1e-12)
        V_a, W_a = sp.Ad(g) @ V_b, sp.Ad_star(g) @ W_b
        assert np.isclose(float(W_a.T @ V_a), float(W_b.T @ V_b), rtol=1e-12, atol=1e-12)
        # the coadjoint of a composition composes like Ad
        g2 = random_pose()
        assert np.allclose(
            arr(sp.Ad_star(g @ g2)), arr(sp.Ad_star(g)) @ arr(sp.Ad_star(g2)), atol=1e-12
        )
        # a pure force f at point d of {A} is the wrench (f; d x f) about the origin of {A}
        f = RNG.normal(size=3)
        W = arr(sp.Ad_star(sp.SE3(np.eye(3), g[:3, 3])) @ ca.DM(np.r_[f, 0, 0, 0])).ravel()
        assert np.allclose(W, np.r_[f, np.cross(arr(g[:3, 3]).ravel(), f)], atol=1e-12)


def test_ad_star_equivariance():
    """Ad_star(g) ad_star(V) = ad_star(Ad(g) V) Ad_star(g) (used for the wheel in {H})."""
    for _ in range(N_DRAWS):
        g, V = random_pose(), random_twist()
        lhs = arr(sp.Ad_star(g) @ sp.ad_star(V))
        rhs = arr(sp.ad_star(sp.Ad(g) @ V) @ sp.Ad_star(g))
        assert np.allclose(lhs, rhs, atol=1e-11)


def test_exp_of_elementary_and_general_screws_matches_expm():
    screws = list(sp.Y_BH) + list(sp.Y_GB)
    w = RNG.normal(size=3)
    w /= np.linalg.norm(w)
    screws.append(np.r_[RNG.normal(size=3), w])  # a general unit screw
    screws.append(np.r_[RNG.normal(size=3), 0, 0, 0])  # a general prismatic screw
    for Y in screws:
        for theta in RNG.uniform(-3, 3, 5):
            assert np.allclose(
                arr(sp.exp_twist(Y, theta)), expm(arr(sp.hat_se3(Y)) * theta), atol=1e-12
            )
    with pytest.raises(ValueError):
        sp.exp_twist([0, 0, 0, 0, 0, 2.0], 0.1)


def test_poe_of_paper_screws_is_pose_from_coordinates():
    """PoE with Y_BH gives (rot_zxy(Theta), d) and with Y_GB gives (rot_zyx(Phi), d) (eq. 1)."""
    for _ in range(N_DRAWS):
        q = RNG.normal(size=6)
        assert np.allclose(arr(sp.poe(sp.Y_BH, q)), arr(sp.SE3(sp.rot_zxy(q[3:]), q[:3])))
        assert np.allclose(arr(sp.poe(sp.Y_GB, q)), arr(sp.SE3(sp.rot_zyx(q[3:]), q[:3])))


def test_poe_body_jacobian_and_derivative_by_finite_differences():
    """V = g^-1 g_dot = sum J_i q_dot_i (eq. 3) and J_dot_i of eq. 8, on random chains."""
    h = 1e-6
    for screws in (sp.Y_BH, sp.Y_GB):
        for _ in range(5):
            q, qd = RNG.normal(size=6), RNG.normal(size=6)
            g = arr(sp.poe(screws, q))
            g_dot = (arr(sp.poe(screws, q + h * qd)) - arr(sp.poe(screws, q - h * qd))) / (2 * h)
            V_fd = arr(sp.vee_se3(np.linalg.inv(g) @ g_dot)).ravel()
            J = sp.poe_body_jacobian(screws, q)
            V = sum(arr(J[i]).ravel() * qd[i] for i in range(6))
            assert np.allclose(V, V_fd, atol=1e-8)
            J_dot = sp.poe_body_jacobian_dot(J, qd)
            Jp = sp.poe_body_jacobian(screws, q + h * qd)
            Jm = sp.poe_body_jacobian(screws, q - h * qd)
            for i in range(6):
                fd = (arr(Jp[i]) - arr(Jm[i])) / (2 * h)
                assert np.allclose(arr(J_dot[i]), fd, atol=1e-8)


def test_chassis_body_jacobian_is_blockdiag_RT_E():
    """J_gb of the PoE with Y_GB is blockdiag(R_gb^T, E_zyx): the inverse used in eq. 22."""
    for _ in range(N_DRAWS):
        q = RNG.uniform(-1.3, 1.3, 6)
        J = np.hstack([arr(c) for c in sp.poe_body_jacobian(sp.Y_GB, q)])
        expected = np.zeros((6, 6))
        expected[:3, :3] = arr(sp.rot_zyx(q[3:])).T
        expected[3:, 3:] = arr(sp.E_zyx(q[3:]))
        assert np.allclose(J, expected, atol=1e-12)


def test_spatial_inertia_kinetic_energy():
    m, I_c = 3.0, np.diag([0.1, 0.2, 0.3])
    V = RNG.normal(size=6)
    T = 0.5 * float(ca.DM(V).T @ sp.spatial_inertia(m, I_c) @ ca.DM(V))
    assert np.isclose(T, 0.5 * m * V[:3] @ V[:3] + 0.5 * V[3:] @ I_c @ V[3:])


def test_symbolic_equals_numeric():
    """The same kernels on SX (through a Function), on MX and on DM give the same numbers."""
    q_sx, V_sx, W_sx = ca.SX.sym("q", 6), ca.SX.sym("V", 6), ca.SX.sym("W", 6)

    def kernel(q, V, W):
        g = sp.poe(sp.Y_BH, [q[i] for i in range(6)])
        gb = sp.SE3(sp.rot_zyx(q[3:6]), q[0:3])
        return ca.vertcat(
            ca.vec(sp.Ad(g) @ sp.Ad_inv(gb)),
            sp.ad(V) @ W,
            sp.ad_star(V) @ W,
            sp.Ad_star(g) @ W,
            ca.vec(sp.SE3_inv(g @ gb)),
            sp.E_zyx_inv(q[3:6]) @ V[3:6],
            ca.vec(sp.hat_se3(V)),
        )

    f_sx = ca.Function("k_sx", [q_sx, V_sx, W_sx], [kernel(q_sx, V_sx, W_sx)])
    q_mx, V_mx, W_mx = ca.MX.sym("q", 6), ca.MX.sym("V", 6), ca.MX.sym("W", 6)
    f_mx = ca.Function("k_mx", [q_mx, V_mx, W_mx], [kernel(q_mx, V_mx, W_mx)])
    for _ in range(N_DRAWS):
        q, V, W = RNG.uniform(-1.3, 1.3, 6), RNG.normal(size=6), RNG.normal(size=6)
        numeric = arr(kernel(ca.DM(q), ca.DM(V), ca.DM(W)))
        assert np.allclose(arr(f_sx(q, V, W)), numeric, rtol=1e-13, atol=1e-13)
        assert np.allclose(arr(f_mx(q, V, W)), numeric, rtol=1e-13, atol=1e-13)
        assert np.allclose(arr(kernel(q, V, W)), numeric, rtol=1e-13, atol=1e-13)  # numpy input


def test_pinocchio_correspondence_stated_in_module_docstring():
    pin = pytest.importorskip("pinocchio")
    for _ in range(N_DRAWS):
        g = random_pose()
        M = pin.SE3(arr(sp.rotation(g)), arr(sp.translation(g)).ravel())
        V, W = RNG.normal(size=6), RNG.normal(size=6)
        assert np.allclose(M.action, arr(sp.Ad(g)), atol=1e-12)
        assert np.allclose(M.act(pin.Motion(V)).vector, arr(sp.Ad(g) @ ca.DM(V)).ravel())
        assert np.allclose(M.actInv(pin.Motion(V)).vector, arr(sp.Ad_inv(g) @ ca.DM(V)).ravel())
        assert np.allclose(M.act(pin.Force(W)).vector, arr(sp.Ad_star(g) @ ca.DM(W)).ravel())
        # Pinocchio's motion cross product v.cross(m) is ad(v) m; its dual cross is ad_star(v) f
        V2 = RNG.normal(size=6)
        assert np.allclose(
            pin.Motion(V).cross(pin.Motion(V2)).vector, arr(sp.ad(V) @ ca.DM(V2)).ravel()
        )
        assert np.allclose(
            pin.Motion(V).cross(pin.Force(W)).vector, arr(sp.ad_star(V) @ ca.DM(W)).ravel()
        )
