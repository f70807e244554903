"""Double-track solution -> initial trajectory of the multibody (ABA) model on the same mesh.

Node by node (DESIGN.md sec. 4): the ABA's own centre-line guess at the double-track's forward
speed supplies the static chassis height, pitch and roll over the road and the static suspension
travel (with the downforce of that speed, `multibody_model.build`); the chassis is then placed at
the double-track's (n, xi) on the road frame with its twist from (vx, vy, r)
(`multibody_model.place_chassis`), the wheel speeds are the double-track's, and the suspension
rates are zero. Collocation states are interpolated linearly in arc length between the nodes (for
Radau the last collocation point is the next node itself); controls and interval durations are
copied. The ABA has no algebraic variables.
"""
from __future__ import annotations

import numpy as np

from mltp.ocp.collocation import Collocation
from mltp.ocp.transcription import Trajectory
from mltp.track.frames import TrackFrames
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.multibody_model import I_OMEGA, I_PITCH, I_ROLL, I_Z, place_chassis
from mltp.vehicle.params import CarParams


def dt_to_aba(dt_traj: Trajectory, frames: TrackFrames, dt_model: VehicleModel, aba_model: VehicleModel,
              car: CarParams, colloc: Collocation) -> Trajectory:
    """The ABA trajectory (physical values) of a double-track trajectory on the same mesh."""
    if dt_model.name != "dt" or aba_model.name != "aba":
        raise ValueError(f"dt_to_aba maps a 'dt' trajectory to the 'aba' model, got {dt_model.name!r}, "
                         f"{aba_model.name!r}")
    idx = {name: i for i, name in enumerate(dt_model.state_names)}
    xd = dt_traj.x
    n, xi, vx, vy, r = (xd[:, idx[k]] for k in ("n", "xi", "vx", "vy", "r"))
    omega = xd[:, [idx[k] for k in ("omega_fl", "omega_fr", "omega_rl", "omega_rr")]]
    m = len(frames.s)
    kappa = frames.omega[:, 2]
    x_static, _, _ = aba_model.initial_guess(frames, vx, kappa, np.zeros(m))
    x = np.zeros((m, aba_model.nx))
    for k in range(m):
        R, o = frames.rotation[k], frames.origin[k]
        rel = R.T @ (x_static[k, 0:3] - o)
        R_rel = R.T @ _rot_zyx(x_static[k, 3:6])  # static pitch and roll over the road
        static = np.zeros(aba_model.nx)
        static[2] = rel[2]
        static[I_PITCH] = -np.arcsin(np.clip(R_rel[2, 0], -1.0, 1.0))
        static[I_ROLL] = np.arctan2(R_rel[2, 1], R_rel[2, 2])
        x[k, :12] = place_chassis(R, o, frames.euler_zyx[k, 0], frames.omega[k], n[k], xi[k], vx[k], vy[k],
                                  r[k], static)
    x[:, I_Z:I_Z + 4] = x_static[:, I_Z:I_Z + 4]
    x[:, I_OMEGA:I_OMEGA + 4] = omega
    s = frames.s
    N, d = m - 1, colloc.degree
    sc = (s[:-1, None] + colloc.tau[None, 1:] * np.diff(s)[:, None]).ravel()
    xc = np.column_stack([np.interp(sc, s, x[:, i]) for i in range(aba_model.nx)]).reshape(N, d, -1)
    return Trajectory(x=x, xc=xc, zc=np.zeros((N, d, 0)), zn=np.zeros((m, 0)), u=dt_traj.u.copy(),
                      h=dt_traj.h.copy())


def _rot_zyx(phi: np.ndarray) -> np.ndarray:
    cy, sy, cp, sp, cr, sr = (f(a) for a in phi for f in (np.cos, np.sin))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])
