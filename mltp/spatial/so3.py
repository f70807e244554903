"""Rotations: so(3) hat/vee, elementary rotations and the two Euler sequences of the paper.

Murray, Li, Sastry (MLS), A Mathematical Introduction to Robotic Manipulation, sec. 2.2.
Euler angles are stored in the order of the sequence (first angle = first rotation):

- chassis, ZYX (paper sec. 2.1): ``Phi_gb = (yaw, pitch, roll)``,
  ``R_gb = Rz(Phi_1) Ry(Phi_2) Rx(Phi_3)`` (the same convention as the track frames);
- suspension, ZXY (paper eq. 1, screws Y_4, Y_5, Y_6): ``Theta_bh = (Theta_1, Theta_2, Theta_3)``,
  ``R_bh = Rz(Theta_1) Rx(Theta_2) Ry(Theta_3)``; Theta_1 is the wheel steer angle.

``E_*`` map Euler-angle rates to the body angular velocity: ``omega = E(angles) angles_dot`` with
``hat(omega) = R^T R_dot`` (MLS eq. 2.53, body velocity).
"""
from __future__ import annotations

import casadi as ca

from mltp.spatial._types import as_casadi


def hat(w):
    """so(3) hat: the skew matrix with hat(w) u = w x u (MLS eq. 2.4)."""
    w = as_casadi(w)
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]),
        ca.horzcat(w[2], 0, -w[0]),
        ca.horzcat(-w[1], w[0], 0),
    )


def vee(W):
    """Inverse of `hat`: the vector of a 3 x 3 skew matrix (its skew part for any matrix)."""
    W = as_casadi(W)
    return 0.5 * ca.vertcat(W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1])


def Rx(a):
    """Rotation by angle a about x (MLS eq. 2.6 with omega = e_x)."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def Ry(a):
    """Rotation by angle a about y."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def Rz(a):
    """Rotation by angle a about z."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def rot_zyx(Phi):
    """R = Rz(Phi_1) Ry(Phi_2) Rx(Phi_3): chassis R_gb from Phi_gb = (yaw, pitch, roll)."""
    Phi = as_casadi(Phi)
    return Rz(Phi[0]) @ Ry(Phi[1]) @ Rx(Phi[2])


def rot_zxy(Theta):
    """R = Rz(Theta_1) Rx(Theta_2) Ry(Theta_3): knuckle orientation R_bh from Theta_bh."""
    Theta = as_casadi(Theta)
    return Rz(Theta[0]) @ Rx(Theta[1]) @ Ry(Theta[2])


def E_zyx(Phi):
    """Body angular velocity from ZYX rates: omega_gb = E_zyx(Phi) Phi_dot.

    omega = Rx^T Ry^T e_z yaw_dot + Rx^T e_y pitch_dot + e_x roll_dot.
    """
    Phi = as_casadi(Phi)
    s2, c2 = ca.sin(Phi[1]), ca.cos(Phi[1])
    s3, c3 = ca.sin(Phi[2]), ca.cos(Phi[2])
    return ca.vertcat(
        ca.horzcat(-s2, 0, 1),
        ca.horzcat(c2 * s3, c3, 0),
        ca.horzcat(c2 * c3, -s3, 0),
    )


def E_zyx_inv(Phi):
    """Inverse of `E_zyx`: Phi_dot = E_zyx_inv(Phi) omega_gb (singular at pitch = +-pi/2).

    The angular half of the inverse geometric Jacobian of paper eq. 22.
    """
    Phi = as_casadi(Phi)
    c2, t2 = ca.cos(Phi[1]), ca.tan(Phi[1])
    s3, c3 = ca.sin(Phi[2]), ca.cos(Phi[2])
    return ca.vertcat(
        ca.horzcat(0, s3 / c2, c3 / c2),
        ca.horzcat(0, c3, -s3),
        ca.horzcat(1, s3 * t2, c3 * t2),
    )


def E_zxy(Theta):
    """Body angular velocity from ZXY rates: omega_bh = E_zxy(Theta) Theta_dot.

    omega = Ry^T Rx^T e_z Theta1_dot + Ry^T e_x Theta2_dot + e_y Theta3_dot.
    """
    Theta = as_casadi(Theta)
    s2, c2 = ca.sin(Theta[1]), ca.cos(Theta[1])
    s3, c3 = ca.sin(Theta[2]), ca.cos(Theta[2])
    return ca.vertcat(
        ca.horzcat(-s3 * c2, c3, 0),
        ca.horzcat(s2, 0, 1),
        ca.horzcat(c3 * c2, s3, 0),
    )
