"""Spatial algebra for the multibody model: SO(3), SE(3), screws, Ad / ad / coadjoint.

Every kernel is written once against casadi operations and works on SX, MX and DM alike
(numpy or float input becomes DM), so the same code builds the NLP symbolically and is tested
numerically.

Conventions (Murray, Li, Sastry, A Mathematical Introduction to Robotic Manipulation, ch. 2-4,
and the paper, Domenighini et al. 2023, sec. 2):

- twist V = (v; w), linear part first; wrench W = (f; tau), force first; W . V is a power;
- ``g_ab`` is the pose of {B} in {A}; body ("distal") twist V_ab = vee(g_ab^-1 g_ab_dot) in {B};
- ``Ad(g_ab)`` takes twists from {B} to {A}; ``Ad_star(g_ab) = Ad(g_ab)^-T`` takes wrenches from
  {B} to {A}; ``ad(V) X = [V, X]``; ``ad_star(V) = -ad(V)^T``;
- the body Newton-Euler equation at the CoM is W = M V_dot + ad_star(V) M V with
  M = [[m I, 0], [0, I_c]].

Featherstone (Rigid Body Dynamics Algorithms) orders spatial vectors angular first, (w; v):
with P = [[0, I], [I, 0]], his motion vector is P V, his force vector P W, his ^A X_B
(coordinates of {B} -> {A}) equals P Ad(g_ab) P, his crm(P V) = P ad(V) P and
crf(P V) = P ad_star(V) P; his X^* is P Ad_star P.

Pinocchio orders Motion and Force linear first like this package: ``pin.Motion(v, w)`` is V,
``pin.Force(f, tau)`` is W, and for ``M = pin.SE3(R, d)`` (= g_ab), ``M.act(motion)`` is
Ad(g_ab) V, ``M.actInv(motion)`` is Ad_inv(g_ab) V, ``M.act(force)`` is Ad_star(g_ab) W and
``M.action`` is the matrix Ad(g_ab). A free-flyer joint's velocity is the body twist of its frame.
"""
from mltp.spatial.screws import (
    Y_BH,
    Y_GB,
    exp_twist,
    poe,
    poe_body_jacobian,
    poe_body_jacobian_dot,
)
from mltp.spatial.se3 import (
    SE3,
    SE3_inv,
    Ad,
    Ad_inv,
    Ad_star,
    ad,
    ad_star,
    hat_se3,
    rotation,
    spatial_inertia,
    translation,
    vee_se3,
)
from mltp.spatial.so3 import E_zxy, E_zyx, E_zyx_inv, Rx, Ry, Rz, hat, rot_zxy, rot_zyx, vee

__all__ = [
    "SE3",
    "SE3_inv",
    "Ad",
    "Ad_inv",
    "Ad_star",
    "E_zxy",
    "E_zyx",
    "E_zyx_inv",
    "Rx",
    "Ry",
    "Rz",
    "Y_BH",
    "Y_GB",
    "ad",
    "ad_star",
    "exp_twist",
    "hat",
    "hat_se3",
    "poe",
    "poe_body_jacobian",
    "poe_body_jacobian_dot",
    "rot_zxy",
    "rot_zyx",
    "rotation",
    "spatial_inertia",
    "translation",
    "vee",
    "vee_se3",
]
