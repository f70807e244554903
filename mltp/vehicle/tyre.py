"""Tyre: slips and the Magic Formula with load sensitivity, camber and combined slip.

Sign convention: ISO as in Pacejka, Tyre and Vehicle Dynamics (3rd ed., sec. 2.2 and 4.3).
In the wheel frame (x along the wheel heading, y to its left, z up):
- practical longitudinal slip  kappa = (omega R - V_x) / V_x    (> 0 driving, Fx > 0)
- slip angle                   alpha = atan(-V_y / V_x)          (> 0 gives Fy > 0, to the left)
- inclination (camber) gamma  > 0 when the wheel top leans to +y (left); camber thrust pushes
  towards the lean, Fy_gamma = pVy3 Fz gamma.
Pure-slip formulas follow Pacejka eqs. 4.E9-4.E30 with the shifts S_H, S_V and all scaling factors
lambda dropped, except the camber vertical shift S_Vy; combined slip uses the cosine weighting
functions G_xa, G_yk of eqs. 4.E50-4.E57 (without the shift terms). `kappa`/`alpha` names are
used in this module only (elsewhere they would collide with curvature and acceleration).

All functions are casadi-generic: they work on floats, numpy arrays, SX, MX and DM.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mltp.vehicle.params import MagicFormula


def smooth_positive(x, eps: float):
    """A C-infinity approximation of max(x, 0) that stays > 0: (x + sqrt(x^2 + eps^2)) / 2.

    Its error against max(x, 0) is at most eps/2 (at x = 0) and decays like eps^2 / (4 |x|).
    """
    return 0.5 * (x + ca.sqrt(x * x + eps * eps))


def slips(v_x, v_y, omega, radius):
    """Practical slip kappa and slip angle alpha of a wheel moving forwards (v_x > 0)."""
    kappa = (omega * radius - v_x) / v_x
    alpha = ca.atan(-v_y / v_x)
    return kappa, alpha


def pure_longitudinal(mf: MagicFormula, fz, kappa, gamma):
    """Fx0(Fz, kappa, gamma), Pacejka eqs. 4.E9-4.E18 (no shifts)."""
    dfz = (fz - mf.Fz0) / mf.Fz0
    c_x = mf.pCx1
    mu_x = (mf.pDx1 + mf.pDx2 * dfz) * (1 - mf.pDx3 * gamma * gamma)
    d_x = mu_x * fz
    k_xk = fz * mf.pKx1 * ca.exp(mf.pKx3 * dfz)  # slip stiffness dFx/dkappa at kappa = 0
    b_x = k_xk / (c_x * d_x)
    bk = b_x * kappa
    return d_x * ca.sin(c_x * ca.atan(bk - mf.pEx1 * (bk - ca.atan(bk))))


def pure_lateral(mf: MagicFormula, fz, alpha, gamma):
    """Fy0(Fz, alpha, gamma), Pacejka eqs. 4.E19-4.E30 (shifts dropped except camber S_Vy)."""
    dfz = (fz - mf.Fz0) / mf.Fz0
    c_y = mf.pCy1
    mu_y = (mf.pDy1 + mf.pDy2 * dfz) * (1 - mf.pDy3 * gamma * gamma)
    d_y = mu_y * fz
    k_ya = mf.pKy1 * mf.Fz0 * ca.sin(2 * ca.atan(fz / (mf.pKy2 * mf.Fz0)))  # cornering stiffness
    b_y = k_ya / (c_y * d_y)
    ba = b_y * alpha
    s_vy = fz * mf.pVy3 * gamma
    return d_y * ca.sin(c_y * ca.atan(ba - mf.pEy1 * (ba - ca.atan(ba)))) + s_vy


def combined_weights(mf: MagicFormula, kappa, alpha):
    """Weighting functions (G_xa, G_yk) of combined slip, Pacejka eqs. 4.E51-4.E56 (no shifts)."""
    b_xa = mf.rBx1 * ca.cos(ca.atan(mf.rBx2 * kappa))
    g_xa = ca.cos(mf.rCx1 * ca.atan(b_xa * alpha))
    b_yk = mf.rBy1 * ca.cos(ca.atan(mf.rBy2 * alpha))
    g_yk = ca.cos(mf.rCy1 * ca.atan(b_yk * kappa))
    return g_xa, g_yk


def magic_formula(mf: MagicFormula, fz, kappa, alpha, gamma):
    """Combined-slip tyre forces (Fx, Fy) in the wheel frame for a (positive) vertical load fz."""
    g_xa, g_yk = combined_weights(mf, kappa, alpha)
    return g_xa * pure_longitudinal(mf, fz, kappa, gamma), g_yk * pure_lateral(mf, fz, alpha, gamma)


def peak_friction(mf: MagicFormula, fz) -> tuple:
    """Peak friction coefficients (mu_x, mu_y) at zero camber for load fz (the D/Fz of 4.E11, 4.E23)."""
    dfz = (fz - mf.Fz0) / mf.Fz0
    return mf.pDx1 + mf.pDx2 * dfz, mf.pDy1 + mf.pDy2 * dfz


def peak_slip_ratio(mf: MagicFormula, load_range: tuple[float, float] = (0.25, 3.0)) -> float:
    """The largest slip ratio at which the pure longitudinal force peaks, over loads from
    load_range[0] to load_range[1] times Fz0: beyond it the wheel's spin is unstable (dFx/dkappa < 0)."""
    kappa = np.linspace(1e-3, 1.0, 2000)
    peaks = []
    for share in np.linspace(*load_range, 12):
        fx = np.asarray(pure_longitudinal(mf, share * mf.Fz0 * np.ones_like(kappa), kappa, 0.0)).ravel()
        peaks.append(kappa[int(np.argmax(fx))])
    return float(max(peaks))
