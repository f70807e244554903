"""Exponentials of screws, the product of exponentials and its body Jacobian with derivative.

Paper eqs. 1, 3 and 8; MLS secs. 2.3.2, 3.2.2 and 3.4. The screws are constant numeric vectors
(v; w) with w = 0 (prismatic) or |w| = 1 (revolute); the joint values may be symbolic.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mltp.spatial.se3 import SE3, Ad_inv, ad
from mltp.spatial.so3 import Rx, Ry, Rz, hat

def _unit_screws(order: tuple[int, ...]) -> tuple[np.ndarray, ...]:
    """Unit screws e_i of R^6 (V = (v; w)) in the order of the coordinates they belong to."""
    return tuple(np.eye(6)[i] for i in order)


#: Screws of the six coordinates q_bh = (d_bh; Theta_bh), Euler ZXY (paper eq. 1): x, y, z, then
#: rotations about z, x, y.
Y_BH: tuple[np.ndarray, ...] = _unit_screws((0, 1, 2, 5, 3, 4))

#: Screws of the six coordinates q_gb = (d_gb; Phi_gb), Euler ZYX (paper eq. 22): x, y, z, then
#: rotations about z, y, x.
Y_GB: tuple[np.ndarray, ...] = _unit_screws((0, 1, 2, 5, 4, 3))

_AXIS_ROTATIONS = (Rx, Ry, Rz)


def exp_twist(Y, theta):
    """exp(hat(Y) theta) for a constant unit screw Y = (v; w) (MLS eqs. 2.32 and 2.36).

    w = 0: pure translation (I, v theta). |w| = 1: R = exp(hat(w) theta) (Rodrigues) and
    d = (I - R)(w x v) + w w^T v theta. A rotation about a coordinate axis through the origin
    (the elementary screws Y_4..Y_6 of eq. 1) returns the elementary matrix Rx, Ry or Rz.
    """
    Y = np.asarray(Y, dtype=float).reshape(6)
    v, w = Y[:3], Y[3:]
    nw = np.linalg.norm(w)
    if nw == 0.0:
        return SE3(ca.DM.eye(3), ca.DM(v) * theta)
    if abs(nw - 1.0) > 1e-12:
        raise ValueError(f"screw rotation part must be zero or unit, got |w| = {nw}")
    axis = np.flatnonzero(w)
    if len(axis) == 1 and w[axis[0]] == 1.0 and not v.any():
        return SE3(_AXIS_ROTATIONS[axis[0]](theta), ca.DM.zeros(3))
    W = hat(w)
    R = ca.DM.eye(3) + ca.sin(theta) * W + (1 - ca.cos(theta)) * (W @ W)
    d = (ca.DM.eye(3) - R) @ ca.DM(np.cross(w, v)) + ca.DM(w * (w @ v)) * theta
    return SE3(R, d)


def poe(screws, q):
    """Product of exponentials exp(hat(Y_1) q_1) ... exp(hat(Y_n) q_n), offset g(0) = I (eq. 1)."""
    g = exp_twist(screws[0], q[0])
    for Y, qi in zip(screws[1:], q[1:], strict=True):
        g = g @ exp_twist(Y, qi)
    return g


def poe_body_jacobian(screws, q):
    """Body Jacobian columns J_i = Ad(e^{Y_i q_i} ... e^{Y_n q_n})^-1 Y_i (eq. 3, MLS eq. 3.55).

    V = g^-1 g_dot = sum_i J_i q_dot_i for g = poe(screws, q). Returns a list of 6 x 1 columns.
    """
    n = len(screws)
    columns = [None] * n
    tail = None  # e^{Y_{i+1} q_{i+1}} ... e^{Y_n q_n}; e^{Y_i q_i} leaves Y_i unchanged
    for i in reversed(range(n)):
        Y = ca.DM(screws[i])
        columns[i] = Y if tail is None else Ad_inv(tail) @ Y
        e_i = exp_twist(screws[i], q[i])
        tail = e_i if tail is None else e_i @ tail
    return columns


def poe_body_jacobian_dot(columns, q_dot):
    """Derivatives of the body-Jacobian columns: J_dot_i = -sum_{j>i} ad(J_j q_dot_j) J_i (eq. 8).

    `columns` as returned by `poe_body_jacobian`; `q_dot` the joint rates.
    """
    n = len(columns)
    derivatives = [None] * n
    V_tail = None  # sum_{j>i} J_j q_dot_j, the body velocity of the tail of the chain
    for i in reversed(range(n)):
        derivatives[i] = ca.DM.zeros(6) if V_tail is None else -ad(V_tail) @ columns[i]
        term = columns[i] * q_dot[i]
        V_tail = term if V_tail is None else V_tail + term
    return derivatives
