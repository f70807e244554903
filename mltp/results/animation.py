"""Lap animation of a result: the car's footprint moving on the ribbon in plan view.

Frames are uniform in time (`fps` per second of the lap, played `playback` times faster than real
time); between nodes the CoM position, heading, roll and pitch are interpolated linearly in time.
The footprint is the wheelbase plus a wheel diameter long and twice the car's half width wide,
centred on the CoM; the heading is the frame's yaw plus the relative heading xi (double-track) or
the chassis yaw (multibody). For the multibody an inset shows the chassis from behind and from the
side, rolled and pitched relative to the road by its angles times ATTITUDE_GAIN, so that degrees
are visible.
Library code: `render` reports progress through a callback and writes the file atomically.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import h5py
import numpy as np
import yaml
from matplotlib import rc_context
from matplotlib.animation import FFMpegWriter, PillowWriter
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from mltp.atomic import replacing
from mltp.results.h5io import text
from mltp.results.plots import DPI, STYLE, racing_line, track_geometry

#: roll and pitch drawn this many times larger in the attitude inset
ATTITUDE_GAIN = 5.0
FORMATS = (".gif", ".mp4")


@dataclass(frozen=True)
class Motion:
    """The car's motion at the nodes of one model group."""

    t: np.ndarray  # (N+1,) [s]
    xy: np.ndarray  # (N+1, 2) CoM in plan view [m]
    heading: np.ndarray  # (N+1,) [rad], unwrapped
    speed: np.ndarray  # [m/s]
    roll: np.ndarray | None  # [rad] relative to the road, multibody only
    pitch: np.ndarray | None
    length: float  # footprint [m]
    width: float
    label: str


def read_motion(path: str | Path, model: str) -> Motion:
    """The motion of `model` ("dt" or "aba") in a result file."""
    with h5py.File(path, "r") as f:
        if model not in f:
            raise KeyError(f"a result with a /{model} group")
        g = f[model]
        names = [text(n) for n in g["states"].attrs["names"]]
        states = g["states"][()]
        car = yaml.safe_load(text(f.attrs["config_yaml"]))["car"]
        track = f["track"]
        s_track, yaw_track = track["s"][()], np.unwrap(track["euler_zyx"][:, 0])
        s = g["s"][()]
        xy = racing_line(g, track_geometry(f))[:, :2]
        if "yaw_gb" in names:
            heading = states[:, names.index("yaw_gb")]
            # relative to the road: the frame's pitch and roll subtracted (exact when the car
            # points along the track, a small error at the chassis' few degrees of yaw to it)
            euler = track["euler_zyx"][()]
            roll = states[:, names.index("roll_gb")] - np.interp(s, s_track, euler[:, 2])
            pitch = states[:, names.index("pitch_gb")] - np.interp(s, s_track, euler[:, 1])
        else:
            heading = np.interp(s, s_track, yaw_track) + states[:, names.index("xi")]
            roll = pitch = None
        chassis, wheels = car["chassis"], car["wheels"]
        return Motion(t=g["t"][()], xy=xy, heading=np.unwrap(heading), speed=g["speed"][()], roll=roll, pitch=pitch,
                      length=float(chassis["wheelbase_m"]) + 2.0 * float(wheels["radius_m"]),
                      width=2.0 * float(chassis["half_width_m"]), label=f"{model}: {float(g.attrs['lap_time_s']):.3f} s")


def _footprint(x: float, y: float, heading: float, length: float, width: float) -> np.ndarray:
    corners = np.array([[0.5, 0.5], [0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5], [0.62, 0.0]])[[0, 4, 1, 2, 3]]
    corners = corners * [length, width]
    c, s = np.cos(heading), np.sin(heading)
    return corners @ np.array([[c, s], [-s, c]]) + [x, y]


def _bar(cx: float, cy: float, angle: float, half: float = 0.45) -> tuple[list, list]:
    """A bar of half-length `half` centred on (cx, cy), tilted by `angle`."""
    c, s = half * np.cos(angle), half * np.sin(angle)
    return [cx - c, cx + c], [cy - s, cy + s]


def frame_times(motion: Motion, fps: float, playback: float) -> np.ndarray:
    """Lap times of the frames: `fps` frames per second of video, the lap `playback` times faster."""
    n = max(2, int(np.ceil((motion.t[-1] - motion.t[0]) / playback * fps)) + 1)
    return np.linspace(motion.t[0], motion.t[-1], n)


def render(path: str | Path, model: str, out: str | Path, *, fps: float = 20.0, playback: float = 1.0,
           on_frame: Callable[[int, int], None] | None = None) -> Path:
    """Write the animation of `model` in `path` to `out` (.gif, or .mp4 with ffmpeg installed);
    `on_frame(done, total)` after each frame."""
    out = Path(out)
    if out.suffix not in FORMATS:
        raise ValueError(f"{out}: expected a file ending in {' or '.join(FORMATS)}")
    writer = PillowWriter(fps=fps) if out.suffix == ".gif" else FFMpegWriter(fps=fps)
    if out.suffix == ".mp4" and not FFMpegWriter.isAvailable():
        raise ValueError(f"{out}: writing mp4 needs ffmpeg on the PATH; write a .gif instead")
    motion = read_motion(path, model)
    with h5py.File(path, "r") as f:
        track = track_geometry(f)
    times = frame_times(motion, fps, playback)
    x, y = (np.interp(times, motion.t, motion.xy[:, i]) for i in range(2))
    heading, speed = np.interp(times, motion.t, motion.heading), np.interp(times, motion.t, motion.speed)
    with rc_context(STYLE):
        fig = Figure(figsize=(8.0, 6.0), dpi=DPI / 1.5)
        ax = fig.add_subplot()
        left, right = track.left[:, :2], track.right[:, :2]
        ax.fill(np.r_[left[:, 0], right[::-1, 0]], np.r_[left[:, 1], right[::-1, 1]], color="0.9", zorder=0)
        ax.plot(left[:, 0], left[:, 1], color="0.35", linewidth=1.0)
        ax.plot(right[:, 0], right[:, 1], color="0.35", linewidth=1.0)
        ax.plot(motion.xy[:, 0], motion.xy[:, 1], color="tab:blue", linewidth=1.0, alpha=0.6, label="racing line")
        car = Polygon(_footprint(x[0], y[0], heading[0], motion.length, motion.width), closed=True,
                      facecolor="tab:red", edgecolor="black", zorder=5)
        ax.add_patch(car)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{track.name}, {motion.label}")
        ax.legend(loc="upper right")
        info = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", family="monospace",
                       bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"})
        attitude = None
        if motion.roll is not None:
            inset = ax.inset_axes((0.72, 0.02, 0.26, 0.22))
            inset.set_xlim(-1.2, 1.2)
            inset.set_ylim(-0.6, 0.6)
            inset.set_xticks([])
            inset.set_yticks([])
            inset.set_title(f"roll, pitch x{ATTITUDE_GAIN:g}", fontsize=9)
            rear, = inset.plot([], [], color="tab:purple", linewidth=4)
            side, = inset.plot([], [], color="tab:green", linewidth=4)
            inset.text(-0.6, -0.5, "roll", ha="center", fontsize=8)
            inset.text(0.6, -0.5, "pitch", ha="center", fontsize=8)
            roll = np.interp(times, motion.t, motion.roll)
            pitch = np.interp(times, motion.t, motion.pitch)
            attitude = (rear, side, roll, pitch)

        with replacing(out, suffix=out.suffix) as tmp:
            with writer.saving(fig, tmp, dpi=DPI / 1.5):
                for i in range(len(times)):
                    car.set_xy(_footprint(x[i], y[i], heading[i], motion.length, motion.width))
                    info.set_text(f"t = {times[i]:6.2f} s\nv = {speed[i] * 3.6:6.1f} km/h")
                    if attitude is not None:
                        rear, side, roll, pitch = attitude
                        rear.set_data(*_bar(-0.6, 0.0, ATTITUDE_GAIN * roll[i]))
                        side.set_data(*_bar(0.6, 0.0, -ATTITUDE_GAIN * pitch[i]))  # nose down to the right
                    half = 6.0 * motion.length
                    ax.set_xlim(x[i] - 2 * half, x[i] + 2 * half)
                    ax.set_ylim(y[i] - 1.5 * half, y[i] + 1.5 * half)
                    writer.grab_frame()
                    if on_frame is not None:
                        on_frame(i + 1, len(times))
    return out
