"""Initial trajectories for the NLP: from the quasi-steady guess, or resampled from a solution.

Both work by interpolation in arc length: node k sits at s_k and collocation point j of interval k
at about s_k + tau_j (s_{k+1} - s_k). Used for the cold start, for mesh continuation (coarse mesh
solved first, fine mesh warm-started) and for `--warm-start FILE.h5`.
"""
from __future__ import annotations

import numpy as np

from mltp.ocp.collocation import Collocation
from mltp.ocp.guess import speed_profile
from mltp.ocp.transcription import Trajectory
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
