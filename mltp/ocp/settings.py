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

    The penalty is per interval, as in the paper, so on a finer mesh the same weight holds a smooth
    control less (its sum tends to w ds * integral of (dU/ds)^2 over s, ds the node spacing) while it
    still damps a sawtooth as much. On the hill-climb at 1 m the double-track (its 4 m mesh, then
    the 1 m one) took 40 + 132 iterations, 97 s, with 1e-2; 32 + 33, 28.5 s, with 2e-2 (sector time
    50.2258 against 50.2055 s); 30 + 29 with 4e-2. The 2e-2 solution then took 72 more iterations to
    reach the 1e-2 optimum, so a weight homotopy does not pay. The
    multibody's 1 m mesh from the same (1e-2) 2 m solution took 67 iterations with 2e-2 against 42,
    and with 2e-2 on every mesh the hill-climb's 1 m mesh was past 100, so 1e-2 stays the default.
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
