"""Result, sweep and track figures: the files are written, decode, have the documented size, and a
comparison holds every run."""
from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from matplotlib.image import imread

from mltp.results import plots, trackplots
from mltp.results.plots import (MULTIBODY_FIGURES, RESULT_FIGURES, plot_result, plot_sweep, read_runs, result_figures, slowest_window,
                                sweep_parameters)
from mltp.results.trackplots import plot_track

ROOT = Path(__file__).resolve().parents[1]
PIXELS = (round(plots.FIGSIZE[1] * plots.DPI), round(plots.FIGSIZE[0] * plots.DPI))  # (rows, columns)


@pytest.fixture(scope="module")
def solved(demo60) -> Path:
    return demo60


@pytest.fixture(scope="module")
def variant(solved) -> Path:
    """A second result: the solved one with a wider line, a slower time and an /aba group (a copy of /dt)."""
    out = solved.with_name("variant.h5")
    shutil.copy(solved, out)
    with h5py.File(out, "r+") as f:
        f["dt/n"][...] = 0.5 * f["dt/n"][()]
        f["dt"].attrs["lap_time_s"] = f["dt"].attrs["lap_time_s"] + 0.25
        f.copy("dt", "aba")
    return out


def legend_texts(fig) -> set[str]:
    return {t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()}


def assert_png(path: Path, pixels=PIXELS) -> None:
    image = imread(path)
    assert image.shape[:2] == pixels, f"{path.name}: {image.shape}"
    assert np.ptp(image[..., :3]) > 0.5, f"{path.name} is blank"


@pytest.mark.slow
def test_plot_result_writes_every_figure(solved, tmp_path):
    written = plot_result([solved], tmp_path / "figs")
    assert [p.name for p in written] == [f"{name}.png" for name in RESULT_FIGURES if name not in MULTIBODY_FIGURES]
    for path in written:
        assert path.parent == tmp_path / "figs"
        assert_png(path)


def test_titles_name_track_and_car_and_axes_carry_units(solved):
    figures = result_figures([solved])
    for name, fig in figures.items():
        title = fig.get_suptitle() or fig.axes[0].get_title()
        assert "short" in title and "mltp FSAE reference car" in title, (name, title)
        for ax in fig.axes:
            if ax.get_xlabel() and ax.get_label() != "<colorbar>":
                assert "[" in ax.get_xlabel(), (name, ax.get_xlabel())


def test_compare_holds_both_files_and_both_models(solved, variant):
    figures = result_figures([solved, variant], labels=["base", "narrow"])
    runs, _ = read_runs([solved, variant], labels=["base", "narrow"])
    labels = [r.label for r in runs]
    assert len(labels) == 3 and labels[0].startswith("base")
    assert any(lab.startswith("narrow double-track") for lab in labels)
    assert any(lab.startswith("narrow multibody") for lab in labels)
    for name in ("track_map", "track_map_zoom", "velocities", "inputs", "tyre_loads", "gg", "friction"):
        assert set(labels) <= legend_texts(figures[name]), name
    velocities = figures["velocities"].axes[0]
    assert len(velocities.get_lines()) == 3
    assert {line.get_linestyle() for line in velocities.get_lines()} == {"-", "--", ":"}


def test_default_labels_are_file_stems_with_sector_time(solved, variant):
    runs, _ = read_runs([solved, variant])
    assert runs[0].label == f"short: {runs[0].lap_time:.3f} s"
    assert runs[1].label.startswith("variant double-track: ")
    with pytest.raises(ValueError, match="labels"):
        read_runs([solved, variant], labels=["only one"])


def test_racing_line_is_the_centre_line_plus_n_along_y_s(solved):
    runs, track = read_runs([solved])
    with h5py.File(solved) as f:
        n = f["dt/n"][()]
        assert np.array_equal(f["dt/s"][()], track.s)
    offset = runs[0].xy - track.centre[:, :2]
    assert np.allclose(offset, n[:, None] * track.y_s[:, :2], atol=1e-9)
    # the edges are the widths away from the centre line, on either side
    to_left = np.linalg.norm(track.left - track.centre, axis=1)
    to_right = np.linalg.norm(track.right - track.centre, axis=1)
    assert np.allclose(to_left + to_right, np.linalg.norm(track.left - track.right, axis=1))
    with h5py.File(solved) as f:
        assert np.allclose(to_left, f["track/width_left"][()]) and np.allclose(to_right, f["track/width_right"][()])


def test_zoom_window(solved, tmp_path):
    figures = result_figures([solved], zoom=(50.0, 150.0))
    assert "s = 50-150 m" in figures["track_map_zoom"].axes[0].get_title()
    with pytest.raises(ValueError, match="s0 < s1"):
        plot_result([solved], tmp_path, zoom=(100.0, 50.0))


def test_default_zoom_is_the_slowest_corner_not_the_start(solved):
    run = read_runs([solved])[0][0]
    s = run.s
    speed = 20.0 + 10.0 * np.cos(2 * np.pi * s / s[-1])  # slowest half-way
    speed[0] = 5.0  # a slow start is not a corner
    lo, hi = slowest_window(replace(run, speed=speed), half_width=30.0)
    k = int(np.argmin(np.abs(s - s[-1] / 2)))
    assert lo == pytest.approx(s[k] - 30.0) and hi == pytest.approx(s[k] + 30.0)
    lo, hi = slowest_window(replace(run, speed=np.linspace(10.0, 30.0, len(s))))
    assert lo == s[0] and hi == pytest.approx(s[0] + plots.ZOOM_HALF_WIDTH)


@pytest.mark.slow
def test_gg_and_friction_only_when_the_channels_exist(solved, tmp_path):
    bare = tmp_path / "bare.h5"
    shutil.copy(solved, bare)
    with h5py.File(bare, "r+") as f:
        del f["dt/extra"]
    written = plot_result([bare], tmp_path / "figs")
    assert {p.stem for p in written} == set(RESULT_FIGURES) - {"gg", "friction", *MULTIBODY_FIGURES}


def sweep_rows():
    rows = []
    for a in (0.55, 0.6, 0.65):
        for b in (0.35, 0.45):
            rows.append({"car.brakes.balance": str(a), "car.aero.balance": str(b), "track": "short",
                         "lap_time_s": str(9.4 + (a - 0.6) ** 2 + (b - 0.4) ** 2), "status": "converged"})
    rows[-1].update(status="Infeasible_Problem_Detected", lap_time_s="")
    return rows


def test_plot_sweep_lines_and_heat_map(tmp_path):
    params = ["car.brakes.balance", "car.aero.balance"]
    written = plot_sweep(sweep_rows(), params, tmp_path)
    assert [p.name for p in written] == ["sweep_car_brakes_balance.png", "sweep_car_aero_balance.png",
                                         "sweep_heatmap.png"]
    for path in written:
        assert_png(path)
    one = plot_sweep([r for r in sweep_rows() if r["car.aero.balance"] == "0.35"], params[:1], tmp_path / "one")
    assert [p.name for p in one] == ["sweep_car_brakes_balance.png"]


def test_sweep_legend_marks_failed_runs_and_groups_by_the_other_parameter():
    figures = plots.sweep_figures(sweep_rows(), ["car.brakes.balance", "car.aero.balance"])
    texts = legend_texts(figures["sweep_car_brakes_balance"])
    # the fastest converged point: brake balance 0.6 (9.4 + 0.05^2 s, either aero balance)
    assert texts == {"car.aero.balance = 0.35", "car.aero.balance = 0.45", "not converged",
                     "best: 9.402 s at car.brakes.balance = 0.6"}


def test_sweep_input_errors(tmp_path):
    with pytest.raises(KeyError, match="mesh.nodes"):
        plot_sweep(sweep_rows(), ["mesh.nodes"], tmp_path)
    with pytest.raises(ValueError, match="no rows"):
        plot_sweep([], ["car.aero.balance"], tmp_path)


def test_sweep_parameters_are_the_numeric_extra_columns():
    rows = [{"file": "a.h5", "status": "converged", "lap_time_s": "9.4", "car.aero.balance": "0.4", "note": "x"}]
    assert sweep_parameters(["file", "status", "lap_time_s", "car.aero.balance", "note"], rows) == ["car.aero.balance"]


@pytest.mark.slow
def test_plot_track_hillclimb(tmp_path):
    out = plot_track(ROOT / "tracks" / "hillclimb.yaml", tmp_path / "track" / "hillclimb.png", nodes=120)
    assert out == tmp_path / "track" / "hillclimb.png"
    assert_png(out, (round(trackplots.FIGSIZE[1] * trackplots.DPI), round(trackplots.FIGSIZE[0] * trackplots.DPI)))


def test_speed_unit_scales_the_speeds_and_names_the_unit(solved):
    si = result_figures([solved])
    kmh = result_figures([solved], speed_unit="km/h")
    line_si, line_kmh = (f["velocities"].axes[0].get_lines()[0].get_ydata() for f in (si, kmh))
    np.testing.assert_allclose(line_kmh, 3.6 * line_si)
    assert "[km/h]" in kmh["velocities"].axes[0].get_ylabel()
    with pytest.raises(ValueError, match="speed unit"):
        result_figures([solved], speed_unit="kph")
