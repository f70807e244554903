"""Checks that the car can drive the track at all, before the NLP is built (input errors, exit 2).

- The corridor: the car's centre keeps its half-width from both edges (`transcription`'s track-edge
  rows), so where the track is narrower than the car there is no feasible point.
- Turning: the car's tightest kinematic turn has radius R_min = l / tan(delta_max / i) (wheelbase,
  steering-wheel limit, steering ratio). Round a hairpin the largest circle the corridor holds has
  the radius of the corridor's outer edge, R_c + w_out - half-width (R_c the centre line's radius),
  so a stretch whose outer-edge radius stays below R_min while the track turns by at least a half
  turn cannot be driven (a shorter kink can be cut across and is let through).
- An open sector's start speed above the car's drag-limited top speed cannot be held, nor a start
  offset outside the corridor at s = 0.
- The mesh needs at least MIN_INTERVALS intervals, and an open sector at least MIN_SECTOR_WHEELBASES
  wheelbases of road: a shorter one holds less than the car's own length and a corner.
"""
from __future__ import annotations

import numpy as np

from mltp.config.errors import InputError, Problem
from mltp.track.frames import TrackFrames
from mltp.vehicle.params import CarParams
from mltp.vehicle.scales import top_speed

#: a turn at least this large [rad] must fit the corridor's outer edge (a hairpin's half turn)
HAIRPIN_TURN = np.pi
#: the fewest mesh intervals (the schema's own minimum of mesh.nodes)
MIN_INTERVALS = 2
#: the shortest open sector, in wheelbases of the car
MIN_SECTOR_WHEELBASES = 2.0


def min_turning_radius(car: CarParams) -> float:
    """Radius of the car's tightest kinematic turn at the rear axle's centre [m]."""
    return car.wheelbase / np.tan(min(car.max_steer / car.steering_ratio, 0.5 * np.pi - 1e-6))


def _stretches(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in mask."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return list(zip(edges[::2], edges[1::2] - 1))


def problems(car: CarParams, frames: TrackFrames, start_speed: float | None,
             car_source: str, track_source: str, config_source: str, start_n: float | None = None) -> list[Problem]:
    """What makes the track undriveable for the car (empty when nothing does)."""
    found = []
    if frames.n_intervals < MIN_INTERVALS:
        found.append(Problem(source=config_source, key="mesh.spacing_m", value=round(float(frames.length), 3),
                             expected=f"a mesh of at least {MIN_INTERVALS} intervals on this {frames.length:.1f} m "
                                      "track (a spacing of at most half its length)"))
    if not frames.closed and frames.length < MIN_SECTOR_WHEELBASES * car.wheelbase:
        found.append(Problem(source=track_source, key="centerline", value=round(float(frames.length), 3),
                             expected=f"an open sector at least {MIN_SECTOR_WHEELBASES:g} wheelbases long "
                                      f"({MIN_SECTOR_WHEELBASES * car.wheelbase:g} m for {car_source})"))
    if start_n is not None and not frames.closed:
        lo, hi = -frames.width_right[0] + car.half_width, frames.width_left[0] - car.half_width
        if not lo <= start_n <= hi:
            found.append(Problem(source=config_source, key="start.n_m", value=start_n,
                                 expected=f"a start offset within the corridor at s = 0: from {lo:.2f} to {hi:.2f} m "
                                          "(the track's widths less the car's half width)"))
    corridor = frames.width_left + frames.width_right - 2 * car.half_width
    for first, last in _stretches(corridor < 0.0):
        found.append(Problem(
            source=track_source, key="centerline.width_left_m/width_right_m", value=round(float(np.min(
                frames.width_left[first:last + 1] + frames.width_right[first:last + 1])), 3),
            expected=f"a track at least as wide as the car ({2 * car.half_width:g} m, chassis.half_width_m "
                     f"of {car_source}) at s = {frames.s[first]:.0f}-{frames.s[last]:.0f} m"))
    r_min = min_turning_radius(car)
    kappa = frames.omega[:, 2]
    with np.errstate(divide="ignore"):
        radius = 1.0 / np.abs(kappa)
    outside = np.where(kappa > 0, frames.width_right, frames.width_left) - car.half_width
    tight = radius + outside < r_min
    for first, last in _stretches(tight):
        turn = abs(float(np.trapezoid(kappa[first:last + 1], frames.s[first:last + 1]))) if last > first else 0.0
        if turn >= HAIRPIN_TURN:
            found.append(Problem(
                source=car_source, key="steering.max_steering_wheel_deg",
                value=round(float(np.degrees(car.max_steer)), 3),
                expected=f"a turning radius the track's hairpin at s = {frames.s[first]:.0f}-{frames.s[last]:.0f} m "
                         f"allows: its corridor's outer edge has radius {float(np.min(radius[first:last + 1] + outside[first:last + 1])):.1f} m "
                         f"({track_source}), the car's tightest turn {r_min:.1f} m (wheelbase / tan(steering-wheel "
                         f"limit / steering ratio))"))
    if start_speed is not None and not frames.closed and start_speed > top_speed(car):
        found.append(Problem(source=config_source, key="start.speed_mps", value=start_speed,
                             expected=f"a start speed the car can hold: at most its drag-limited top speed "
                                      f"{top_speed(car):.1f} m/s"))
    return found


def check(car: CarParams, frames: TrackFrames, start_speed: float | None, car_source: str,
          track_source: str, config_source: str, start_n: float | None = None) -> None:
    """Raise InputError listing every reason the car cannot drive `frames`."""
    found = problems(car, frames, start_speed, car_source, track_source, config_source, start_n)
    if found:
        raise InputError(found)
