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


def corridor_middle(frames: TrackFrames, half_width: float) -> np.ndarray:
    """The lateral offset nearest the centre line at which the car's centre clears both edges by its
    half-width (the middle of the corridor where the corridor is narrower than the car)."""
    lo, hi = -frames.width_right + half_width, frames.width_left - half_width
    return np.where(lo <= hi, np.clip(0.0, lo, hi), 0.5 * (lo + hi))


def cold_trajectory(model: VehicleModel, car: CarParams, frames: TrackFrames, col: Collocation,
                    v_start: float | None) -> Trajectory:
    """The quasi-steady speed profile along the middle of the car's corridor (the centre line where
    it lies inside), mapped to every decision variable."""
    v, ax = speed_profile(car, frames, v_start)
    kappa = frames.omega[:, 2]
    n = corridor_middle(frames, car.half_width)
    x, z, u = model.initial_guess(frames, v, kappa / (1.0 - n * kappa), ax, n=n)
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

    Linear rather than through each old interval's collocation polynomial (eq. 29): a coarser
    solution does not resolve the wheel-hop dynamics the finer mesh sees, so the polynomials give
    no better start (see docs/performance.md)."""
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
    point index at the collocation points, nodes from nodes), then scaled.

    The collocation rows (p'(tau_j) - h f_j) / (S h_scale) are a quadrature of the costate's
    integral, so their multipliers tend to b_j * costate * S h_scale (b_j the Radau/Legendre weight,
    the same on both meshes): scaled by the ratio of the transcriptions' `h_scale`. A DAE row, a path
    constraint or a bound at a point stands for its interval's (or node's) share of a multiplier
    density: scaled by the ratio of the local spacings. Left unscaled: Legendre's continuity rows,
    the periodicity rows and the bounds of pinned variables (the start state), whose multipliers
    are the costate itself. The scaling was checked against a finer mesh's optimum
    (see docs/performance.md)."""
    nx, nz, nu, No, d, dc = tr_old._dims()
    Nn = tr_new.N
    so, sn = tr_old.frames.s, tr_new.frames.s
    pts_old, pts_new = collocation_arc_lengths(so, tr_old.colloc), collocation_arc_lengths(sn, tr_new.colloc)
    mid_old, mid_new = 0.5 * (so[:-1] + so[1:]), 0.5 * (sn[:-1] + sn[1:])
    sl = tr_old.slices
    # densities: node values per metre of node spacing, interval values per metre of interval
    dn_old, dn_new = _node_spacing(so), _node_spacing(sn)
    di_old, di_new = np.diff(so), np.diff(sn)

    def block(v, name, shape, per=None):
        values = np.asarray(v[sl[name]]).reshape(shape)
        return values if per is None else values / per.reshape((-1,) + (1,) * (values.ndim - 1))
    lw = np.concatenate([
        (_interp_nodes(sn, so, block(lam_w, "x", (No + 1, nx), dn_old)) * dn_new[:, None]).ravel(),
        (_per_point(pts_new[:, :dc], pts_old[:, :dc], block(lam_w, "xc", (No, dc, nx), di_old))
         * di_new[:, None, None]).ravel(),
        (_per_point(pts_new, pts_old, block(lam_w, "zc", (No, d, nz), di_old)) * di_new[:, None, None]).ravel(),
        (_interp_nodes(sn, so, block(lam_w, "zn", (No + 1, nz), dn_old)) * dn_new[:, None]).ravel(),
        (_interp_columns(mid_new, mid_old, block(lam_w, "u", (No, nu), di_old)) * di_new[:, None]).ravel(),
        np.interp(mid_new, mid_old, np.asarray(lam_w[sl["h"]]) / di_old) * di_new,
    ])
    x_new = tr_new.slices["x"]  # pinned (the start state): the costate, interpolated as it is
    pinned = tr_new.lbw[x_new] == tr_new.ubw[x_new]
    lw_x = lw[x_new]  # a view into lw
    lw_x[pinned] = _interp_nodes(sn, so, block(lam_w, "x", (No + 1, nx))).ravel()[pinned]

    n_int, n_nd, n_periodic = tr_old.row_counts()
    rows = np.asarray(lam_g[:n_int * No]).reshape(No, n_int)
    n_pt = d * (nx + nz)
    at_points = rows[:, :n_pt].reshape(No, d, nx + nz)
    points = np.concatenate([
        tr_new.h_scale / tr_old.h_scale * _per_point(pts_new, pts_old, at_points[:, :, :nx]),  # collocation
        _per_point(pts_new, pts_old, at_points[:, :, nx:] / di_old[:, None, None]) * di_new[:, None, None],  # DAE
    ], axis=2)
    parts = [points.reshape(Nn, n_pt)]
    if n_int > n_pt:  # Legendre's continuity rows, at the interval's end: the costate
        parts.append(_interp_columns(sn[1:], so[1:], rows[:, n_pt:]))
    lg_node = _interp_nodes(sn, so, np.asarray(lam_g[n_int * No:n_int * No + n_nd * (No + 1)]).reshape(No + 1, n_nd)
                              / dn_old[:, None]) * dn_new[:, None]
    periodic = np.asarray(lam_g[len(lam_g) - n_periodic:]) if n_periodic else np.zeros(0)
    return lw, np.concatenate([np.hstack(parts).ravel(), lg_node.ravel(), periodic])


def _interp_nodes(s_new: np.ndarray, s_old: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Node values onto new nodes: the end nodes from the end nodes (a boundary's multipliers are
    its own, not a density's share), the others from the old interior nodes."""
    out = _interp_columns(s_new, s_old[1:-1], values[1:-1])
    out[0], out[-1] = values[0], values[-1]
    return out


def _node_spacing(s: np.ndarray) -> np.ndarray:
    """The arc length each node stands for: half of each adjacent interval."""
    ds = np.diff(s)
    return 0.5 * (np.concatenate([[0.0], ds]) + np.concatenate([ds, [0.0]]))
