"""Initial trajectories for the NLP: from the quasi-steady guess, or resampled from a solution, and
a solution's multipliers resampled onto another mesh.

All work by interpolation in arc length: node k sits at s_k and collocation point j of interval k
at about s_k + tau_j (s_{k+1} - s_k). Used for the cold start, for mesh continuation (coarse mesh
solved first, fine mesh warm-started) and for `--warm-start FILE.h5`.
"""
from __future__ import annotations

import numpy as np

from mltp.ocp.collocation import Collocation
from mltp.ocp.guess import speed_profile
from mltp.ocp.transcription import Trajectory, Transcription
from mltp.track.frames import TrackFrames
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.params import CarParams


def collocation_arc_lengths(s: np.ndarray, col: Collocation) -> np.ndarray:
    """(N, d) arc length of each collocation point."""
    return s[:-1, None] + col.tau[None, 1:] * np.diff(s)[:, None]


def _interp_columns(s_new: np.ndarray, s_old: np.ndarray, values: np.ndarray) -> np.ndarray:
    if values.shape[1] == 0:  # a model without algebraic variables
        return np.zeros((len(s_new), 0))
    order = np.argsort(s_old, kind="stable")
    s_sorted, v_sorted = s_old[order], values[order]
    return np.column_stack([np.interp(s_new, s_sorted, v_sorted[:, i]) for i in range(values.shape[1])])


def cold_trajectory(model: VehicleModel, car: CarParams, frames: TrackFrames, col: Collocation,
                    v_start: float | None) -> Trajectory:
    """The quasi-steady speed profile along the centre line, mapped to every decision variable."""
    v, ax = speed_profile(car, frames, v_start)
    kappa = frames.omega[:, 2]
    x, z, u = model.initial_guess(frames, v, kappa, ax)
    s = frames.s
    sc = collocation_arc_lengths(s, col)
    N, d = len(s) - 1, col.degree
    xc = _interp_columns(sc.ravel(), s, x).reshape(N, d, -1)
    zc = _interp_columns(sc.ravel(), s, z).reshape(N, d, -1)
    mid = 0.5 * (s[:-1] + s[1:])
    u_int = _interp_columns(mid, s, u)
    v_mid = np.interp(mid, s, v)
    h = np.diff(s) / v_mid
    return Trajectory(x=x, xc=xc, zc=zc, zn=z, u=u_int, h=h)


def resample(traj: Trajectory, s_old: np.ndarray, col_old: Collocation, s_new: np.ndarray,
             col_new: Collocation) -> Trajectory:
    """Interpolate a solved trajectory from mesh s_old onto mesh s_new (same model), piecewise
    linearly in s through the nodes and collocation points.

    Evaluating each old interval's collocation polynomial instead (eq. 29) was measured twice on the
    multibody's 2 m -> 1 m step on Mount Panorama: the start's largest residual fell only from 5.9e2
    to 4.6e2 (the 2 m solution does not resolve the wheel-hop dynamics the 1 m mesh sees), and
    IPOPT took 38 iterations instead of 39, so the linear rule stays."""
    sc_old = collocation_arc_lengths(s_old, col_old).ravel()
    sc_new = collocation_arc_lengths(s_new, col_new)
    N, d = len(s_new) - 1, col_new.degree
    s_all = np.concatenate([s_old, sc_old])
    nx, nz = traj.x.shape[1], traj.zn.shape[1]
    x_all = np.vstack([traj.x, traj.xc.reshape(len(sc_old), nx)])
    z_all = np.vstack([traj.zn, traj.zc.reshape(len(sc_old), nz)])
    mid_old, mid_new = 0.5 * (s_old[:-1] + s_old[1:]), 0.5 * (s_new[:-1] + s_new[1:])
    dt_ds = traj.h / np.diff(s_old)
    return Trajectory(
        x=_interp_columns(s_new, s_all, x_all),
        xc=_interp_columns(sc_new.ravel(), s_all, x_all).reshape(N, d, nx),
        zc=_interp_columns(sc_new.ravel(), s_all, z_all).reshape(N, d, nz),
        zn=_interp_columns(s_new, s_all, z_all),
        u=_interp_columns(mid_new, mid_old, traj.u),
        h=np.interp(mid_new, mid_old, dt_ds) * np.diff(s_new),
    )


def _per_point(s_new: np.ndarray, s_old: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(N_old, d, m) values at the collocation points s_old (N_old, d) onto s_new (N_new, d), each
    point index j from the old mesh's points j (their quadrature weights b_j differ)."""
    out = np.zeros((s_new.shape[0],) + values.shape[1:])
    for j in range(values.shape[1]):
        out[:, j, :] = _interp_columns(s_new[:, j], s_old[:, j], values[:, j, :])
    return out


def resample_multipliers(tr_old: Transcription, lam_w: np.ndarray, lam_g: np.ndarray,
                         tr_new: Transcription) -> tuple[np.ndarray, np.ndarray]:
    """The multipliers of a solution on `tr_old` carried to `tr_new` (the same model and scheme,
    another mesh), for IPOPT's dual warm start: interpolated in arc length like `resample` (point by
    point index at the collocation points, nodes from nodes), then scaled by rho = h_new / h_old, the
    ratio of the transcriptions' `h_scale` (the mean node spacing).

    Why rho: the Lagrangian of the collocation equations (p'(tau_j) - h f_j) / (S h_scale) is a
    quadrature of the costate's integral, so their multipliers tend to b_j * costate * S h_scale
    (b_j the Radau/Legendre weight, the same on both meshes); a DAE row, a path constraint or a
    bound at a point stands for about one interval's share of its multiplier density, hence h.
    Left unscaled: the periodicity rows and the bounds of pinned variables (the start state), whose
    multipliers are the costate itself. Measured on Mount Panorama's multibody, 2 m -> 1 m: a least-
    squares factor between the 1 m optimum's collocation multipliers and these of 0.91-1.08 per
    state, with relative errors of 1-46 % (the wheels' states the largest)."""
    nx, nz, nu, No, d, dc = tr_old._dims()
    Nn = tr_new.N
    so, sn = tr_old.frames.s, tr_new.frames.s
    pts_old, pts_new = collocation_arc_lengths(so, tr_old.colloc), collocation_arc_lengths(sn, tr_new.colloc)
    mid_old, mid_new = 0.5 * (so[:-1] + so[1:]), 0.5 * (sn[:-1] + sn[1:])
    sl = tr_old.slices

    def block(v, name, shape):
        return np.asarray(v[sl[name]]).reshape(shape)
    lw = np.concatenate([
        _interp_columns(sn, so, block(lam_w, "x", (No + 1, nx))).ravel(),
        _per_point(pts_new[:, :dc], pts_old[:, :dc], block(lam_w, "xc", (No, dc, nx))).ravel(),
        _per_point(pts_new, pts_old, block(lam_w, "zc", (No, d, nz))).ravel(),
        _interp_columns(sn, so, block(lam_w, "zn", (No + 1, nz))).ravel(),
        _interp_columns(mid_new, mid_old, block(lam_w, "u", (No, nu))).ravel(),
        np.interp(mid_new, mid_old, np.asarray(lam_w[sl["h"]])),
    ])
    rho = tr_new.h_scale / tr_old.h_scale
    lw[tr_new.lbw != tr_new.ubw] *= rho

    n_int, n_nd, n_periodic = tr_old.row_counts()
    rows = np.asarray(lam_g[:n_int * No]).reshape(No, n_int)
    n_pt = d * (nx + nz)
    parts = [_per_point(pts_new, pts_old, rows[:, :n_pt].reshape(No, d, nx + nz)).reshape(Nn, n_pt)]
    if n_int > n_pt:  # Legendre's continuity rows, at the interval's end
        parts.append(_interp_columns(sn[1:], so[1:], rows[:, n_pt:]))
    lg_int = np.hstack(parts).ravel()
    lg_node = _interp_columns(sn, so, np.asarray(lam_g[n_int * No:n_int * No + n_nd * (No + 1)]).reshape(No + 1, n_nd))
    periodic = np.asarray(lam_g[len(lam_g) - n_periodic:]) if n_periodic else np.zeros(0)
    return lw, np.concatenate([rho * lg_int, rho * lg_node.ravel(), periodic])
