"""Track frames {S_k} at the mesh nodes: what the transcription consumes from the ribbon.

Conventions (DESIGN.md sec. 3): {S} has its origin on the centre line, x_s tangent (direction of
travel), y_s to the left on the ribbon surface, z_s normal to the ribbon (up). Its orientation in
{G} is R_gs = Rz(yaw) Ry(pitch) Rx(roll) (Euler ZYX). A climb has negative pitch; positive roll
(banking) raises the left edge. `omega` is the angular velocity of {S} per unit arc length,
in {S} coordinates: dR_gs/ds = R_gs hat(omega); omega_z is the geodesic curvature of the centre
line, omega_y its normal curvature (positive on a crest), omega_x the banking rate (torsion).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class TrackFrames:
    name: str
    closed: bool
    length: float  # arc length of the whole ribbon (lap or sector) [m]
    s: np.ndarray  # (N+1,) arc length of each node [m], strictly increasing
    origin: np.ndarray  # (N+1, 3) origin of S_k in {G} [m]
    rotation: np.ndarray  # (N+1, 3, 3) R_gs of S_k
    euler_zyx: np.ndarray  # (N+1, 3) yaw, pitch, roll of S_k [rad] (yaw unwrapped)
    omega: np.ndarray  # (N+1, 3) angular velocity of {S} per metre, in {S} [rad/m]
    width_left: np.ndarray  # (N+1,) distance from the centre line to the left edge [m]
    width_right: np.ndarray  # (N+1,) distance to the right edge [m]
    #: s -> (c(s), y_s(s)) of the road surface anywhere (`Ribbon.surface_points`); None for frames
    #: made by hand, which are planar: their road is each frame's plane
    surface: Callable | None = field(default=None, compare=False, repr=False)

    @property
    def n_intervals(self) -> int:
        return len(self.s) - 1

    def gravity_in_frame(self, g: float = 9.81) -> np.ndarray:
        """(N+1, 3) gravity vector (0, 0, -g) of {G} expressed in each S_k."""
        return -g * self.rotation[:, 2, :]
