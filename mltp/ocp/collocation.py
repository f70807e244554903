"""Collocation coefficients on the unit interval (paper eq. 29).

The state on interval k is the Lagrange polynomial p_k through tau_0 = 0 and the collocation points
tau_1..tau_d. `C[r, j]` = dL_r/dtau (tau_j) for j = 1..d gives p_k'(tau_j) = sum_r C[r, j] x_r, and
`D[r]` = L_r(1) gives the end value. Radau IIA points end at tau_d = 1 (L-stable, order 2d-1);
Gauss-Legendre points are interior (A-stable, not L-stable, order 2d).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Collocation:
    scheme: str
    degree: int
    tau: np.ndarray  # (d+1,) with tau[0] = 0
    C: np.ndarray  # (d+1, d+1) derivative of basis r at point j (column 0 unused)
    D: np.ndarray  # (d+1,) basis values at tau = 1

    @property
    def quadrature_weights(self) -> np.ndarray:
        """(d,) b_j = integral over [0, 1] of the Lagrange basis on the collocation points tau_1..d:
        the interpolatory quadrature of the scheme (exact to degree 2d - 2 for Radau, 2d - 1 Legendre)."""
        pts, d = self.tau[1:], self.degree
        return np.array([np.polyval(np.polyint(np.polyfit(pts, np.eye(d)[j], d - 1)), 1.0) for j in range(d)])

    @property
    def ends_at_one(self) -> bool:
        return self.scheme == "radau"


def collocation(scheme: str, degree: int) -> Collocation:
    if scheme not in ("radau", "legendre"):
        raise ValueError(f"unknown collocation scheme {scheme!r}: expected 'radau' or 'legendre'")
    tau = np.array([0.0] + list(ca.collocation_points(degree, scheme)))
    d = degree
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    for r in range(d + 1):
        others = [tau[m] for m in range(d + 1) if m != r]
        basis = np.poly1d(np.poly(others)) / np.prod([tau[r] - t for t in others])
        D[r] = basis(1.0)
        dbasis = basis.deriv()
        for j in range(d + 1):
            C[r, j] = dbasis(tau[j])
    return Collocation(scheme, degree, tau, C, D)
