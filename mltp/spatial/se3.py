"""SE(3), se(3) and the adjoint / coadjoint operators, twists V = (v; w) linear first.

Murray, Li, Sastry (MLS) secs. 2.3-2.4 and 4.3.3; paper sec. 2.2 and eq. 23. A pose is the 4 x 4
homogeneous matrix g = [[R, d], [0, 1]]. A twist V = (v; w) in R^6 has hat
hat_se3(V) = [[hat(w), v], [0, 0]]; a wrench W = (f; tau) (force first) is dual to it, so
W . V is a power.

For g_ab, the pose of frame {B} in frame {A}:

- ``Ad(g_ab)`` maps twist components from {B} to {A}: V^a = Ad(g_ab) V^b
  (hat(V^a) = g hat(V^b) g^-1);
- ``Ad_inv(g_ab) = Ad(g_ab)^-1 = Ad(g_ab^-1)`` maps twists from {A} to {B};
- ``Ad_star(g_ab) = Ad(g_ab)^-T`` maps wrench components from {B} to {A}: W^a = Ad_star(g_ab) W^b,
  the map that keeps the power invariant, W^a . V^a = W^b . V^b (paper eqs. 17, 20 and Alg. 2);
  its transpose Ad(g_ab)^T maps wrenches from {A} to {B}.
"""
from __future__ import annotations

import casadi as ca

from mltp.spatial._types import as_casadi
from mltp.spatial.so3 import hat, vee


def SE3(R, d):
    """The homogeneous matrix g = [[R, d], [0, 1]] of rotation R and translation d."""
    R, d = as_casadi(R), as_casadi(d)
    return ca.vertcat(ca.horzcat(R, d), ca.horzcat(0, 0, 0, 1))


def rotation(g):
    """The rotation block R of g."""
    return as_casadi(g)[:3, :3]


def translation(g):
    """The translation d of g (3 x 1)."""
    return as_casadi(g)[:3, 3]


def SE3_inv(g):
    """g^-1 = [[R^T, -R^T d], [0, 1]] (MLS eq. 2.22)."""
    R, d = rotation(g), translation(g)
    return SE3(R.T, -R.T @ d)


def hat_se3(V):
    """se(3) hat of the twist V = (v; w): [[hat(w), v], [0, 0]] (MLS eq. 2.30)."""
    V = as_casadi(V)
    return ca.vertcat(ca.horzcat(hat(V[3:6]), V[0:3]), ca.horzcat(0, 0, 0, 0))


def vee_se3(Vhat):
    """Inverse of `hat_se3`: (v; w) from a 4 x 4 element of se(3)."""
    Vhat = as_casadi(Vhat)
    return ca.vertcat(Vhat[:3, 3], vee(Vhat[:3, :3]))


def Ad(g):
    """Adjoint of g = (R, d): [[R, hat(d) R], [0, R]] (MLS eq. 2.58; paper eq. 23)."""
    R, d = rotation(g), translation(g)
    return ca.vertcat(ca.horzcat(R, hat(d) @ R), ca.horzcat(ca.DM.zeros(3, 3), R))


def Ad_inv(g):
    """Ad(g)^-1 = Ad(g^-1) = [[R^T, -R^T hat(d)], [0, R^T]] (MLS eq. 2.59)."""
    R, d = rotation(g), translation(g)
    return ca.vertcat(ca.horzcat(R.T, -R.T @ hat(d)), ca.horzcat(ca.DM.zeros(3, 3), R.T))


def Ad_star(g):
    """Coadjoint Ad(g)^-T = [[R, 0], [hat(d) R, R]]: wrenches, moving frame to fixed frame.

    W^a = Ad_star(g_ab) W^b, the dual of V^a = Ad(g_ab) V^b (paper eq. 17, Ad*_g = Ad_g^-T).
    """
    R, d = rotation(g), translation(g)
    return ca.vertcat(ca.horzcat(R, ca.DM.zeros(3, 3)), ca.horzcat(hat(d) @ R, R))


def ad(V):
    """Lie bracket as a matrix: ad(V) = [[hat(w), hat(v)], [0, hat(w)]], ad(V1) V2 = [V1, V2].

    [V1, V2] = vee(hat(V1) hat(V2) - hat(V2) hat(V1)) (MLS sec. 2.4; paper footnote to eq. 8).
    """
    V = as_casadi(V)
    hw, hv = hat(V[3:6]), hat(V[0:3])
    return ca.vertcat(ca.horzcat(hw, hv), ca.horzcat(ca.DM.zeros(3, 3), hw))


def ad_star(V):
    """ad_star(V) = -ad(V)^T = [[hat(w), 0], [hat(v), hat(w)]] (paper eq. 25, MLS sec. 4.3.3).

    The gyroscopic / centrifugal wrench of a body with inertia M at twist V is ad_star(V) M V.
    """
    V = as_casadi(V)
    hw, hv = hat(V[3:6]), hat(V[0:3])
    return ca.vertcat(ca.horzcat(hw, ca.DM.zeros(3, 3)), ca.horzcat(hv, hw))


def spatial_inertia(m, I_c):
    """Generalised inertia at the centre of mass, M = [[m I_3, 0], [0, I_c]] (MLS eq. 4.17).

    The frame sits at the CoM; the kinetic energy is 0.5 V^T M V for the body twist V.
    """
    I_c = as_casadi(I_c)
    return ca.vertcat(
        ca.horzcat(m * ca.DM.eye(3), ca.DM.zeros(3, 3)),
        ca.horzcat(ca.DM.zeros(3, 3), I_c),
    )
