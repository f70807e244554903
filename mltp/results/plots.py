"""Figures of solved results (the paper's Figs. 7-10) and of parameter sweeps, written as PNG.

Library functions only: they never print. `result_figures` / `sweep_figures` build the figures and
return them by name (tests and the HTML report use these); `plot_result` / `plot_sweep` write them
as `<name>.png` and return the paths written. Figures are `matplotlib.figure.Figure` objects on the
Agg canvas, never pyplot, so no global state is touched and no display is needed.

A result file holds one group per solved model (/dt, /aba); every group of every file becomes one
*run*, drawn in its own colour and line style. The racing line in plan view is the centre-line
origin of S_k plus n_k along y_s = R_gs[:, 1], with R_gs = Rz(yaw) Ry(pitch) Rx(roll) from
/track/euler_zyx.
"""
from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, replace
from pathlib import Path

import h5py
import numpy as np
import yaml
from matplotlib import colormaps, rc_context
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from mltp.results.h5io import text
from mltp.track.ribbon import euler_zyx_to_rotation

FIGSIZE = (10.0, 6.0)  # [in]
DPI = 120  # a figure is 1200 x 720 pixels
STYLE = {"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 10,
         "xtick.labelsize": 10, "ytick.labelsize": 10, "figure.titlesize": 13,
         "axes.grid": True, "grid.alpha": 0.3}
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
LINESTYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "P")
SPEED_CMAP = "viridis"
ZOOM_HALF_WIDTH = 60.0  # [m] default zoom: the slowest point of the first run +- this
MODEL_NAMES = {"dt": "double-track", "aba": "multibody"}
MODELS = ("dt", "aba")
WHEELS = ("FL", "FR", "RL", "RR")
WHEEL_NAMES = ("front left", "front right", "rear left", "rear right")
G = 9.81  # [m/s^2]
SPEED_UNITS = {"m/s": 1.0, "km/h": 3.6, "mph": 3600.0 / 1609.344}  # factor from m/s
MULTIBODY_FIGURES = ("suspension_travel", "camber", "tyre_deflection")  # where a run has the channels
RESULT_FIGURES = ("track_map", "track_map_zoom", "velocities", "inputs", "tyre_loads", "gg", "friction",
                  *MULTIBODY_FIGURES)
SWEEP_SUMMARY_KEYS = ("file", "track", "model", "status", "lap_time_s", "nodes", "variables", "constraints",
                      "iterations", "wall_s")


@dataclass(frozen=True)
class TrackGeometry:
    """Centre line and edges of the track at the nodes of one result file, in {G} [m]."""

    name: str
    s: np.ndarray  # (K,)
    centre: np.ndarray  # (K, 3)
    left: np.ndarray  # (K, 3)
    right: np.ndarray  # (K, 3)
    y_s: np.ndarray  # (K, 3) lateral axis of each S_k


@dataclass(frozen=True)
class Run:
    """One model group of one result file, with the channels the figures use."""

    label: str
    model: str
    file: Path
    track: str
    car: str
    lap_time: float  # [s]
    s: np.ndarray  # (N+1,) [m]
    t: np.ndarray  # (N+1,) time at the nodes [s]
    n: np.ndarray  # (N+1,) lateral offset from the centre line, + left [m]
    speed: np.ndarray  # [m/s]
    vx: np.ndarray
    vy: np.ndarray
    yaw_rate: np.ndarray  # [rad/s]
    torque: np.ndarray  # (N,) [N m] on the intervals
    steer: np.ndarray  # (N,) steering-wheel angle [rad]
    fz: np.ndarray  # (N+1, 4) [N]
    xy: np.ndarray  # (N+1, 2) racing line in plan view [m]
    ax: np.ndarray | None  # [m/s^2], None when the file has no /extra/ax
    ay: np.ndarray | None
    fx: np.ndarray | None  # (N+1, 4) [N], None without /extra/Fx_*
    fy: np.ndarray | None
    travel: np.ndarray | None = None  # (N+1, 4) suspension travels [m] (multibody only)
    camber: np.ndarray | None = None  # (N+1, 4) camber angles [rad] (multibody only)
    deflection: np.ndarray | None = None  # (N+1, 4) tyre radial deflections [m] (multibody only)


def track_geometry(f: h5py.File) -> TrackGeometry:
    g = f["track"]
    origin = g["origin"][()]
    y_s = euler_zyx_to_rotation(g["euler_zyx"][()])[:, :, 1]
    return TrackGeometry(name=text(g.attrs["name"]), s=g["s"][()], centre=origin,
                         left=origin + g["width_left"][()][:, None] * y_s,
                         right=origin - g["width_right"][()][:, None] * y_s, y_s=y_s)


def racing_line(g: h5py.Group, track: TrackGeometry) -> np.ndarray:
    """The racing line of a model group in {G} [m], (K, 3): its stored /line (the road point under
    the CoM), or for files without one the centre line offset by n along the lateral axis y_s."""
    if "line" in g:
        return g["line"][()]
    s, n = g["s"][()], g["n"][()]
    origin = np.array([np.interp(s, track.s, track.centre[:, i]) for i in range(3)]).T
    y_s = np.array([np.interp(s, track.s, track.y_s[:, i]) for i in range(3)]).T
    return origin + n[:, None] * y_s


def _car_name(f: h5py.File) -> str:
    config = yaml.safe_load(text(f.attrs["config_yaml"])) or {}
    car = config.get("car")
    return str(car.get("name", "")) if isinstance(car, dict) else ""


def _wheel_channels(extra: h5py.Group, prefix: str) -> np.ndarray | None:
    names = [f"{prefix}_{w.lower()}" for w in WHEELS]
    if not all(n in extra for n in names):
        return None
    return np.column_stack([extra[n][()] for n in names])


def _state_columns(group: h5py.Group, names: list[str]) -> np.ndarray | None:
    """The named columns of /<model>/states, None when the model has not all of them."""
    states = [text(n) for n in group["states"].attrs.get("names", [])]
    if not all(n in states for n in names):
        return None
    return group["states"][:, [states.index(n) for n in names]]


def _file_labels(files: list[Path]) -> list[str]:
    stems = [p.stem for p in files]
    if len(set(stems)) == len(stems):
        return stems
    return [f"{p.parent.name}/{p.stem}" for p in files]


def read_runs(files: list[Path], labels: list[str] | None = None) -> tuple[list[Run], TrackGeometry]:
    """Every model group of every file as a Run, and the track geometry of the finest file.

    `labels` names the files (default: their stems when there are several, nothing for one); the
    run label adds the model when it is needed to tell runs apart, and the sector time.
    """
    files = [Path(p) for p in files]
    if not files:
        raise ValueError("read_runs: no result files given")
    if labels is not None and len(labels) != len(files):
        raise ValueError(f"read_runs: {len(labels)} labels for {len(files)} files")
    names = list(labels) if labels is not None else (_file_labels(files) if len(files) > 1 else [""])
    runs: list[Run] = []
    geometry: TrackGeometry | None = None
    for path, name in zip(files, names):
        with h5py.File(path, "r") as f:
            track = track_geometry(f)
            if geometry is None or len(track.s) > len(geometry.s):
                geometry = track
            car = _car_name(f)
            models = [m for m in MODELS if m in f]
            if not models:
                raise KeyError(f"{path} has no model group (/dt or /aba)")
            for model in models:
                g = f[model]
                s = g["s"][()]
                n = g["n"][()]
                extra = g.get("extra")
                lap = float(g.attrs["lap_time_s"])
                parts = [name] if name else []
                if len(models) > 1 or not name:
                    parts.append(MODEL_NAMES.get(model, model))
                runs.append(Run(
                    label=f"{' '.join(parts)}: {lap:.3f} s", model=model, file=path, track=track.name, car=car,
                    lap_time=lap, s=s, t=g["t"][()], n=n, speed=g["speed"][()], vx=g["vx"][()],
                    vy=g["vy"][()], yaw_rate=g["yaw_rate"][()], torque=g["controls/torque"][()],
                    steer=g["controls/steer"][()], fz=g["tyres/Fz"][()], xy=racing_line(g, track)[:, :2],
                    ax=extra["ax"][()] if extra is not None and "ax" in extra else None,
                    ay=extra["ay"][()] if extra is not None and "ay" in extra else None,
                    fx=_wheel_channels(extra, "Fx") if extra is not None else None,
                    fy=_wheel_channels(extra, "Fy") if extra is not None else None,
                    travel=_state_columns(g, [f"z_{w}" for w in WHEELS]),
                    camber=_wheel_channels(extra, "camber") if extra is not None else None,
                    deflection=_wheel_channels(extra, "deflection") if extra is not None else None))
    return runs, geometry


# ------------------------------------------------------------------------------------- helpers
def _title(what: str, runs: list[Run]) -> str:
    tracks = " vs ".join(dict.fromkeys(r.track for r in runs))
    cars = " vs ".join(dict.fromkeys(r.car for r in runs if r.car))
    return f"{what} - track {tracks}" + (f", {cars}" if cars else "")


def _style(i: int) -> dict:
    return {"color": COLORS[i % len(COLORS)], "linestyle": LINESTYLES[i % len(LINESTYLES)]}


def _figure(nrows: int = 1, ncols: int = 1, **kwargs) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, **kwargs)
    return fig, axes


def _stairs(ax, values: np.ndarray, s: np.ndarray, style: dict, label: str) -> None:
    """A control held constant on each interval [s_k, s_k+1]."""
    ax.stairs(values, s, baseline=None, linewidth=1.6, label=label, **style)


def slowest_window(run: Run, half_width: float = ZOOM_HALF_WIDTH) -> tuple[float, float]:
    """Arc-length window [m] around the run's slowest corner, clipped to the run's sector.

    The slowest corner is the lowest local minimum of speed inside the sector (an open sector's
    start speed is given, so its first node is often the slowest and of no interest); without an
    interior minimum, the slowest node.
    """
    v = run.speed
    interior = np.flatnonzero((v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:])) + 1
    k = int(interior[np.argmin(v[interior])]) if interior.size else int(np.argmin(v))
    s0 = float(run.s[k])
    lo, hi = float(run.s[0]), float(run.s[-1])
    return max(lo, s0 - half_width), min(hi, s0 + half_width)


# ------------------------------------------------------------------------------------- result figures
def _track_map(runs: list[Run], track: TrackGeometry, window: tuple[float, float] | None,
               box: tuple[float, float] | None, unit: str = "m/s") -> Figure:
    """Plan view: road surface, edges, and each run's racing line coloured by speed (Fig. 7).

    With `window` the view is limited to the track between those arc lengths and the nodes are
    marked; with `box` the full view outlines that window.
    """
    with rc_context(STYLE):
        fig, axes = _figure()
        ax = axes[0, 0]
        left, right, centre = track.left[:, :2], track.right[:, :2], track.centre[:, :2]
        quads = np.stack([left[:-1], left[1:], right[1:], right[:-1]], axis=1)
        ax.add_collection(PolyCollection(quads, facecolors="0.92", edgecolors="none", zorder=0))
        ax.plot(left[:, 0], left[:, 1], color="0.35", linewidth=1.0, zorder=1)
        ax.plot(right[:, 0], right[:, 1], color="0.35", linewidth=1.0, zorder=1)
        ax.plot(centre[:, 0], centre[:, 1], color="0.6", linewidth=0.6, linestyle=(0, (6, 6)), zorder=1)
        in_window = [np.ones(len(r.s), bool) if window is None else
                     (r.s >= window[0] - 1e-9) & (r.s <= window[1] + 1e-9) for r in runs]
        speeds = np.concatenate([r.speed[m] for r, m in zip(runs, in_window)])
        norm = Normalize(float(speeds.min()), float(speeds.max()))
        handles = []
        for i, run in enumerate(runs):
            segments = np.stack([run.xy[:-1], run.xy[1:]], axis=1)
            lines = LineCollection(segments, cmap=SPEED_CMAP, norm=norm, linewidths=3.0 if i == 0 else 2.2,
                                   linestyles=LINESTYLES[i % len(LINESTYLES)], capstyle="butt", zorder=3 + i)
            lines.set_array(0.5 * (run.speed[:-1] + run.speed[1:]))
            ax.add_collection(lines)
            if window is not None:
                ax.plot(run.xy[:, 0], run.xy[:, 1], linestyle="none", marker=MARKERS[i % len(MARKERS)],
                        markersize=3.5, markerfacecolor="white", markeredgecolor="0.2", markeredgewidth=0.6,
                        zorder=10 + i)
            handles.append(Line2D([], [], color="0.15", linewidth=2.2, linestyle=LINESTYLES[i % len(LINESTYLES)],
                                  label=run.label))
        # the start: an arrow along the direction of travel, 4 % of the view's extent long
        heading = centre[1] - centre[0]
        heading = heading / max(float(np.linalg.norm(heading)), 1e-12)
        extent = float(np.max(np.ptp(np.vstack([left, right]), axis=0)))
        ax.annotate("start", xy=centre[0] + 0.04 * extent * heading, xytext=centre[0], fontsize=10, zorder=20,
                    arrowprops={"arrowstyle": "-|>", "color": "black", "linewidth": 2.0})
        ax.set_aspect("equal", adjustable="box")
        fig.colorbar(lines, cax=ax.inset_axes((1.03, 0.0, 0.025, 1.0)), label=f"speed [{unit}]")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        if window is None:
            points = np.vstack([left, right])
        else:
            keep = (track.s >= window[0]) & (track.s <= window[1])
            points = np.vstack([left[keep], right[keep]] + [r.xy[m] for r, m in zip(runs, in_window)])
        lo, hi = points.min(axis=0), points.max(axis=0)
        pad = 0.05 * max(float(np.max(hi - lo)), 10.0)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        if box is not None:
            keep = (track.s >= box[0]) & (track.s <= box[1])
            b = np.vstack([left[keep], right[keep]])
            blo, bhi = b.min(axis=0) - 3.0, b.max(axis=0) + 3.0
            ax.add_patch(Rectangle(tuple(blo), *(bhi - blo), fill=False, edgecolor="tab:red", linestyle="--",
                                   linewidth=1.2, zorder=25))
            ax.annotate("zoom", (bhi[0], bhi[1]), textcoords="offset points", xytext=(-2, 4), color="tab:red",
                        fontsize=10, ha="right")
        ax.legend(handles=handles, loc="best", title="racing line (colour = speed)")
        what = "Racing line" if window is None else f"Racing line, s = {window[0]:.0f}-{window[1]:.0f} m"
        ax.set_title(_title(what, runs))
    return fig


def _velocities(runs: list[Run], unit: str = "m/s") -> Figure:
    """Forward and lateral velocity and yaw rate against distance (Fig. 8)."""
    with rc_context(STYLE):
        fig, axes = _figure(3, 1, sharex=True)
        for i, run in enumerate(runs):
            for ax, values in zip(axes[:, 0], (run.vx, run.vy, np.degrees(run.yaw_rate))):
                ax.plot(run.s, values, linewidth=1.6, label=run.label, **_style(i))
        for ax, label in zip(axes[:, 0], (f"forward $v_x$ [{unit}]", f"lateral $v_y$ [{unit}]", "yaw rate $r$ [deg/s]")):
            ax.set_ylabel(label)
        axes[1, 0].axhline(0.0, color="0.5", linewidth=0.8)
        axes[2, 0].axhline(0.0, color="0.5", linewidth=0.8)
        axes[-1, 0].set_xlabel("distance s [m]")
        axes[0, 0].legend(loc="best")
        fig.suptitle(_title("Chassis velocities", runs))
    return fig


def _inputs(runs: list[Run]) -> Figure:
    """Drive/brake torque and steering-wheel angle, piecewise constant on the intervals (Fig. 9)."""
    with rc_context(STYLE):
        fig, axes = _figure(2, 1, sharex=True)
        for i, run in enumerate(runs):
            _stairs(axes[0, 0], run.torque, run.s, _style(i), run.label)
            _stairs(axes[1, 0], np.degrees(run.steer), run.s, _style(i), run.label)
        for ax in axes[:, 0]:
            ax.axhline(0.0, color="0.5", linewidth=0.8)
        axes[0, 0].set_ylabel("torque T [N m]\n(+ drive, - brake)")
        axes[1, 0].set_ylabel("steering-wheel\nangle [deg]")
        axes[1, 0].set_xlabel("distance s [m]")
        axes[0, 0].legend(loc="best")
        fig.suptitle(_title("Inputs", runs))
    return fig


def _per_wheel(runs: list[Run], values: list[np.ndarray], ylabel: str, what: str, ylim=None) -> Figure:
    """2 x 2 panels (FL FR / RL RR) of one per-wheel quantity, values[i] (N+1, 4) of run i, against distance."""
    with rc_context(STYLE):
        fig, axes = _figure(2, 2, sharex=True, sharey=True)
        for k, ax in enumerate(axes.ravel()):
            for i, run in enumerate(runs):
                ax.plot(run.s, values[i][:, k], linewidth=1.4, label=run.label, **_style(i))
            ax.set_title(f"{WHEELS[k]} ({WHEEL_NAMES[k]})", fontsize=11)
        for ax in axes[:, 0]:
            ax.set_ylabel(ylabel)
        for ax in axes[-1, :]:
            ax.set_xlabel("distance s [m]")
        if ylim is not None:
            axes[0, 0].set_ylim(*ylim)
        axes[0, 0].legend(loc="best")
        fig.suptitle(_title(what, runs))
    return fig


def _tyre_loads(runs: list[Run]) -> Figure:
    """Vertical load on each wheel against distance (Fig. 10)."""
    return _per_wheel(runs, [r.fz for r in runs], "vertical load $F_z$ [N]", "Tyre loads")


def _multibody_figures(runs: list[Run]) -> dict[str, Figure]:
    """Suspension travel, camber and tyre deflection of the runs that have them (the multibody's)."""
    figures = {}
    for name, attr, scale, ylabel, what in zip(
            MULTIBODY_FIGURES, ("travel", "camber", "deflection"), (1e3, np.degrees(1.0), 1e3),
            ("travel z [mm] (+ bump)", "camber [deg]", "radial deflection [mm]"),
            ("Suspension travel", "Camber", "Tyre deflection")):
        have = [r for r in runs if getattr(r, attr) is not None]
        if have:
            figures[name] = _per_wheel(have, [scale * getattr(r, attr) for r in have], ylabel, what)
    return figures


def _friction_usage(run: Run) -> np.ndarray:
    """sqrt(Fx^2 + Fy^2) / Fz per wheel; NaN where the wheel is (nearly) unloaded."""
    fz = np.where(run.fz > 1.0, run.fz, np.nan)
    return np.hypot(run.fx, run.fy) / fz


def _friction(runs: list[Run]) -> Figure:
    usage = [_friction_usage(r) for r in runs]
    top = max(float(np.nanmax(u)) for u in usage)
    return _per_wheel(runs, usage, r"$\sqrt{F_x^2 + F_y^2}\,/\,F_z$ [-]",
                      "Tyre friction used", ylim=(0.0, 1.08 * top))


def _gg(runs: list[Run], unit: str = "m/s") -> Figure:
    """g-g diagram: lateral against longitudinal acceleration in g, coloured by speed."""
    with rc_context(STYLE):
        fig, axes = _figure()
        ax = axes[0, 0]
        speeds = np.concatenate([r.speed for r in runs])
        norm = Normalize(float(speeds.min()), float(speeds.max()))
        for i, run in enumerate(runs):
            ax.plot(run.ay / G, run.ax / G, color=COLORS[i % len(COLORS)], linewidth=0.8, alpha=0.4,
                    linestyle=LINESTYLES[i % len(LINESTYLES)])
            points = ax.scatter(run.ay / G, run.ax / G, c=run.speed, cmap=SPEED_CMAP, norm=norm, s=22,
                                marker=MARKERS[i % len(MARKERS)], edgecolors=COLORS[i % len(COLORS)],
                                linewidths=0.7, label=run.label, zorder=3)
        ax.axhline(0.0, color="0.5", linewidth=0.8)
        ax.axvline(0.0, color="0.5", linewidth=0.8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("lateral acceleration $a_y$ [g]")
        ax.set_ylabel("longitudinal acceleration $a_x$ [g]")
        fig.colorbar(points, ax=ax, label=f"speed [{unit}]")
        ax.legend(loc="best")
        ax.set_title(_title("g-g diagram", runs))
    return fig


def result_figures(files: list[Path], *, zoom: tuple[float, float] | None = None,
                   labels: list[str] | None = None, speed_unit: str = "m/s") -> dict[str, Figure]:
    """The result figures by name (see RESULT_FIGURES); gg and friction only where every run has the
    accelerations and tyre forces, the multibody's channels where a run has them. `zoom` = (s0, s1)
    [m]; default: the slowest point of the first run +- ZOOM_HALF_WIDTH. `speed_unit`: one of
    SPEED_UNITS (accelerations are in g)."""
    if zoom is not None and not zoom[0] < zoom[1]:
        raise ValueError(f"zoom: need s0 < s1, got {zoom}")
    if speed_unit not in SPEED_UNITS:
        raise ValueError(f"speed unit {speed_unit!r}: expected one of {', '.join(SPEED_UNITS)}")
    runs, track = read_runs(files, labels)
    window = (float(zoom[0]), float(zoom[1])) if zoom is not None else slowest_window(runs[0])
    k = SPEED_UNITS[speed_unit]
    runs = [replace(r, speed=k * r.speed, vx=k * r.vx, vy=k * r.vy) for r in runs]
    whole = window[0] <= track.s[0] and window[1] >= track.s[-1]
    figures = {"track_map": _track_map(runs, track, None, None if whole else window, speed_unit),
               "track_map_zoom": _track_map(runs, track, window, None, speed_unit),
               "velocities": _velocities(runs, speed_unit), "inputs": _inputs(runs), "tyre_loads": _tyre_loads(runs)}
    if all(r.ax is not None and r.ay is not None for r in runs):
        figures["gg"] = _gg(runs, speed_unit)
    if all(r.fx is not None and r.fy is not None for r in runs):
        figures["friction"] = _friction(runs)
    figures.update(_multibody_figures(runs))
    return figures


def _save(figures: dict[str, Figure], out_dir: Path) -> list[Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fig in figures.items():
        path = out_dir / f"{name}.png"
        with rc_context(STYLE):
            fig.savefig(path, dpi=DPI)
        written.append(path)
    return written


def plot_result(files: list[Path], out_dir: Path, *, zoom: tuple[float, float] | None = None,
                labels: list[str] | None = None, speed_unit: str = "m/s") -> list[Path]:
    """Write the result figures of one or more result files (overlaid) to out_dir; returns the PNGs."""
    return _save(result_figures(files, zoom=zoom, labels=labels, speed_unit=speed_unit), out_dir)


# ------------------------------------------------------------------------------------- sweeps
def _safe_name(param: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "_", param).strip("_")


def _number(value) -> float:
    """A table cell as a float; NaN where it holds no number (e.g. the sector time of a failed run)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _converged(row: dict) -> bool:
    return str(row.get("status", "")) == "converged"


def sweep_parameters(columns: list[str], rows: list[dict]) -> list[str]:
    """The parameter columns of a sweep table: every column beyond the summary keys whose values
    are all numbers."""
    return [c for c in columns
            if c not in SWEEP_SUMMARY_KEYS and rows and all(np.isfinite(_number(r.get(c))) for r in rows)]


def _best_row(rows: list[dict]) -> dict | None:
    """The fastest converged row, None when none converged."""
    done = [r for r in rows if _converged(r) and np.isfinite(_number(r["lap_time_s"]))]
    return min(done, key=lambda r: _number(r["lap_time_s"])) if done else None


def _sweep_line(rows: list[dict], param: str, others: list[str], track: str) -> Figure:
    """Sector time against `param`, one line per combination of the `others`; failed runs as red crosses."""
    def key(row: dict) -> tuple[float, ...]:
        return tuple(float(row[o]) for o in others)

    with rc_context(STYLE):
        fig, axes = _figure()
        ax = axes[0, 0]
        groups = itertools.groupby(sorted(rows, key=key), key=key)
        failed_label = "not converged"
        for i, (values, group) in enumerate(groups):
            group = sorted(group, key=lambda r: float(r[param]))
            x = np.array([float(r[param]) for r in group])
            y = np.array([_number(r["lap_time_s"]) for r in group])
            ok = np.array([_converged(r) for r in group])
            label = ", ".join(f"{o} = {v:g}" for o, v in zip(others, values)) or "converged"
            ax.plot(x[ok], y[ok], marker=MARKERS[i % len(MARKERS)], linewidth=1.6, label=label, **_style(i))
            if not ok.all():
                ax.plot(x[~ok], y[~ok], linestyle="none", marker="x", markersize=9, markeredgewidth=2,
                        color="tab:red", label=failed_label)
                failed_label = None
        best = _best_row(rows)
        if best is not None:
            lap = _number(best["lap_time_s"])
            ax.plot([float(best[param])], [lap], linestyle="none", marker="*", markersize=16,
                    color="gold", markeredgecolor="black", zorder=5,
                    label=f"best: {lap:.3f} s at {param} = {float(best[param]):g}")
        ax.set_xlabel(param)
        ax.set_ylabel("sector time [s]")
        ax.legend(loc="best")
        ax.set_title(f"Sector time vs {param}" + (f" - track {track}" if track else ""))
    return fig


def _sweep_heatmap(rows: list[dict], params: list[str], track: str) -> Figure:
    """Sector time over a grid of two parameters; failed runs grey."""
    px, py = params
    xs = sorted({float(r[px]) for r in rows})
    ys = sorted({float(r[py]) for r in rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    failed = np.zeros(grid.shape, bool)
    for r in rows:
        j, i = xs.index(float(r[px])), ys.index(float(r[py]))
        grid[i, j] = _number(r["lap_time_s"])
        failed[i, j] = not _converged(r)
    shown = np.where(failed, np.nan, grid)
    with rc_context(STYLE):
        fig, axes = _figure()
        ax = axes[0, 0]
        ax.grid(False)
        cmap = colormaps["viridis_r"].with_extremes(bad="0.85")
        image = ax.imshow(np.ma.masked_invalid(shown), origin="lower", aspect="auto", cmap=cmap)
        fig.colorbar(image, ax=ax, label="sector time [s]")
        if grid.size <= 144:
            finite = shown[np.isfinite(shown)]
            mid = 0.5 * (finite.min() + finite.max()) if finite.size else 0.0
            for i, j in np.ndindex(grid.shape):
                if np.isnan(grid[i, j]) and not failed[i, j]:
                    continue
                text = "not\nconv." if failed[i, j] else f"{grid[i, j]:.3f}"
                color = "white" if not failed[i, j] and grid[i, j] > mid else "black"  # dark = slow in viridis_r
                ax.text(j, i, text, ha="center", va="center", fontsize=10, color=color)
        best = _best_row(rows)
        if best is not None:
            j, i = xs.index(float(best[px])), ys.index(float(best[py]))
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1.0, 1.0, fill=False, edgecolor="gold", linewidth=3,
                                   label=f"best: {_number(best['lap_time_s']):.3f} s"))
            ax.legend(loc="upper right")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel(px)
        ax.set_ylabel(py)
        ax.set_title("Sector time" + (f" - track {track}" if track else "") + " (grey: not converged)")
    return fig


def sweep_figures(table_rows: list[dict], params: list[str]) -> dict[str, Figure]:
    """`sweep_<param>` (sector time against each parameter, one line per value of the others) and,
    for a 2-D grid, `sweep_heatmap`. Rows hold the parameter values, 'lap_time_s' and 'status'."""
    if not table_rows:
        raise ValueError("plot_sweep: the table has no rows")
    if not params:
        raise ValueError("plot_sweep: no parameters given")
    missing = [p for p in [*params, "lap_time_s", "status"] if any(p not in r for r in table_rows)]
    if missing:
        raise KeyError(f"plot_sweep: rows lack the columns {missing}")
    tracks = {str(r["track"]) for r in table_rows if r.get("track")}
    track = " vs ".join(sorted(tracks))
    figures = {f"sweep_{_safe_name(p)}": _sweep_line(table_rows, p, [o for o in params if o != p], track)
               for p in params}
    if len(params) == 2:
        figures["sweep_heatmap"] = _sweep_heatmap(table_rows, params, track)
    return figures


def plot_sweep(table_rows: list[dict], params: list[str], out_dir: Path) -> list[Path]:
    """Write the sweep figures (see sweep_figures) to out_dir; returns the PNGs."""
    return _save(sweep_figures(table_rows, params), out_dir)
