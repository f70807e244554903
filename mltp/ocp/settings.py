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
    road: str = "surface"  # the multibody's road: "surface", "interpolated" or "interval_frame" (planes)


@dataclass(frozen=True)
class StartSettings:
    """Initial conditions of an open sector; ignored on closed laps (periodic)."""

    speed: float = 15.0  # forward speed at node 0 [m/s]
    n: float | None = None  # lateral offset at node 0 [m]; None = free


@dataclass(frozen=True)
class ObjectiveSettings:
    """Cost = sum h_k + control-rate penalties (paper eq. 30, with the lap time, not h_k^2).

    The penalties also condition the NLP: smaller weights let IPOPT cycle on the multibody's
    suspension rows, larger ones lengthen the lap more.

    The penalty is per interval, as in the paper, so on a finer mesh the same weight holds a smooth
    control less (its sum tends to w ds * integral of (dU/ds)^2 over s, ds the node spacing) while it
    still damps a sawtooth as much. The default 1e-2 balances conditioning against that lap-time
    bias on both models; a homotopy in the weight does not pay (see docs/performance.md).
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
