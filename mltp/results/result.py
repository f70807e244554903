"""Result of a solve, as data (no I/O here; see `mltp.results.h5io`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mltp.track.frames import TrackFrames


@dataclass
class Channel:
    """One named array with its unit, written as a dataset `/<model>/<path>`."""

    data: np.ndarray
    units: str
    names: tuple[str, ...] = ()  # column names, for matrices
    column_units: tuple[str, ...] = ()


@dataclass
class ModelResult:
    """The solution of one model (DESIGN.md sec. 1.2, group `/dt` or `/aba`)."""

    model: str  # "dt" or "aba"
    status: str  # "converged" or IPOPT's return status
    lap_time: float  # [s]
    iterations: int
    solve_wall_s: float
    n_variables: int
    n_constraints: int
    nodes: int  # number of nodes N+1
    linear_solver: str
    warm_started_from: str  # "" or the source
    channels: dict[str, Channel] = field(default_factory=dict)  # path under the group -> data
    sensitivities: dict[str, float] = field(default_factory=dict)  # d(lap time)/dp [s per unit]
    attrs: dict = field(default_factory=dict)  # further group attributes (solver statistics)

    @property
    def converged(self) -> bool:
        return self.status == "converged"


@dataclass
class SolveResult:
    config_yaml: str  # fully resolved run config with car and track, as YAML text
    config_sha256: str
    track: TrackFrames
    models: dict[str, ModelResult] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return all(m.converged for m in self.models.values())
