"""Settings of one optimal-control solve, as plain frozen dataclasses (built from the run config)."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class MeshSettings:
    """Track-frame mesh and collocation (paper sec. 4.1)."""

    nodes: int | None = 200  # number of intervals N (nodes 0..N); exclusive with spacing
    spacing: float | None = None  # mean node spacing [m]
    placement: str = "uniform"  # "uniform" or "curvature" (denser where |curvature| is high)
    curvature_weight: float = 0.5  # 0 = uniform; larger packs more nodes into corners
    degree: int = 3  # collocation polynomial degree d
    scheme: str = "radau"  # "radau" (L-stable) or "legendre"
    road: str = "interpolated"  # "interval_frame" (the paper) or "interpolated" across the interval


@dataclass(frozen=True)
class StartSettings:
    """Initial conditions of an open sector; ignored on closed laps (periodic)."""

    speed: float = 15.0  # forward speed at node 0 [m/s]
    n: float | None = None  # lateral offset at node 0 [m]; None = free


@dataclass(frozen=True)
class ObjectiveSettings:
    """Cost = sum h_k + control-rate penalties (paper eq. 30, with the lap time, not h_k^2).

    The penalties also condition the NLP. The multibody on Mount Panorama at 4 m, from the mapped 1 m
    double-track, with weights of 1e-3: within 0.005 % of its final sector time after about 85
    iterations, then IPOPT cycled (full steps, the suspension rows of two intervals violated by 1.6)
    until it converged after 447. With 1e-2: 44 iterations, the sector time 0.008 % longer (46.4392
    against 46.4354 s); with 1e-1: 25, +0.04 %. (MUMPS at its default ordering in these runs.)
    """

    steer_rate_weight: float = 1e-2  # on ((delta_k - delta_{k-1}) / delta_scale)^2
    torque_rate_weight: float = 1e-2  # on ((T_k - T_{k-1}) / T_scale)^2


@dataclass(frozen=True)
class SolverSettings:
    """IPOPT options exposed to users."""

    linear_solver: str = "mumps"  # "mumps" or "spral"
    max_iter: int = 3000
    tol: float = 1e-6
    acceptable_tol: float = 1e-4
    max_wall_time: float = 3600.0  # [s]
    threads: int = 2  # threads for the mapped function evaluations (IPOPT itself is serial)
    compile: bool = True  # compile the block derivatives with the C compiler (cached on disk)
    continuation: bool = True  # solve a coarse mesh first and warm-start the fine one (see pipeline)
    multibody_coarse_spacing: float | None = 2.5  # [m] the multibody's mesh ladder starts this coarse; None: off
    project_start: bool = False  # project a mapped or resampled start's vertical subsystem (`mltp.ocp.projection`)
    extra_options: dict = field(default_factory=dict)  # passed to IPOPT as given ("ipopt." prefix added)


@dataclass(frozen=True)
class RunSettings:
    model: str = "dt"
    mesh: MeshSettings = field(default_factory=MeshSettings)
    start: StartSettings = field(default_factory=StartSettings)
    objective: ObjectiveSettings = field(default_factory=ObjectiveSettings)
    solver: SolverSettings = field(default_factory=SolverSettings)
