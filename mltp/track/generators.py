"""Parametric tracks: layouts of straights and clothoid-entered corners, a grade profile, banking.

A course is integrated along the 3D arc length s. The heading rate kappa(s) = d(psi)/ds is
piecewise linear: 0 on straights; on a corner of radius R and signed turn angle a (positive to the
left) it ramps linearly 0 -> sign(a)/R over the transition length L_t (a clothoid), holds over
R |a| - L_t and ramps back, so the corner turns exactly
    2 * (L_t / 2R) + (R |a| - L_t) / R = |a|.
The grade g(s) = dz/d(horizontal distance) is piecewise linear between given knots (parabolic
vertical curves: a crest where g decreases). With the heading psi and the climb angle atan(g),

    psi = psi_0 + int kappa ds,   dx/ds = cos(psi) / sqrt(1 + g^2),
    dy/ds = sin(psi) / sqrt(1 + g^2),   dz/ds = g / sqrt(1 + g^2),

integrated by the trapezoid rule on a fine grid and sampled every `spacing` metres. Banking ramps
with the corner's transitions to the corner's favourable roll: roll = -sign(a) * bank, raising the
outer edge (positive roll raises the left edge). A closed layout must turn by a multiple of 360
deg; `close_layout` lengthens two straights so that the end point meets the start (a linear
2x2 problem, since a straight of heading psi moves everything after it by its length times
(cos psi, sin psi)).

`write_shipped_tracks(directory)` regenerates tracks/*.yaml; `python -m mltp.track.generators DIR`.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.integrate import cumulative_trapezoid

from mltp.track.importers import track_to_dict, write_track_yaml

_FINE_STEP = 0.05  # [m] integration step
_LICENCE = "Self-authored by the mltp project (MIT licence)."


@dataclass(frozen=True)
class Straight:
    length: float  # [m]


@dataclass(frozen=True)
class Corner:
    radius: float  # [m]
    angle_deg: float  # signed turn angle, positive to the left [deg]
    transition: float = 0.0  # clothoid length at entry and at exit [m]
    bank_deg: float = 0.0  # favourable banking (outer edge raised) reached over the transitions [deg]

    @property
    def length(self) -> float:
        return self.radius * math.radians(abs(self.angle_deg)) + self.transition


@dataclass(frozen=True)
class Course:
    """Everything that defines a generated track."""

    name: str
    closed: bool
    summary: str  # first part of the YAML description
    layout: tuple  # Straight and Corner items in driving order
    grade_knots: tuple = ((0.0, 0.0),)  # (s [m], grade [-]) pairs, linear in between, constant outside
    width_left: float = 4.5  # [m]
    width_right: float = 4.5  # [m]
    spacing: float = 2.5  # sample spacing of the written centre line [m]
    smoothing: dict = field(default_factory=lambda: {"spacing_m": 2.0, "strength": 1.0})
    start: tuple = (0.0, 0.0, 0.0)  # first point [m]
    heading_deg: float = 0.0  # initial heading [deg]


def layout_profiles(layout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots (s, kappa, roll) of the piecewise-linear heading-rate and roll profiles of a layout."""
    s, kappa, roll = [0.0], [0.0], [0.0]
    for item in layout:
        here = s[-1]
        if isinstance(item, Straight):
            if item.length <= 0.0:
                raise ValueError(f"straight of non-positive length {item.length} m")
            s.append(here + item.length)
            kappa.append(0.0)
            roll.append(0.0)
            continue
        sign = math.copysign(1.0, item.angle_deg)
        arc = item.radius * math.radians(abs(item.angle_deg)) - item.transition
        if item.radius <= 0.0 or arc < 0.0:
            raise ValueError(f"corner {item}: needs radius > 0 and radius * |angle| >= transition")
        k, r = sign / item.radius, -sign * math.radians(item.bank_deg)
        for ds, kk, rr in ((item.transition, k, r), (arc, k, r), (item.transition, 0.0, 0.0)):
            s.append(s[-1] + ds)
            kappa.append(kk)
            roll.append(rr)
    return np.array(s), np.array(kappa), np.array(roll)


def integrate_course(course: Course) -> dict[str, np.ndarray]:
    """Fine-grid integration of a course: arrays s, x, y, z, bank (see the module docstring)."""
    s_knots, kappa_knots, roll_knots = layout_profiles(course.layout)
    length = s_knots[-1]
    n = max(int(math.ceil(length / _FINE_STEP)), 2)
    s = np.linspace(0.0, length, n + 1)
    kappa = np.interp(s, s_knots, kappa_knots)
    grade_s, grade = (np.array(v, float) for v in zip(*course.grade_knots))
    g = np.interp(s, grade_s, grade)
    horizontal = 1.0 / np.sqrt(1.0 + g**2)
    psi = math.radians(course.heading_deg) + cumulative_trapezoid(kappa, s, initial=0.0)
    x0, y0, z0 = course.start
    return {
        "s": s,
        "x": x0 + cumulative_trapezoid(np.cos(psi) * horizontal, s, initial=0.0),
        "y": y0 + cumulative_trapezoid(np.sin(psi) * horizontal, s, initial=0.0),
        "z": z0 + cumulative_trapezoid(g * horizontal, s, initial=0.0),
        "bank": np.interp(s, s_knots, roll_knots),
        "heading": psi,
    }


def close_layout(course: Course, first: int, second: int) -> Course:
    """Lengthen (or shorten) straights layout[first] and layout[second] so the end meets the start.

    The end point is affine in the two lengths with slopes (cos psi_i, sin psi_i) (module docstring),
    so one 2x2 solve closes the plan view up to the integration error. Grades are ignored (use on
    flat courses) and the two straights must not be parallel.
    """
    for i in (first, second):
        if not isinstance(course.layout[i], Straight):
            raise ValueError(f"layout[{i}] is not a Straight")
    fine = integrate_course(course)
    gap = np.array([fine["x"][-1] - fine["x"][0], fine["y"][-1] - fine["y"][0]])
    starts = np.concatenate(([0.0], np.cumsum([item.length for item in course.layout])))
    headings = np.interp(starts[[first, second]], fine["s"], fine["heading"])
    jacobian = np.array([np.cos(headings), np.sin(headings)])
    delta = np.linalg.solve(jacobian, -gap)
    layout = list(course.layout)
    for i, d in zip((first, second), delta):
        layout[i] = Straight(layout[i].length + float(d))
    return replace(course, layout=tuple(layout))


def course_to_dict(course: Course) -> dict:
    """Sample a course every ~course.spacing metres into a track dict (YAML layout of importers)."""
    fine = integrate_course(course)
    length = fine["s"][-1]
    n = max(int(round(length / course.spacing)), 4)
    s = np.linspace(0.0, length, n + 1)
    if course.closed:  # the last sample would repeat the first
        s = s[:-1]
    sample = {k: np.interp(s, fine["s"], fine[k]) for k in ("x", "y", "z", "bank")}
    turns = " ".join(_describe_item(item) for item in course.layout)
    grades = ", ".join(f"{g * 100:+.0f} % at {si:.0f} m" for si, g in course.grade_knots)
    description = (f"{course.summary} Generated by mltp.track.generators: layout {turns}; "
                   f"grade knots {grades}; length {length:.1f} m. {_LICENCE}")
    return track_to_dict(name=course.name, closed=course.closed, description=description,
                         x=sample["x"], y=sample["y"], z=sample["z"], bank=sample["bank"],
                         width_left=np.full(s.size, course.width_left),
                         width_right=np.full(s.size, course.width_right), smoothing=course.smoothing)


def _describe_item(item) -> str:
    if isinstance(item, Straight):
        return f"S{item.length:.0f}"
    text = f"C(R{item.radius:g},{item.angle_deg:+g}deg,Lt{item.transition:g}"
    return text + (f",bank{item.bank_deg:g}deg)" if item.bank_deg else ")")


# ---------------------------------------------------------------------------- shipped tracks
def hillclimb() -> Course:
    """~2 km open hill-climb sector: climbs of 10-15 %, a crest, a chicane, a banked 12 m hairpin."""
    layout = (
        Straight(200), Corner(60, 40, 25), Straight(140), Corner(35, -70, 20), Straight(150),
        Corner(25, 35, 12), Corner(25, -35, 12),  # chicane
        Straight(250),  # over the crest
        Corner(45, 60, 20), Straight(180),
        Corner(12, -175, 15, bank_deg=9.0),  # banked hairpin (right), outer (left) edge raised
        Straight(150), Corner(50, 50, 20), Straight(220), Corner(30, -80, 20), Straight(300),
    )
    grade = ((0, 0.0), (80, 0.10), (400, 0.12), (560, 0.15), (640, 0.13), (740, 0.12),
             (840, -0.10),  # crest on the long straight: +12 % to -10 % over 100 m
             (960, -0.10), (1060, 0.08), (1300, 0.08),  # sag, then the hairpin on a +8 % climb
             (1400, -0.12), (1700, -0.12), (1820, 0.0))
    return Course(name="hillclimb", closed=False, layout=layout, grade_knots=grade,
                  summary="Open 3D hill-climb sector (FSAE-width, 9 m).")


def short() -> Course:
    """~300 m open sector: a climb and one banked left corner, for fast tests."""
    layout = (Straight(100), Corner(20, 100, 15, bank_deg=8.0), Straight(140))
    grade = ((0, 0.0), (40, 0.08), (200, 0.08), (260, 0.0))
    return Course(name="short", closed=False, layout=layout, grade_knots=grade, width_left=4.0,
                  width_right=4.0, summary="Short open 3D sector with a slope and one banked corner.")


def skidpad() -> Course:
    """FSAE skidpad: one closed, flat, left-hand circle of centre-line radius 9.125 m, 3 m wide."""
    radius = 9.125
    return Course(name="skidpad", closed=True, layout=(Corner(radius, 360.0),), width_left=1.5,
                  width_right=1.5, spacing=1.0,
                  start=(0.0, -radius, 0.0),
                  summary="FSAE skidpad circle (centre at the origin, driven anticlockwise).")


def circuit() -> Course:
    """Flat closed ~1 km circuit with corners of radius 15-60 m, closed by `close_layout`."""
    layout = (
        Straight(220), Corner(25, 90, 15), Straight(110), Corner(60, 60, 25), Straight(70),
        Corner(20, -45, 10), Straight(60), Corner(15, 135, 12), Straight(140), Corner(40, 120, 20),
        Straight(60),
    )
    course = Course(name="circuit", closed=True, layout=layout, width_left=5.0, width_right=5.0,
                    spacing=3.0, summary="Flat closed circuit with corners of different radius.")
    return close_layout(course, 0, 8)


SHIPPED = (hillclimb, short, skidpad, circuit)


def write_shipped_tracks(directory) -> list[Path]:
    """Regenerate the shipped tracks as <directory>/<name>.yaml; returns the paths written."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for make in SHIPPED:
        course = make()
        path = directory / f"{course.name}.yaml"
        write_track_yaml(path, course_to_dict(course))
        paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> None:
    """`python -m mltp.track.generators [DIR]` (default: tracks/ under the current directory)."""
    args = sys.argv[1:] if argv is None else argv
    write_shipped_tracks(args[0] if args else "tracks")


if __name__ == "__main__":
    main()
