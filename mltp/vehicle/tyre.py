"""Tyre: slips and the Magic Formula steady-state forces, MF 6.1 and MF 5.2 (Pacejka, Tire and
Vehicle Dynamics, 3rd ed., sec. 4.3.2, eqs. 4.E1-4.E67; the 5.2 variant as in the 2nd ed.).

Sign convention: Pacejka's (sec. 2.2) with the ISO axes. In the wheel frame (x along the wheel
heading, y to its left, z up):
- practical longitudinal slip  kappa = (omega R - V_x) / V_x    (> 0 driving, Fx > 0)
- slip angle alpha, tan(alpha) = -V_y / V_x                      (> 0 gives Fy > 0, to the left);
  the formulas take alpha* = tan(alpha) (4.E3); a car file's coefficient block takes alpha itself
  (the two differ by 1 % at 10 deg)
- inclination (camber) gamma  > 0 when the wheel top leans to +y (left).
A property file whose cornering stiffness is negative takes the ISO 8855 slip and inclination
angles, both of the opposite sign (`MagicFormula.iso_angles`); the public functions below take
ours and evaluate the file's formulas at (-alpha, -gamma).
Pure slip 4.E9-4.E30 with their shifts, load, camber and inflation-pressure terms and the scaling
factors lambda; combined slip by the weighting functions G_xa, G_yk and the kappa-induced side
force S_Vyk of 4.E50-4.E67. Turn slip is left out (the zeta factors are 1), as are the slip-speed
decay of friction (LMUV) and the aligning moment. `kappa`/`alpha` names are used in this module
only (elsewhere they would collide with curvature and acceleration).

All functions are casadi-generic: they work on floats, numpy arrays, SX, MX and DM. Terms whose
coefficients are zero are not built, so a short coefficient block makes a small expression.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mltp.vehicle.tyre_params import MagicFormula

#: A_mu of the digressive friction scaling LMU' = A_mu LMU / (1 + (A_mu - 1) LMU) (4.E8)
A_MU = 10.0
#: smoothing of sgn() in the curvature factors, relative to the slip where the linear force
#: would reach the peak (D / K, a few hundredths): small against the slips that matter
SIGN_SHARE = 1e-2
#: smoothing of |gamma| in the cornering stiffness [rad]: small against any static camber (degrees)
ABS_CAMBER_EPS = 1e-3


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


def _load(mf: MagicFormula, fz):
    """The nominal load F_z0' = F_z0 LFZO and the normalised load change dfz (4.E1-4.E2)."""
    fz0 = mf.Fz0 * mf.LFZO
    return fz0, (fz - fz0) / fz0


def _pressure(mf: MagicFormula) -> float:
    """The normalised inflation-pressure change dpi (4.E2b); 0 without a nominal pressure."""
    return (mf.p - mf.p0) / mf.p0 if mf.p0 > 0 else 0.0


def _digressive(scale: float) -> float:
    return A_MU * scale / (1.0 + (A_MU - 1.0) * scale)


def _at_most_one(e):
    """A curvature factor E, which the formulas require to be at most 1."""
    return min(e, 1.0) if isinstance(e, float) else ca.fmin(e, 1.0)


def _sign(x, width: float):
    return x / ca.sqrt(x * x + width * width)


def _smooth_abs(x):
    return abs(x) if isinstance(x, float) else ca.sqrt(x * x + ABS_CAMBER_EPS ** 2)


def _camber(mf: MagicFormula, gamma):
    """(gamma_x, gamma_y): the camber the longitudinal and lateral formulas take; MF 6.1 uses
    gamma* = sin(gamma) laterally, MF 5.2 the scaled gamma LGAX, LGAY."""
    if mf.version == "61":
        return gamma, ca.sin(gamma)
    return gamma * mf.LGAX, gamma * mf.LGAY


def _formula(b, c, d, e, x):
    """The Magic Formula D sin(C atan(B x - E (B x - atan(B x)))) (4.E6)."""
    bx = b * x
    return d * ca.sin(c * ca.atan(bx - e * (bx - ca.atan(bx))))


def mu_x(mf: MagicFormula, fz, gamma):
    """Peak longitudinal friction mu_x (4.E13)."""
    return _mu_x(mf, _load(mf, fz)[1], gamma)


def _mu_x(mf: MagicFormula, dfz, gamma):
    dpi = _pressure(mf)
    gx, _ = _camber(mf, gamma)
    return (mf.pDx1 + mf.pDx2 * dfz) * (1 + mf.ppx3 * dpi + mf.ppx4 * dpi ** 2) * (1 - mf.pDx3 * gx * gx) * mf.LMUX


def slip_stiffness(mf: MagicFormula, fz):
    """Longitudinal slip stiffness K_x,kappa = dFx0/dkappa at kappa + S_Hx = 0 (4.E15)."""
    return _slip_stiffness(mf, fz, _load(mf, fz)[1])


def _slip_stiffness(mf: MagicFormula, fz, dfz):
    dpi = _pressure(mf)
    return fz * (mf.pKx1 + mf.pKx2 * dfz) * ca.exp(mf.pKx3 * dfz) * (1 + mf.ppx1 * dpi + mf.ppx2 * dpi ** 2) * mf.LKX


def _slip(mf: MagicFormula, alpha):
    """The lateral slip the formulas take: alpha* = tan(alpha) (4.E3), or alpha itself for the
    car file's coefficient block (`MagicFormula.slip_tangent`)."""
    return ca.tan(alpha) if mf.slip_tangent else alpha


def _file_angles(mf: MagicFormula, alpha, gamma):
    """The slip and inclination angles in the property file's own convention."""
    return (-alpha, -gamma) if mf.iso_angles else (alpha, gamma)


def pure_longitudinal(mf: MagicFormula, fz, kappa, gamma):
    """Fx0(Fz, kappa, gamma), pure longitudinal slip (4.E9-4.E18)."""
    return _fx0(mf, fz, _load(mf, fz)[1], kappa, _file_angles(mf, 0.0, gamma)[1])


def _fx0(mf: MagicFormula, fz, dfz, kappa, gamma):
    """Fx0 in the file's angles; dfz, the load change of 4.E2, is built once per wheel."""
    kappa_x = kappa + (mf.pHx1 + mf.pHx2 * dfz) * mf.LHX if (mf.pHx1 or mf.pHx2) else kappa
    c_x = mf.pCx1 * mf.LCX
    d_x = _mu_x(mf, dfz, gamma) * fz
    k_x = _slip_stiffness(mf, fz, dfz)
    e_x = (mf.pEx1 + mf.pEx2 * dfz + mf.pEx3 * dfz * dfz) * mf.LEX
    if mf.pEx4:
        e_x = e_x * (1 - mf.pEx4 * _sign(kappa_x, SIGN_SHARE * d_x / k_x))
    fx = _formula(k_x / (c_x * d_x), c_x, d_x, _at_most_one(e_x), kappa_x)
    if mf.pVx1 or mf.pVx2:
        fx = fx + fz * (mf.pVx1 + mf.pVx2 * dfz) * mf.LVX * (_digressive(mf.LMUX) if mf.version == "61" else mf.LMUX)
    return fx


def mu_y(mf: MagicFormula, fz, gamma):
    """Peak lateral friction mu_y (4.E23)."""
    return _mu_y(mf, _load(mf, fz)[1], gamma)


def _mu_y(mf: MagicFormula, dfz, gamma):
    dpi = _pressure(mf)
    _, gy = _camber(mf, gamma)
    return (mf.pDy1 + mf.pDy2 * dfz) * (1 + mf.ppy3 * dpi + mf.ppy4 * dpi ** 2) * (1 - mf.pDy3 * gy * gy) * mf.LMUY


def cornering_stiffness(mf: MagicFormula, fz, gamma):
    """K_y,alpha = dFy0/dalpha* at alpha_y = 0 (4.E25; MF 5.2 has pKy4 = 2, pKy5 = 0), in the
    file's convention: negative for a file of ISO angles."""
    fz0, _ = _load(mf, fz)
    dpi = _pressure(mf)
    _, gy = _camber(mf, gamma)
    k = mf.pKy1 * fz0 * (1 + mf.ppy1 * dpi) * mf.LKY
    if mf.pKy3:
        k = k * (1 - mf.pKy3 * _smooth_abs(gy))
    denominator = (mf.pKy2 + mf.pKy5 * gy * gy if mf.pKy5 else mf.pKy2) * (1 + mf.ppy2 * dpi) * fz0
    return k * ca.sin(mf.pKy4 * ca.atan(fz / denominator))


def lateral_shifts(mf: MagicFormula, fz, gamma, k_y):
    """The horizontal and vertical shifts (S_Hy, S_Vy) of the lateral formula (4.E27-4.E29):
    MF 6.1 shifts the curve so that the camber thrust at zero slip is K_y,gamma0 gamma*; MF 5.2
    adds pVy3 Fz gamma at every slip and shifts by pHy3 gamma."""
    return _lateral_shifts(mf, fz, _load(mf, fz)[1], gamma, k_y)


def _lateral_shifts(mf: MagicFormula, fz, dfz, gamma, k_y):
    _, gy = _camber(mf, gamma)
    s_h = (mf.pHy1 + mf.pHy2 * dfz) * mf.LHY
    s_v = fz * (mf.pVy1 + mf.pVy2 * dfz) * mf.LVY
    if mf.version == "61":
        mu_scale = _digressive(mf.LMUY)
        s_v_gamma = fz * (mf.pVy3 + mf.pVy4 * dfz) * gy * mf.LKYC * mu_scale
        k_gamma = fz * (mf.pKy6 + mf.pKy7 * dfz) * (1 + mf.ppy5 * _pressure(mf)) * mf.LKYC
        return s_h + (k_gamma * gy - s_v_gamma) / k_y, s_v * mu_scale + s_v_gamma
    return s_h + mf.pHy3 * gy, (s_v + fz * (mf.pVy3 + mf.pVy4 * dfz) * gy) * mf.LMUY


def pure_lateral(mf: MagicFormula, fz, alpha, gamma):
    """Fy0(Fz, alpha, gamma), pure lateral slip (4.E19-4.E30)."""
    return _fy0(mf, fz, _load(mf, fz)[1], *_file_angles(mf, alpha, gamma))


def _fy0(mf: MagicFormula, fz, dfz, alpha, gamma):
    """Fy0 in the file's angles; dfz as in `_fx0`."""
    _, gy = _camber(mf, gamma)
    k_y = cornering_stiffness(mf, fz, gamma)
    s_h, s_v = _lateral_shifts(mf, fz, dfz, gamma, k_y)
    alpha_y = _slip(mf, alpha) + s_h
    c_y = mf.pCy1 * mf.LCY
    d_y = _mu_y(mf, dfz, gamma) * fz
    e_y = mf.pEy1 + mf.pEy2 * dfz
    if mf.version == "61" and mf.pEy5:
        e_y = e_y * (1 + mf.pEy5 * gy * gy)
    if mf.pEy3 or mf.pEy4:
        sign = _sign(alpha_y, SIGN_SHARE * d_y / k_y)
        e_y = e_y * (1 - (mf.pEy3 + mf.pEy4 * gy) * sign) if mf.version == "52" else \
            e_y - (mf.pEy1 + mf.pEy2 * dfz) * (mf.pEy3 + mf.pEy4 * gy) * sign
    return _formula(k_y / (c_y * d_y), c_y, d_y, _at_most_one(e_y * mf.LEY), alpha_y) + s_v


def _weight(b, c, e, x, shift):
    """A combined-slip weighting function G = cos(C atan(B x_s - E (B x_s - atan(B x_s)))) / G(S_H),
    x_s = x + S_H (4.E54, 4.E62)."""
    def g(z):
        bz = b * z
        return ca.cos(c * ca.atan(bz - e * (bz - ca.atan(bz))))
    if isinstance(shift, float) and shift == 0.0:
        return g(x)
    return g(x + shift) / g(shift)


def combined_weights(mf: MagicFormula, fz, kappa, alpha, gamma):
    """Weighting functions (G_xa, G_yk) of combined slip (4.E50-4.E63)."""
    return _weights(mf, _load(mf, fz)[1], kappa, *_file_angles(mf, alpha, gamma))


def _weights(mf: MagicFormula, dfz, kappa, alpha, gamma):
    _, gy = _camber(mf, gamma)
    tan_alpha = _slip(mf, alpha)
    b_xa = (mf.rBx1 + mf.rBx3 * gy * gy if mf.rBx3 else mf.rBx1) * ca.cos(ca.atan(mf.rBx2 * kappa)) * mf.LXAL
    e_xa = _at_most_one(mf.rEx1 + mf.rEx2 * dfz)
    g_xa = _weight(b_xa, mf.rCx1, e_xa, tan_alpha, float(mf.rHx1))
    b_yk = (mf.rBy1 + mf.rBy4 * gy * gy if mf.rBy4 else mf.rBy1) * ca.cos(ca.atan(mf.rBy2 * (tan_alpha - mf.rBy3))) \
        * mf.LYKA
    e_yk = _at_most_one(mf.rEy1 + mf.rEy2 * dfz)
    s_hyk = mf.rHy1 + mf.rHy2 * dfz if mf.rHy2 else float(mf.rHy1)
    g_yk = _weight(b_yk, mf.rCy1, e_yk, kappa, s_hyk)
    return g_xa, g_yk


def _kappa_induced_side_force(mf: MagicFormula, fz, dfz, kappa, alpha, gamma):
    """S_Vyk, the side force that longitudinal slip induces under camber or conicity (4.E66-4.E67)."""
    _, gy = _camber(mf, gamma)
    d_v = _mu_y(mf, dfz, gamma) * fz * (mf.rVy1 + mf.rVy2 * dfz + mf.rVy3 * gy) * ca.cos(ca.atan(mf.rVy4 * _slip(mf, alpha)))
    return d_v * ca.sin(mf.rVy5 * ca.atan(mf.rVy6 * kappa)) * mf.LVYKA


def magic_formula(mf: MagicFormula, fz, kappa, alpha, gamma):
    """Combined-slip tyre forces (Fx, Fy) in the wheel frame for a (positive) vertical load fz."""
    alpha, gamma = _file_angles(mf, alpha, gamma)
    _, dfz = _load(mf, fz)
    g_xa, g_yk = _weights(mf, dfz, kappa, alpha, gamma)
    fx = g_xa * _fx0(mf, fz, dfz, kappa, gamma)
    fy = g_yk * _fy0(mf, fz, dfz, alpha, gamma)
    if mf.rVy1 or mf.rVy2 or mf.rVy3:
        fy = fy + _kappa_induced_side_force(mf, fz, dfz, kappa, alpha, gamma)
    return fx, fy


def wheel_forces(mf: MagicFormula, fz, kappa, alpha, gamma, left: bool):
    """(Fx, Fy) of the tyre on a left or right wheel: coefficients fitted for the other side
    (`MagicFormula.side`) act mirrored, Fy(alpha, gamma) = -Fy_file(-alpha, -gamma), as a tyre
    turned round on its rim."""
    if mf.side == "symmetric" or (mf.side == "left") == left:
        return magic_formula(mf, fz, kappa, alpha, gamma)
    fx, fy = magic_formula(mf, fz, kappa, -alpha, -gamma)
    return fx, -fy


def slip_power(mf: MagicFormula, fz, gamma, left: bool, fx, fy, v_x, v_y):
    """The power (F - F_0) . v of the slip-dependent part of the tyre force (fx, fy) against the
    slip velocity (v_x, v_y) of the wheel's material point at the contact, F_0 the force at zero
    slip (`wheel_forces` at kappa = alpha = 0: the camber thrust and the shifts S_Hx, S_Hy, S_Vy,
    Pacejka 3rd ed. sec. 4.3.2). F . v itself turns positive where the slip is smaller than what
    these shifts offset the curves by, and opposite to them; the slip-dependent part opposes the
    slip."""
    fx0, fy0 = wheel_forces(mf, fz, 0.0, 0.0, gamma, left)
    return (fx - fx0) * v_x + (fy - fy0) * v_y


def peak_friction(mf: MagicFormula, fz) -> tuple:
    """Peak friction coefficients (mu_x, mu_y) at zero camber for load fz (the D/Fz of 4.E13, 4.E23)."""
    return abs(mu_x(mf, fz, 0.0)), abs(mu_y(mf, fz, 0.0))


def peak_slip_ratio(mf: MagicFormula, load_range: tuple[float, float] = (0.25, 3.0)) -> float:
    """The largest slip ratio at which the pure longitudinal force peaks, over loads from
    load_range[0] to load_range[1] times Fz0: beyond it the wheel's spin is unstable (dFx/dkappa < 0)."""
    kappa = np.linspace(1e-3, 1.0, 2000)
    peaks = []
    for share in np.linspace(*load_range, 12):
        fx = np.asarray(pure_longitudinal(mf, share * mf.Fz0 * np.ones_like(kappa), kappa, 0.0)).ravel()
        peaks.append(kappa[int(np.argmax(fx))])
    return float(max(peaks))
