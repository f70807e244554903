"""Suspension kinematics of a car file: fit quality of the cubics of eq. 2 and Fig. 4-like plots.

`kinematics_report` fits the four double-wishbone corners of the car's `suspension:` section on
the same grid as the multibody model (travel range of the file x steering-wheel angles up to the
car's limit, `SuspensionSetup.fit`), returns one row per corner and fitted coordinate with the max
and RMS residual of the fit, and writes

- `camber.png`: camber change against travel z (the design position has Theta_bh = 0, so the
  static camber of `wheels:` is not included); negative = top of the wheel inward;
- `steer.png`: wheel steer angle Theta_bh,1 (about z, + nose left) against travel for several
  steering-wheel angles at the front (the paper's Fig. 4) and the toe change at the rear;
- `spring_length.png`: spring length and motion ratio -dl/dz against travel.

Lines are the fitted polynomials, markers the solved closure samples. Library code: never prints;
figures are `matplotlib.figure.Figure` objects, never pyplot.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from mltp.config import InputError, Problem, build_car, read_car_file
from mltp.config.build import build_suspension
from mltp.results.plots import COLORS, DPI, FIGSIZE, LINESTYLES, MARKERS, STYLE, WHEEL_NAMES, WHEELS
from mltp.vehicle.suspension import SuspensionFit

KINEMATICS_FIGURES = ("camber", "steer", "spring_length")
#: Fitted coordinates in the order of SuspensionFit.samples[..., i]: (name, unit).
COORDINATES: tuple[tuple[str, str], ...] = (
    ("d_bh x", "m"), ("d_bh y", "m"), ("d_bh z", "m"),
    ("Theta_1 steer", "rad"), ("Theta_2 camber", "rad"), ("Theta_3 spin", "rad"),
    ("spring length", "m"),
)
N_STEER_CURVES = 5  # steering-wheel angles drawn at the front (grid values, -max .. +max)
FINE = 101  # points of the fitted curves along z


def _camber_sign(fit: SuspensionFit) -> float:
    """Camber (negative = top inward) from Theta_2 about x: -Theta_2 on the left (y > 0), +Theta_2 on the right."""
    return -1.0 if fit.samples[0, 0, 1] > 0.0 else 1.0


def fit_rows(fits: tuple[SuspensionFit, ...]) -> list[dict]:
    """One row per corner and coordinate: residuals in SI (unit m or rad) and the corner's closure error."""
    rows = []
    for wheel, fit in zip(WHEELS, fits, strict=True):
        for i, (name, unit) in enumerate(COORDINATES):
            rows.append({"corner": wheel, "coordinate": name, "unit": unit,
                         "max_residual": float(fit.max_residual[i]), "rms_residual": float(fit.rms_residual[i]),
                         "closure_error": float(fit.max_closure_error),
                         "steered": len(fit.delta) > 1})
    return rows


def _steer_indices(fit: SuspensionFit) -> list[int]:
    m = len(fit.delta)
    return sorted({int(round(k)) for k in np.linspace(0, m - 1, min(N_STEER_CURVES, m))})


def _figure() -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    return fig, fig.subplots(2, 2, squeeze=False, sharex=True)


def _per_corner(fits, car_name: str, what: str, ylabel: str, values) -> Figure:
    """2 x 2 panels (FL FR / RL RR): values(fit, i_z, j_delta) for samples and fit(z, delta) for the
    polynomial, one colour per steering-wheel angle of a steered corner."""
    with rc_context(STYLE):
        fig, axes = _figure()
        for k, (ax, fit) in enumerate(zip(axes.ravel(), fits, strict=True)):
            z_fine = np.linspace(fit.z[0], fit.z[-1], FINE)
            for c, j in enumerate(_steer_indices(fit)):
                delta = float(fit.delta[j])
                style = {"color": COLORS[c % len(COLORS)]} if len(fit.delta) > 1 else {"color": "0.15"}
                label = f"{np.degrees(delta):+.0f} deg" if len(fit.delta) > 1 else "not steered"
                sample, curve = values(fit, j, z_fine)
                ax.plot(1e3 * z_fine, curve, linewidth=1.6, label=label, **style)
                ax.plot(1e3 * fit.z, sample, linestyle="none", marker="o", markersize=4,
                        markerfacecolor="white", markeredgewidth=1.0, **style)
            ax.set_title(f"{WHEELS[k]} ({WHEEL_NAMES[k]})", fontsize=11)
            ax.axvline(0.0, color="0.5", linewidth=0.8)
        for ax in axes[:, 0]:
            ax.set_ylabel(ylabel)
        for ax in axes[-1, :]:
            ax.set_xlabel("wheel travel z [mm] (+ bump)")
        handles, labels = [], []
        for ax in axes.ravel():  # steering-wheel angles of the steered corners, then "not steered"
            for h, lab in zip(*ax.get_legend_handles_labels()):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
        handles.append(Line2D([], [], color="0.3", linestyle="none", marker="o", markerfacecolor="white"))
        labels.append("solved samples\n(lines: cubic fit)")
        fig.legend(handles, labels, loc="outside right center", title="steering-wheel\nangle (+ left)")
        fig.suptitle(f"{what} - {car_name}")
    return fig


def _poly_values(fit: SuspensionFit, index: int, scale, j: int, z_fine):
    poly = fit.joint.q_bh[index] if index < 6 else fit.joint.spring_length
    delta = float(fit.delta[j])
    curve = np.array([float(poly(z, delta)) for z in z_fine])
    return scale(fit.samples[:, j, index]), scale(curve)


def _camber(fits, car_name: str) -> Figure:
    def values(fit, j, z_fine):
        sign = _camber_sign(fit)
        return _poly_values(fit, 4, lambda v: sign * np.degrees(v), j, z_fine)

    return _per_corner(fits, car_name, "Camber change against travel",
                       "camber change [deg]\n(- top inward)", values)


def _steer(fits, car_name: str) -> Figure:
    def values(fit, j, z_fine):
        return _poly_values(fit, 3, np.degrees, j, z_fine)

    return _per_corner(fits, car_name, "Wheel steer / toe angle against travel (cf. paper Fig. 4)",
                       "steer angle $\\Theta_{bh,1}$ [deg]\n(+ nose left)", values)


def _straight(fit: SuspensionFit) -> int:
    """Index of the straight-ahead steering-wheel angle (delta = 0) in the fit's grid."""
    return int(np.argmin(np.abs(fit.delta)))


def _spring(fits, car_name: str) -> Figure:
    """Spring length and motion ratio -dl/dz against travel, straight ahead (delta = 0)."""
    with rc_context(STYLE):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True)
        for k, fit in enumerate(fits):
            j = _straight(fit)
            label = f"{WHEELS[k]} ({WHEEL_NAMES[k]})"
            mate = fits[k ^ 1]  # the other corner of the axle
            same = np.allclose(fit.samples[:, j, 6], mate.samples[:, _straight(mate), 6], rtol=0.0, atol=1e-9)
            if same and k % 2 == 1:  # a mirrored right corner lies on its left one
                continue
            if same:
                label = f"{WHEELS[k]} = {WHEELS[k + 1]} ({'front' if k == 0 else 'rear'})"
            z_fine = np.linspace(fit.z[0], fit.z[-1], FINE)
            poly = fit.joint.spring_length
            style = {"color": COLORS[k % len(COLORS)], "linestyle": LINESTYLES[k % len(LINESTYLES)]}
            marker = {"linestyle": "none", "marker": MARKERS[k % len(MARKERS)], "markersize": 4,
                      "markerfacecolor": "white", "markeredgecolor": style["color"]}
            top.plot(1e3 * z_fine, [1e3 * float(poly(z, 0.0)) for z in z_fine], linewidth=1.6,
                     label=label, **style)
            top.plot(1e3 * fit.z, 1e3 * fit.samples[:, j, 6], **marker)
            ratio = [-float(poly.derivative(1, 0, z, 0.0)) for z in z_fine]
            bottom.plot(1e3 * z_fine, ratio, linewidth=1.6, **style)
            bottom.plot(1e3 * fit.z, -np.gradient(fit.samples[:, j, 6], fit.z, edge_order=2), **marker)
        top.set_ylabel("spring length l [mm]")
        bottom.set_ylabel("motion ratio $-dl/dz$ [-]")
        bottom.set_xlabel("wheel travel z [mm] (+ bump)")
        for ax in (top, bottom):
            ax.axvline(0.0, color="0.5", linewidth=0.8)
        handles, labels = top.get_legend_handles_labels()
        handles.append(Line2D([], [], color="0.3", linestyle="none", marker="o", markerfacecolor="white"))
        labels.append("solved samples (lines: cubic fit)")
        top.legend(handles, labels, loc="best")
        fig.suptitle(f"Spring length and motion ratio against travel, straight ahead - {car_name}")
    return fig


def kinematics_figures(fits: tuple[SuspensionFit, ...], car_name: str) -> dict[str, Figure]:
    """The figures of KINEMATICS_FIGURES by name, from the fits of FL, FR, RL, RR."""
    return {"camber": _camber(fits, car_name), "steer": _steer(fits, car_name),
            "spring_length": _spring(fits, car_name)}


def fit_car(car_yaml: Path) -> tuple[str, tuple[SuspensionFit, ...]]:
    """The car's name and the fits of its four corners (grid of the multibody model);
    InputError naming the file when it has no `suspension:` section or its corners do not close."""
    car_file = read_car_file(car_yaml)
    setup = build_suspension(car_file)
    if setup is None:
        raise InputError([Problem(str(car_yaml), "suspension",
                                  "a `suspension:` section with the double-wishbone hardpoints "
                                  "(see cars/fsae.yaml); this car file has none")])
    car = build_car(car_file)
    try:
        fits = setup.fit(car.max_steer)
    except RuntimeError as exc:
        expected = f"hardpoints whose linkage closes over the whole travel and steering range ({exc})"
        raise InputError([Problem(str(car_yaml), "suspension", expected)]) from exc
    return car.name, fits


def kinematics_report(car_yaml: Path, out_dir: Path | None) -> tuple[list[dict], list[Path]]:
    """Fit-quality rows (see fit_rows) and the PNGs written to out_dir (none when out_dir is None)."""
    name, fits = fit_car(Path(car_yaml))
    rows = fit_rows(fits)
    if out_dir is None:
        return rows, []
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for fig_name, fig in kinematics_figures(fits, name).items():
        path = out_dir / f"{fig_name}.png"
        with rc_context(STYLE):
            fig.savefig(path, dpi=DPI)
        written.append(path)
    return rows, written
