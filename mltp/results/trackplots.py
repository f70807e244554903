"""A picture of a track file: plan view, elevation, grade, banking and the mesh node placement.

`plot_track` never prints; it writes one PNG and returns its path. Grade is the rise per horizontal
run of the centre line's tangent x_s = R_gs[:, 0], 100 t_z / |(t_x, t_y)| [%]; banking is the
roll angle of the track frames (+: the left edge is higher) [deg].
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure

from mltp.config import load_track
from mltp.ocp.settings import MeshSettings
from mltp.results.plots import STYLE
from mltp.track.mesh import place_nodes

FIGSIZE = (12.0, 6.5)  # [in]
DPI = 120  # 1440 x 780 pixels
PROFILE_STEP = 0.5  # [m] sampling of the profiles and edges
PLACEMENT = "curvature"


def _profile_frames(ribbon):
    n = max(int(np.ceil(ribbon.length / PROFILE_STEP)), 8)
    return ribbon.frames(np.linspace(0.0, ribbon.length, n + 1))


def track_figure(track_yaml: Path, nodes: int | None = None) -> Figure:
    """The figure of `plot_track`; nodes = N intervals, placed by curvature (default: MeshSettings().nodes)."""
    ribbon = load_track(track_yaml)
    n_nodes = MeshSettings().nodes if nodes is None else int(nodes)
    fr = _profile_frames(ribbon)
    s_nodes = place_nodes(ribbon, nodes=n_nodes, placement=PLACEMENT)
    nd = ribbon.frames(s_nodes)
    y_s = fr.rotation[:, :, 1]
    left = (fr.origin + fr.width_left[:, None] * y_s)[:, :2]
    right = (fr.origin - fr.width_right[:, None] * y_s)[:, :2]
    tangent = fr.rotation[:, :, 0]
    grade = 100.0 * tangent[:, 2] / np.hypot(tangent[:, 0], tangent[:, 1])
    bank = np.degrees(fr.euler_zyx[:, 2])
    nd_y = nd.rotation[:, :, 1]
    ticks = np.stack([(nd.origin + nd.width_left[:, None] * nd_y)[:, :2],
                      (nd.origin - nd.width_right[:, None] * nd_y)[:, :2]], axis=1)

    with rc_context(STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
        grid = fig.add_gridspec(4, 2, width_ratios=(1.0, 1.15))
        plan = fig.add_subplot(grid[:, 0])
        quads = np.stack([left[:-1], left[1:], right[1:], right[:-1]], axis=1)
        plan.add_collection(PolyCollection(quads, facecolors="0.9", edgecolors="none", zorder=0))
        plan.add_collection(LineCollection(ticks, colors="tab:blue", linewidths=0.5, alpha=0.7, zorder=1,
                                           label=f"{n_nodes + 1} mesh nodes ({PLACEMENT})"))
        plan.plot(left[:, 0], left[:, 1], color="0.25", linewidth=1.0, label="edges")
        plan.plot(right[:, 0], right[:, 1], color="0.25", linewidth=1.0)
        plan.plot(fr.origin[:, 0], fr.origin[:, 1], color="0.5", linewidth=0.7, linestyle=(0, (6, 6)),
                  label="centre line")
        plan.plot(*fr.origin[0, :2], marker=">", color="black", markersize=9, linestyle="none", label="start")
        plan.set_aspect("equal", adjustable="datalim")
        plan.set_xlabel("x [m]")
        plan.set_ylabel("y [m]")
        plan.legend(loc="best")
        plan.set_title("plan view")

        profiles = [fig.add_subplot(grid[0, 1])]
        profiles += [fig.add_subplot(grid[i, 1], sharex=profiles[0]) for i in (1, 2, 3)]
        elevation, slope, banking, spacing = profiles
        elevation.plot(fr.s, fr.origin[:, 2], color="tab:brown", linewidth=1.4)
        elevation.set_ylabel("elevation z [m]")
        slope.plot(fr.s, grade, color="tab:green", linewidth=1.4)
        slope.set_ylabel("grade [%]")
        banking.plot(fr.s, bank, color="tab:purple", linewidth=1.4)
        banking.set_ylabel("banking [deg]\n(+ left higher)")
        for ax in (slope, banking):
            ax.axhline(0.0, color="0.5", linewidth=0.8)
        spacing.stairs(np.diff(s_nodes), s_nodes, baseline=None, color="tab:blue", linewidth=1.4)
        spacing.plot(s_nodes, np.zeros_like(s_nodes), linestyle="none", marker="|", markersize=8,
                     color="tab:blue", alpha=0.7)
        spacing.set_ylim(bottom=0.0)
        spacing.set_ylabel("node spacing\n$\\Delta s$ [m]")
        spacing.set_xlabel("distance s [m]")
        for ax in profiles[:-1]:
            ax.tick_params(labelbottom=False)
        kind = "closed lap" if ribbon.closed else "open sector"
        fig.suptitle(f"Track {ribbon.name}: {ribbon.length:.0f} m, {kind}, N = {n_nodes} intervals "
                     f"({PLACEMENT} placement)")
    return fig


def plot_track(track_yaml: Path, out_file: Path, nodes: int | None = None) -> Path:
    """Write the track figure (see track_figure) to out_file as PNG; returns out_file."""
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    fig = track_figure(track_yaml, nodes)
    with rc_context(STYLE):
        fig.savefig(out_file, dpi=DPI)
    return out_file
