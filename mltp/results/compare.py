"""Comparison of runs on one track: time lost or gained against distance, and by corner.

Every model group of every file is a run (`mltp.results.plots.read_runs`); the first is the
reference. Time is compared at equal distance: delta-T(s) = t_run(s) - t_ref(s), each run's node
times interpolated linearly in s onto the reference's nodes (positive: the run is behind).

Corners are cut where the reference is fastest: its speed maxima of prominence at least
CORNER_PROMINENCE of its speed range bound the corners, so that each corner holds one braking
zone, its apex (the slowest point) and the exit up to the next straight's end.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure
from scipy.signal import find_peaks

from mltp.results.csvfile import write_csv
from mltp.results.plots import STYLE, Run, _figure, _inputs, _save, _style, _title, _tyre_loads, read_runs

#: a speed maximum bounds a corner when it stands this share of the reference's speed range above
#: the slower of its neighbouring minima
CORNER_PROMINENCE = 0.05


@dataclass(frozen=True)
class Segment:
    name: str  # "corner 1", ... or "total"
    s0: float  # [m]
    s1: float
    apex_speed: float  # the reference's lowest speed in the segment [m/s]
    times: tuple[float, ...]  # time of each run over the segment [s]

    def delta(self, i: int) -> float:
        """Run i's time over the segment less the reference's [s]."""
        return self.times[i] - self.times[0]


@dataclass(frozen=True)
class Comparison:
    runs: list[Run]
    s: np.ndarray  # the reference's nodes within every run's range [m]
    delta_t: np.ndarray  # (runs, len(s)) [s]
    segments: list[Segment]  # corners, then the total


def _time_at(run: Run, s: np.ndarray) -> np.ndarray:
    return np.interp(s, run.s, run.t)


def corner_bounds(ref: Run) -> np.ndarray:
    """Distances bounding the corners: the start, the reference's prominent speed maxima, the end."""
    prominence = CORNER_PROMINENCE * float(np.ptp(ref.speed))
    peaks, _ = find_peaks(ref.speed, prominence=prominence) if prominence > 0 else (np.array([], int), {})
    return np.unique(np.r_[ref.s[0], ref.s[peaks], ref.s[-1]])


def compare_runs(files: list[Path], labels: list[str] | None = None) -> Comparison:
    """The comparison of every run in `files` against the first; ValueError for runs on other tracks."""
    runs, _ = read_runs(files, labels)
    if len(runs) < 2:
        raise ValueError("compare: need at least two runs (two files, or one file with both models)")
    tracks = {r.track for r in runs}
    if len(tracks) > 1:
        raise ValueError(f"compare: the runs are on different tracks ({', '.join(sorted(tracks))})")
    ref = runs[0]
    lo, hi = max(r.s[0] for r in runs), min(r.s[-1] for r in runs)
    s = ref.s[(ref.s >= lo - 1e-9) & (ref.s <= hi + 1e-9)]
    delta_t = np.array([_time_at(r, s) - _time_at(ref, s) for r in runs])
    bounds = corner_bounds(ref)
    bounds = np.unique(np.clip(bounds, s[0], s[-1]))
    segments = []
    for k, (s0, s1) in enumerate(zip(bounds[:-1], bounds[1:])):
        inside = (ref.s >= s0) & (ref.s <= s1)
        times = tuple(float(_time_at(r, np.array([s1]))[0] - _time_at(r, np.array([s0]))[0]) for r in runs)
        segments.append(Segment(f"corner {k + 1}", float(s0), float(s1), float(ref.speed[inside].min()), times))
    total = tuple(float(_time_at(r, np.array([s[-1]]))[0] - _time_at(r, np.array([s[0]]))[0]) for r in runs)
    segments.append(Segment("total", float(s[0]), float(s[-1]), float(ref.speed.min()), total))
    return Comparison(runs, s, delta_t, segments)


def _speed_and_delta(c: Comparison) -> Figure:
    """Speed and delta-T against distance, corner bounds marked."""
    with rc_context(STYLE):
        fig, axes = _figure(2, 1, sharex=True)
        for i, run in enumerate(c.runs):
            axes[0, 0].plot(run.s, run.speed * 3.6, linewidth=1.6, label=run.label, **_style(i))
            axes[1, 0].plot(c.s, c.delta_t[i], linewidth=1.6, label=run.label, **_style(i))
        for seg in c.segments[:-1]:
            for ax in axes[:, 0]:
                ax.axvline(seg.s1, color="0.6", linewidth=0.8, linestyle=":")
        axes[1, 0].axhline(0.0, color="0.5", linewidth=0.8)
        axes[0, 0].set_ylabel("speed [km/h]")
        axes[1, 0].set_ylabel(f"delta-T to\n{c.runs[0].label.split(':')[0]} [s]")
        axes[1, 0].set_xlabel("distance s [m]")
        axes[0, 0].legend(loc="best")
        fig.suptitle(_title("Speed and time difference", c.runs))
    return fig


def _offset(c: Comparison) -> Figure:
    """Racing-line offset from the centre line against distance."""
    with rc_context(STYLE):
        fig, axes = _figure()
        for i, run in enumerate(c.runs):
            axes[0, 0].plot(run.s, run.n, linewidth=1.6, label=run.label, **_style(i))
        axes[0, 0].axhline(0.0, color="0.5", linewidth=0.8)
        axes[0, 0].set_ylabel("lateral offset n [m] (+ left)")
        axes[0, 0].set_xlabel("distance s [m]")
        axes[0, 0].legend(loc="best")
        fig.suptitle(_title("Racing line", c.runs))
    return fig


def comparison_figures(c: Comparison) -> dict[str, Figure]:
    return {"compare_speed_delta": _speed_and_delta(c), "compare_offset": _offset(c),
            "compare_inputs": _inputs(c.runs), "compare_tyre_loads": _tyre_loads(c.runs)}


def delta_table(c: Comparison, short: bool = False) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the delta table: per segment, its range, the reference's apex speed, each
    run's time and, for the others, its delta to the reference. `short` (for a console): the runs
    named #1, #2, ..., and of the times only the reference's."""
    names = [f"#{i + 1}" if short else r.label.split(":")[0] for i, r in enumerate(c.runs)]
    shown = range(1) if short else range(len(c.runs))
    header = ["segment", "s0 [m]", "s1 [m]", "apex [km/h]", *[f"{names[i]} [s]" for i in shown],
              *[f"{n} - {names[0]} [s]" for n in names[1:]]]
    rows = [[seg.name, f"{seg.s0:.1f}", f"{seg.s1:.1f}", f"{seg.apex_speed * 3.6:.1f}",
             *[f"{seg.times[i]:.4f}" for i in shown], *[f"{seg.delta(i):+.4f}" for i in range(1, len(c.runs))]]
            for seg in c.segments]
    return header, rows


def write_comparison(c: Comparison, out_dir: Path) -> list[Path]:
    """The figures (PNG) and the delta table (compare.csv) in `out_dir`."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = _save(comparison_figures(c), out_dir)
    return [*written, write_csv(out_dir / "compare.csv", *delta_table(c))]
