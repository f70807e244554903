"""The one vehicle-model interface both models implement, so the transcription never branches.

Signals exchanged with the transcription (all casadi Functions, SX inside):
- `frame` (13): a node frame {S_k}: s_k [m], origin o_k (3) [m], R_gs column-major (9).
- `road` (ROAD_SIZE): the ribbon data at a point, (omega_x, omega_y, omega_z) [rad/m] = angular velocity of
  {S} per metre in {S}, (g_x, g_y, g_z) [m/s^2] = gravity expressed in {S}
  (see `mltp.track.frames`), then the 13 entries of the local road frame (its xy-plane is the road
  plane of the point), then the road patch (`mltp.track.surface`: the ribbon surface around the
  point, which the multibody's tyres contact; PATCH_SIZE entries). Between nodes the transcription
  interpolates the frame entries linearly (`mltp.ocp.transcription.collocation_roads`).
- `p`: setup parameters (`param_names`), NLP parameters so that sweeps rebuild nothing.

Functions (names are what `casadi.Function.name()` returns):
- `dynamics(x, z, u, road, p) -> (xdot, alg)`: state derivative and algebraic residual (nz, in
  the units of `alg_scale`), the DAE of one collocation point.
- `path(x, z, u, road, p) -> g`: path constraints at a node, already scaled, bounded by
  `path_lb <= g <= path_ub`.
- `track_position(x, frame) -> (ds, n)`: position of the chassis CoM in {S_k}: ds along x_s (zero at
  the node: the CoM lies in the yz-plane of S_k) and the lateral offset n along y_s.
- `reference(frame) -> x_ref`: the offset of the scaled state, x = x_ref + x_scale * x_scaled.
- `outputs(x, z, u, road, p) -> (speed, vx, vy, yaw_rate, Fz, extra)`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from mltp.track.surface import PATCH_SIZE

FRAME_SIZE = 13
ROAD_SIZE = 6 + FRAME_SIZE + PATCH_SIZE


def frame_vector(s: float, origin: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Pack a node frame into the 13-vector `frame` (s, o, R column-major)."""
    return np.concatenate([[s], origin, rotation.reshape(3, 3).T.ravel()])


def unpack_frame(frame):
    """Inverse of `frame_vector` on symbols: (s, o (3x1), R (3x3))."""
    return frame[0], frame[1:4], ca.reshape(frame[4:13], 3, 3)


@dataclass(frozen=True)
class VehicleModel:
    name: str
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    state_scale: np.ndarray
    state_lb: np.ndarray
    state_ub: np.ndarray
    control_names: tuple[str, ...]
    control_units: tuple[str, ...]
    control_scale: np.ndarray
    control_lb: np.ndarray
    control_ub: np.ndarray
    alg_names: tuple[str, ...]
    alg_scale: np.ndarray
    param_names: tuple[str, ...]
    param_values: np.ndarray
    dynamics: ca.Function
    path: ca.Function
    path_lb: np.ndarray
    path_ub: np.ndarray
    track_position: ca.Function
    reference: ca.Function
    outputs: ca.Function
    output_extra_names: tuple[str, ...]
    output_extra_units: tuple[str, ...]
    periodic: np.ndarray  # bool mask of the states whose offsets from the reference repeat on a closed lap
    start_state: Callable = field(repr=False)  # (v0, x_ref0) -> {state index: value} fixed at node 0 of open sectors
    initial_guess: Callable = field(repr=False)  # (frames, v, kappa, ax, n=None) -> (X, Z, U) physical
    angle_states: tuple[int, ...] = ()  # states whose reference is an angle, unwrapped along the mesh
    lateral_periodic: bool = False  # closed laps: add n_N = n_0 (a model whose n is not a state)
    row_scale: np.ndarray | None = None  # (nx) each state's collocation rows are divided by this (None: 1)
    contact_reach: float = 0.0  # [m] how far from the reference point its tyres touch the road (0: none)
    vertical_states: tuple[int, ...] = ()  # the stiff vertical subsystem a mapped start is projected onto
    # (heave, pitch, roll, their rates, suspension travels and rates: `mltp.ocp.projection`)

    @property
    def collocation_row_scale(self) -> np.ndarray:
        return np.ones(self.nx) if self.row_scale is None else np.asarray(self.row_scale, dtype=float)

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.control_names)

    @property
    def nz(self) -> int:
        return len(self.alg_names)

    @property
    def n_path(self) -> int:
        return len(self.path_lb)
