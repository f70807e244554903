"""Lap-time sensitivities to setup parameters, and a setup parameter made a decision variable.

Sensitivities (envelope theorem). At a converged KKT point w*(p) of min f(w, p) s.t. g(w, p) in
[lbg, ubg], the optimal cost J*(p) = f(w*(p), p) has dJ*/dp = d/dp [f + lam_g^T g] evaluated at the
solution (the Lagrangian's explicit p-derivative; the active set is assumed not to change).
casadi's nlpsol returns lam_p = -dL/dp (checked: min x^2 + p x s.t. x >= p gives J* = 2 p^2 and
lam_p = -4 at p = 1), so dJ*/dp = -lam_p, available after every solve with no extra solve.
J is the sector time plus the small control-rate penalties (which do not depend on p explicitly),
so this is d(objective)/dp; it matches finite differences of re-solved sector times to within the
penalty's own change (tests/test_sensitivity.py measures both).

Setup optimisation. `ParameterNlp` extends an NLP with one scaled variable v in [0, 1] that feeds
parameter i as value = lo + (hi - lo) v. Its exact first and second derivatives are the
transcription's block-assembled ones for w, plus the p_i column of jac_g and the p_i row of the
Lagrangian Hessian from casadi's AD (one direction, forward over reverse).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from mltp.ocp.derivatives import constraint_jacobian, lagrangian_hessian
from mltp.ocp.transcription import Transcription
from mltp.vehicle.params import SETUP_PARAMETERS


def parameter_index(key: str, param_names: tuple[str, ...]) -> int:
    """Position in p of the setup parameter named by its config path, e.g. car.brakes.balance."""
    return param_names.index(SETUP_PARAMETERS[key])


def envelope_sensitivities(lam_p: np.ndarray, keys, param_names: tuple[str, ...]) -> dict[str, float]:
    """d(objective)/dp for each config key in `keys`, from casadi's lam_p at the solution."""
    return {key: float(-lam_p[parameter_index(key, param_names)]) for key in keys}


@dataclass
class ParameterNlp:
    """The transcription's NLP with parameter `index` turned into the last decision variable."""

    tr: Transcription
    key: str
    index: int
    lo: float
    hi: float
    nlp: dict
    lbw: np.ndarray
    ubw: np.ndarray
    jac_g: ca.Function
    hess_lag: ca.Function

    @property
    def lbg(self) -> np.ndarray:
        return self.tr.lbg

    @property
    def ubg(self) -> np.ndarray:
        return self.tr.ubg

    def value(self, v: float) -> float:
        return self.lo + (self.hi - self.lo) * v

    def scaled(self, value: float) -> float:
        return float(np.clip((value - self.lo) / (self.hi - self.lo), 0.0, 1.0))

    def pack(self, w: np.ndarray, value: float) -> np.ndarray:
        return np.concatenate([w, [self.scaled(value)]])

    def split(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """Extended vector -> (the transcription's w, the parameter's physical value)."""
        return x[:-1], self.value(float(x[-1]))

    def sensitivities(self, x: np.ndarray, lam_x: np.ndarray, lam_p: np.ndarray, keys) -> dict[str, float]:
        """d(objective)/dp at the solution: the optimised parameter's from its bound multiplier (0 at
        an interior optimum), the others' from lam_p."""
        names = self.tr.model.param_names
        out = {k: float(-lam_p[parameter_index(k, names)]) for k in keys if k != self.key}
        if self.key in keys:
            out[self.key] = float(-lam_x[-1] / (self.hi - self.lo))
        return out


def parameter_nlp(tr: Transcription, key: str, lo: float, hi: float, threads: int = 1,
                  compiled: bool = False) -> ParameterNlp:
    """Extend `tr`'s NLP with the setup parameter `key` as a decision variable in [lo, hi]."""
    if not hi > lo:
        raise ValueError(f"optimisation bounds of {key}: expected lo < hi, got {lo}, {hi}")
    index = parameter_index(key, tr.model.param_names)
    w, p = tr.nlp["x"], tr.nlp["p"]
    n = w.numel()
    base = ca.Function("nlp", [w, p], [tr.nlp["f"], tr.nlp["g"]])
    jac_w = constraint_jacobian(tr, threads, compiled)
    hess_w = lagrangian_hessian(tr, threads, compiled)

    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", tr.n_constraints)
    lagrangian = lam_f * tr.nlp["f"] + ca.dot(lam_g, tr.nlp["g"])
    dg_dpi = ca.jacobian(tr.nlp["g"], p)[:, index]
    grad_w = ca.gradient(lagrangian, w)
    d2_w_pi = ca.jacobian(grad_w, p)[:, index]
    d2_pi = ca.jacobian(ca.jacobian(lagrangian, p)[:, index], p)[:, index]
    cross = ca.Function("cross", [w, p, lam_f, lam_g], [d2_w_pi, d2_pi])
    col_i = ca.Function("dg_dpi", [w, p], [dg_dpi])

    xe = ca.MX.sym("x", n + 1)
    pe = ca.MX.sym("p", p.numel())
    scale = hi - lo
    w_e = xe[:n]
    p_eff = ca.vertcat(pe[:index], lo + scale * xe[n], pe[index + 1:])
    f_e, g_e = base(w_e, p_eff)
    nlp = {"x": xe, "p": pe, "f": f_e, "g": g_e}

    _, J = jac_w(w_e, p_eff)
    jac_g = ca.Function("nlp_jac_g", [xe, pe], [g_e, ca.horzcat(J, scale * col_i(w_e, p_eff))],
                        ["x", "p"], ["g", "jac_g_x"])
    lf, lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", tr.n_constraints)
    H = hess_w(w_e, p_eff, lf, lg)
    h_wv, h_vv = cross(w_e, p_eff, lf, lg)
    H_e = ca.blockcat([[H, scale * h_wv], [ca.MX(1, n), scale**2 * h_vv]])
    hess_lag = ca.Function("nlp_hess_l", [xe, pe, lf, lg], [H_e], ["x", "p", "lam_f", "lam_g"],
                           ["triu_hess_gamma_x_x"])
    return ParameterNlp(tr, key, index, lo, hi, nlp, np.append(tr.lbw, 0.0), np.append(tr.ubw, 1.0),
                        jac_g, hess_lag)
