"""`mltp kinematics CAR.yaml`: fit-quality table, the three figures, and a car without suspension."""
from __future__ import annotations

import math

import numpy as np
from pathlib import Path

import pytest
import yaml
from matplotlib.image import imread

from mltp.results.kinematics_plots import COORDINATES, KINEMATICS_FIGURES, kinematics_report
from mltp.results.plots import DPI, FIGSIZE
from test_cli import invoke
from test_suspension_fit import DELTA, FRONT_LEFT, Z

ROOT = Path(__file__).resolve().parents[1]
FSAE = ROOT / "cars" / "fsae.yaml"


def _car(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load(FSAE.read_text())
    edit(data)
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def fsae_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("kinematics")
    result = invoke("kinematics", FSAE, "-o", out)
    assert result.exit_code == 0, result.output
    return out, result.output


@pytest.mark.slow
def test_command_writes_the_three_figures(fsae_report):
    out, output = fsae_report
    width, height = (round(v * DPI) for v in FIGSIZE)
    for name in KINEMATICS_FIGURES:
        path = out / f"{name}.png"
        assert str(path) in output.replace("\n", "")
        image = imread(path)
        assert image.shape[:2] == (height, width)
        assert image[..., :3].std() > 0.05  # something is drawn


def test_table_lists_every_corner_and_coordinate(fsae_report):
    _, output = fsae_report
    for corner in ("FL", "FR", "RL", "RR"):
        assert corner in output
    for name, _ in COORDINATES:
        assert name in output
    assert "mrad" in output and "um" in output


def test_reference_car_fit_quality():
    """The reference car (travel -50..+80 mm, +-120 deg at the steering wheel, 25 deg at the wheel): the
    cubics stay within 0.2 mm and 2.5 mrad (0.14 deg), the rear (fitted in z only) within 20 um and 0.05 mrad.
    The wider ranges put the front above the fit tests' 10 um / 0.2 mrad bounds (max 117 um, 1.8 mrad)."""
    rows, files = kinematics_report(FSAE, None)
    assert files == []
    assert {r["corner"] for r in rows} == {"FL", "FR", "RL", "RR"} and len(rows) == 4 * len(COORDINATES)
    for r in rows:
        assert r["closure_error"] < 1e-12
        assert r["rms_residual"] <= r["max_residual"]
        assert r["max_residual"] < (2e-4 if r["unit"] == "m" else 2.5e-3), r
        if r["corner"] in ("RL", "RR"):
            assert not r["steered"]
            assert r["max_residual"] < (2e-5 if r["unit"] == "m" else 5e-5), r


@pytest.mark.slow
def test_residuals_below_the_suspension_fit_bounds(tmp_path):
    """A car with the fit tests' corner and grid (travel +-30 mm, delta +-1.5 rad) reports residuals
    below the bounds of tests/test_suspension_fit.py::test_cubic_fit_residuals on every corner."""
    corner = {f"{k}_m": list(v) for k, v in vars(FRONT_LEFT).items() if k != "rack_gain"}

    def placed(points, centre):  # the corner translated so that its wheel centre is `centre`
        shift = np.subtract(centre, points["wheel_centre_m"])
        return {k: [float(c) for c in np.add(v, shift)] for k, v in points.items()}

    def edit(data):
        ch, radius = data["chassis"], data["wheels"]["radius_m"]
        b = ch["wheelbase_m"] - ch["cog_to_front_axle_m"]
        front = placed(corner, [ch["cog_to_front_axle_m"], ch["track_front_m"] / 2, radius])
        rear = placed(corner, [-b, ch["track_rear_m"] / 2, radius])
        data["steering"]["max_steering_wheel_deg"] = math.degrees(DELTA[-1])
        sus = data["suspension"]
        sus["front"]["left"] = {**front, "rack_gain_m_per_rad": FRONT_LEFT.rack_gain}
        sus["rear"]["left"] = {**rear, "rack_gain_m_per_rad": 0.0}
        sus["travel_m"] = [float(Z[0]), float(Z[-1])]

    rows, files = kinematics_report(_car(tmp_path, edit), tmp_path / "figs")
    assert [p.name for p in files] == [f"{n}.png" for n in KINEMATICS_FIGURES]
    assert sorted({r["corner"] for r in rows}) == ["FL", "FR", "RL", "RR"]
    for r in rows:
        bound = {"d_bh x": 1e-5, "d_bh y": 1e-5, "d_bh z": 1e-12, "spring length": 1e-5}.get(r["coordinate"], 2e-4)
        assert r["max_residual"] < bound, r
        assert r["closure_error"] < 1e-12
    assert [r["steered"] for r in rows[:: len(COORDINATES)]] == [True, True, False, False]


def test_car_without_suspension_exits_2(tmp_path):
    car = _car(tmp_path, lambda data: data.pop("suspension"))
    out = tmp_path / "figs"
    result = invoke("kinematics", car, "-o", out)
    assert result.exit_code == 2
    squeezed = "".join(result.output.split())  # rich wraps long lines
    assert str(car).replace(" ", "") in squeezed
    assert f"{str(car).replace(' ', '')}:suspension:expected" in squeezed
    assert not out.exists()


def test_missing_car_file_exits_2(tmp_path):
    result = invoke("kinematics", tmp_path / "nope.yaml")
    assert result.exit_code == 2
    assert "nope.yaml" in result.output
