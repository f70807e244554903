"""Suspension joints {B} -> {H}: one degree of freedom z, driven in time by the steer delta.

Paper sec. 2.2, eqs. 1-14. A joint gives, for travel z and steering-wheel angle delta,

- the pose g_bh(z, delta) of the knuckle frame {H} in the chassis frame {B};
- the Jacobians J_bh_z, J_bh_delta of the body twist, V_bh = J_bh_z zdot + J_bh_delta deltadot
  (eq. 6, components in {H});
- the bias Vdot_bh_bias = Jdot_bh_z zdot + Jdot_bh_delta deltadot + J_bh_delta deltaddot, so that
  Vdot_bh = J_bh_z zddot + Vdot_bh_bias (eq. 12).

The generalised force tau of a joint is the component J_bh_z^T W along z of the wrench W that the
chassis applies to the knuckle (in {H}); positive tau pushes z up.

Two joints: `PrismaticSuspension` (a vertical slider, the case checked against Pinocchio) and
`PolynomialSuspension` (the fitted kinematics of eq. 2 through the product of exponentials).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import casadi as ca
import numpy as np

from mltp.spatial import SE3, Rz, Y_BH, poe, poe_body_jacobian, poe_body_jacobian_dot
from mltp.spatial._types import as_casadi

#: Exponents (r, s) of the monomials z^r delta^s of the complete cubic of eq. 2, in storage order.
CUBIC_MONOMIALS: tuple[tuple[int, int], ...] = tuple(
    (r, n - r) for n in range(4) for r in range(n, -1, -1)
)


@dataclass(frozen=True)
class SuspensionKinematics:
    """What the articulated-body algorithm needs from one suspension joint at one instant."""

    g_bh: object  # 4 x 4 pose of {H} in {B}
    J_bh_z: object  # 6 x 1, components in {H}
    J_bh_delta: object  # 6 x 1, components in {H}
    Vdot_bh_bias: object  # 6 x 1: Jdot_bh_z zdot + Jdot_bh_delta deltadot + J_bh_delta deltaddot


class SuspensionJoint(Protocol):
    """Interface of a suspension joint: kinematics at (z, zdot, delta, deltadot, deltaddot)."""

    def kinematics(self, z, zdot, delta, deltadot, deltaddot) -> SuspensionKinematics: ...


@dataclass(frozen=True)
class PrismaticSuspension:
    """Vertical slider: g_bh = (Rz(steer), d_bh0 + z e_z), with a fixed steer angle about z_b.

    V_bh = e_z zdot, so J_bh_z = (0, 0, 1, 0, 0, 0), J_bh_delta = 0 and the bias vanishes
    (Rz(steer) leaves e_z unchanged).
    """

    d_bh0: tuple[float, float, float]  # hub position in {B} at z = 0 [m]
    steer: float = 0.0  # fixed rotation of {H} about z_b [rad]

    def g_bh(self, z, delta=0.0):
        """Pose of {H} in {B}; independent of delta."""
        return SE3(Rz(self.steer), ca.DM(self.d_bh0) + ca.DM([0.0, 0.0, 1.0]) * z)

    def kinematics(self, z, zdot, delta, deltadot, deltaddot) -> SuspensionKinematics:
        return SuspensionKinematics(
            g_bh=self.g_bh(z),
            J_bh_z=ca.DM([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            J_bh_delta=ca.DM.zeros(6),
            Vdot_bh_bias=ca.DM.zeros(6),
        )


@dataclass(frozen=True)
class CubicPolynomial2D:
    """Complete cubic p(z, delta) = sum_{r+s<=3} a_rs z^r delta^s (paper eq. 2).

    `coeffs` holds the ten a_rs in the order of `CUBIC_MONOMIALS`:
    1, z, delta, z^2, z delta, delta^2, z^3, z^2 delta, z delta^2, delta^3.
    """

    coeffs: tuple[float, ...]

    def __post_init__(self):
        if len(self.coeffs) != len(CUBIC_MONOMIALS):
            raise ValueError(f"a complete cubic has 10 coefficients, got {len(self.coeffs)}")
        object.__setattr__(self, "coeffs", tuple(float(a) for a in self.coeffs))

    @classmethod
    def from_matrix(cls, a) -> CubicPolynomial2D:
        """From a[r, s] (4 x 4, entries with r + s > 3 must be zero)."""
        a = np.asarray(a, dtype=float)
        if a.shape != (4, 4):
            raise ValueError(f"coefficient matrix must be 4 x 4, got {a.shape}")
        if any(a[r, s] != 0.0 for r in range(4) for s in range(4) if r + s > 3):
            raise ValueError("entries a[r, s] with r + s > 3 must be zero for a complete cubic")
        return cls(tuple(a[r, s] for r, s in CUBIC_MONOMIALS))

    def derivative(self, n_z: int, n_delta: int, z, delta):
        """d^(n_z + n_delta) p / dz^n_z ddelta^n_delta at (z, delta)."""
        total = 0
        for a, (r, s) in zip(self.coeffs, CUBIC_MONOMIALS, strict=True):
            if a == 0.0 or r < n_z or s < n_delta:
                continue
            factor = a * _falling(r, n_z) * _falling(s, n_delta)
            total = total + factor * _power(z, r - n_z) * _power(delta, s - n_delta)
        return as_casadi(total)

    def __call__(self, z, delta):
        return self.derivative(0, 0, z, delta)


def _power(x, n: int):
    """x^n by repeated products (no pow nodes in the expression graph); x^0 = 1."""
    out = 1.0
    for _ in range(n):
        out = out * x
    return out


def _falling(n: int, k: int) -> int:
    """Falling factorial n (n-1) ... (n-k+1): the factor of d^k/dx^k x^n."""
    out = 1
    for j in range(k):
        out *= n - j
    return out


@dataclass(frozen=True)
class PolynomialSuspension:
    """Fitted suspension: q_bh,i(z, delta) cubic (eq. 2), g_bh by the PoE of eq. 1.

    q_bh = (d_bh; Theta_bh), Theta_bh Euler ZXY (Theta_1 = steer, Theta_2 = camber-like roll about
    x, Theta_3 = rotation about the hub axis y); with the paper's choice z = d_bh,3 the third
    polynomial is z itself. `spring_length` is l(z, delta) of the spring-damper (sec. 2.2).
    """

    q_bh: tuple[CubicPolynomial2D, ...]
    spring_length: CubicPolynomial2D

    def __post_init__(self):
        if len(self.q_bh) != 6:
            raise ValueError(f"q_bh needs 6 polynomials, got {len(self.q_bh)}")

    def coordinates(self, z, delta):
        """q_bh and its first and second partial derivatives at (z, delta) (eqs. 2, 4, 9).

        Returns (q, q_z, q_delta, q_zz, q_zdelta, q_deltadelta), each a list of 6 expressions.
        """
        orders = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))
        return tuple([p.derivative(nz, nd, z, delta) for p in self.q_bh] for nz, nd in orders)

    def g_bh(self, z, delta):
        """Pose of {H} in {B}, g_bh = e^{Y_1 q_1} ... e^{Y_6 q_6} (eq. 1)."""
        q = self.coordinates(z, delta)[0]
        return poe(Y_BH, q)

    def jacobians(self, z, zdot, delta, deltadot):
        """(J_bh_z, J_bh_delta, Jdot_bh_z, Jdot_bh_delta), 6 x 1 each (eqs. 5, 8, 10, 11).

        Eq. 11 with its last bracket as q_zdelta zdot + q_deltadelta deltadot.
        """
        q, q_z, q_d, q_zz, q_zd, q_dd = self.coordinates(z, delta)
        J = poe_body_jacobian(Y_BH, q)
        q_dot = [q_z[i] * zdot + q_d[i] * deltadot for i in range(6)]  # eq. 4
        J_dot = poe_body_jacobian_dot(J, q_dot)  # eq. 8
        J_bh_z = _sum(J[i] * q_z[i] for i in range(6))
        J_bh_delta = _sum(J[i] * q_d[i] for i in range(6))
        Jdot_bh_z = _sum(
            J_dot[i] * q_z[i] + J[i] * (q_zz[i] * zdot + q_zd[i] * deltadot) for i in range(6)
        )
        Jdot_bh_delta = _sum(
            J_dot[i] * q_d[i] + J[i] * (q_zd[i] * zdot + q_dd[i] * deltadot) for i in range(6)
        )
        return J_bh_z, J_bh_delta, Jdot_bh_z, Jdot_bh_delta

    def kinematics(self, z, zdot, delta, deltadot, deltaddot) -> SuspensionKinematics:
        J_bh_z, J_bh_delta, Jdot_bh_z, Jdot_bh_delta = self.jacobians(z, zdot, delta, deltadot)
        return SuspensionKinematics(
            g_bh=self.g_bh(z, delta),
            J_bh_z=J_bh_z,
            J_bh_delta=J_bh_delta,
            Vdot_bh_bias=Jdot_bh_z * zdot + Jdot_bh_delta * deltadot + J_bh_delta * deltaddot,
        )

    def spring_generalised_force(self, z, zdot, delta, deltadot, k_s, l_0, c_d):
        """tau on z of a linear spring-damper along l (eqs. 13-14).

        F = k_s (l - l_0) + c_d l_dot is the tension (positive when stretched), with
        l_dot = l_z zdot + l_delta deltadot. Its virtual work on the knuckle is -F dl, hence
        tau = -F dl/dz (eq. 14 takes F as the force pushing the ends apart).
        """
        l = self.spring_length(z, delta)
        l_z = self.spring_length.derivative(1, 0, z, delta)
        l_dot = l_z * zdot + self.spring_length.derivative(0, 1, z, delta) * deltadot
        F = k_s * (l - l_0) + c_d * l_dot
        return -F * l_z


def _sum(terms):
    total = None
    for t in terms:
        total = t if total is None else total + t
    return total
