"""CSV importers and the track YAML round trip, on synthetic files and on the shared data."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mltp.track.importers import (import_bounds3d_csv, import_centerline_csv, read_track_yaml,
                                  ribbon_from_track_dict, write_track_yaml)
from mltp.track.ribbon import Ribbon, TrackError

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "tracks"
needs_data = pytest.mark.skipif(
    not DATA.is_dir(), reason=f"third-party track data not found at {DATA} (../shared/data/tracks, DESIGN.md sec. 7)")


def write_csv(path: Path, header: str, rows: np.ndarray) -> Path:
    lines = [header] + [",".join(f"{v:.6f}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def circle_csv(tmp_path):
    phi = np.linspace(0.0, 2 * np.pi, 90, endpoint=False)
    rows = np.column_stack((50 * np.cos(phi), 50 * np.sin(phi), np.full(90, 3.0), np.full(90, 4.0),
                            0.02 * np.sin(phi), np.full(90, 0.05)))
    return write_csv(tmp_path / "ring.csv", "# x_m,y_m,w_tr_right_m,w_tr_left_m,z_m,bank_rad", rows)


def test_centerline_csv_round_trip(circle_csv, tmp_path):
    d = import_centerline_csv(circle_csv)
    assert d["name"] == "ring" and d["closed"] is True
    cl = d["centerline"]
    assert set(cl) == {"x_m", "y_m", "z_m", "bank_rad", "width_left_m", "width_right_m"}
    assert cl["width_left_m"][0] == 4.0 and cl["width_right_m"][0] == 3.0 and cl["bank_rad"][0] == 0.05
    write_track_yaml(tmp_path / "ring.yaml", d)
    back = read_track_yaml(tmp_path / "ring.yaml")
    assert back == d
    text = (tmp_path / "ring.yaml").read_text()
    assert "x_m: [50.0, 49.878," in text  # flow-style lists, mm rounding
    ribbon = ribbon_from_track_dict(back)
    f = ribbon.frames(np.linspace(0.0, ribbon.length, 40))
    np.testing.assert_allclose(np.linalg.norm(f.origin[:, :2], axis=1), 50.0, atol=2e-3)
    np.testing.assert_allclose(f.width_left, 4.0, atol=1e-6)
    np.testing.assert_allclose(f.width_right, 3.0, atol=1e-6)
    np.testing.assert_allclose(f.euler_zyx[:, 2], 0.05, atol=1e-6)


def test_centerline_header_without_hash_and_sector(tmp_path):
    x = np.arange(0.0, 300.0, 5.0)
    rows = np.column_stack((x, 0 * x, 3 + 0 * x, 3 + 0 * x))
    path = write_csv(tmp_path / "line.csv", "x_m, y_m, w_tr_right_m, w_tr_left_m", rows)
    d = import_centerline_csv(path, closed=False, s_from=100.0, s_to=200.0, name="cut")
    assert d["name"] == "cut" and d["closed"] is False
    assert d["centerline"]["x_m"][0] == 100.0 and d["centerline"]["x_m"][-1] == 200.0
    assert "sector s = 100..200 m" in d["description"]
    assert ribbon_from_track_dict(d).length == pytest.approx(100.0, abs=1e-6)
    with pytest.raises(TrackError, match=r"s_from = 200\.0 m, s_to = 100\.0 m"):
        import_centerline_csv(path, closed=False, s_from=200.0, s_to=100.0)


@pytest.mark.parametrize("text, pattern", [
    ("# x_m,y_m,w_tr_right_m\n1,2,3\n", r"bad\.csv: missing column\(s\) w_tr_left_m"),
    ("# x_m,y_m,w_tr_right_m,w_tr_left_m\n" + "0,0,1,1\n1,0,1,1\n2,zero,1,1\n3,0,1,1\n",
     r"bad\.csv: line 4, column y_m: not a number: 'zero'"),
    ("# x_m,y_m,w_tr_right_m,w_tr_left_m\n" + "0,0,1,1\n1,0,1\n2,0,1,1\n3,0,1,1\n",
     r"line 3, column w_tr_left_m: not a number: '<missing>'"),
    ("# x_m,y_m,w_tr_right_m,w_tr_left_m\n0,0,1,1\n1,0,1,1\n", r"bad\.csv: 2 data row\(s\); at least 4"),
    ("", r"bad\.csv: empty file"),
])
def test_centerline_csv_errors(tmp_path, text, pattern):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(TrackError, match=pattern):
        import_centerline_csv(path, closed=False)


def _bounds_of(ribbon: Ribbon, s: np.ndarray, width: float):
    f = ribbon.frames(s)
    return f.origin - width * f.rotation[:, :, 1], f.origin + width * f.rotation[:, :, 1]


def test_bounds3d_sign_convention_and_pitch_correction(tmp_path):
    # Bounds of a banked helix (grade 15 %, roll +0.1: left edge raised) at +/- w y_s. The
    # importer must recover roll = asin(dz / (distance cos(pitch))), not asin(dz / distance).
    radius, grade, bank, width = 60.0, 0.15, 0.1, 4.0
    sigma = np.linspace(0.0, 200.0, 201)
    ones = np.ones_like(sigma)
    helix = Ribbon.from_samples(radius * np.cos(sigma / radius), radius * np.sin(sigma / radius),
                                grade * sigma, bank * ones, width * ones, width * ones, closed=False,
                                name="helix")
    s = np.linspace(0.0, helix.length, 151)
    right, left = _bounds_of(helix, s, width)
    header = ",".join(("right_bound_x", "right_bound_y", "right_bound_z",
                       "left_bound_x", "left_bound_y", "left_bound_z"))
    path = write_csv(tmp_path / "bounds.csv", header, np.hstack((right, left)))
    cl = import_bounds3d_csv(path, closed=False)["centerline"]
    np.testing.assert_allclose(cl["bank_rad"][1:-1], bank, atol=2e-5)
    np.testing.assert_allclose(cl["width_left_m"], width, atol=1e-3)
    np.testing.assert_allclose(cl["z_m"], helix.point(s)[:, 2], atol=1e-3)
    swapped = write_csv(tmp_path / "swapped.csv", header, np.hstack((left, right)))
    with pytest.raises(TrackError, match=r"left_bound_\* lie to the right .* 100 % of rows"):
        import_bounds3d_csv(swapped, closed=False)
    missing = write_csv(tmp_path / "missing.csv", header.replace("left_bound_z", "lz"), np.hstack((right, left)))
    with pytest.raises(TrackError, match=r"missing\.csv: missing column\(s\) left_bound_z"):
        import_bounds3d_csv(missing, closed=False)


# ------------------------------------------------------------------------------ shared data
@pytest.fixture(scope="module")
def panorama_lap():
    d = import_bounds3d_csv(DATA / "tumrt-3d" / "mount_panorama_bounds_3d.csv",
                            smoothing={"spacing_m": 2.0, "strength": 2.0})
    return ribbon_from_track_dict(d)


def _mean_grade(ribbon: Ribbon, s0: float, s1: float) -> float:
    return float((ribbon.point(s1)[2] - ribbon.point(s0)[2]) / (s1 - s0))


@needs_data
def test_monza_centerline(tmp_path):
    d = import_centerline_csv(DATA / "racetrack-database" / "Monza.csv", name="monza")
    ribbon = ribbon_from_track_dict(d)
    assert ribbon.closed and ribbon.length == pytest.approx(5793.0, rel=5e-3)  # Monza GP: 5.793 km
    write_track_yaml(tmp_path / "monza.yaml", d)
    again = ribbon_from_track_dict(read_track_yaml(tmp_path / "monza.yaml"))
    assert again.length == pytest.approx(ribbon.length, abs=1e-6)
    f = ribbon.frames(np.linspace(0.0, ribbon.length, 500))
    assert np.all(f.width_left > 3.0) and np.all(f.width_right > 3.0)
    np.testing.assert_allclose(f.euler_zyx[:, 1:], 0.0, atol=1e-12)  # 2D data: flat, unbanked
    assert f.euler_zyx[-1, 0] - f.euler_zyx[0, 0] == pytest.approx(-2 * np.pi, abs=1e-6)  # clockwise lap


@needs_data
def test_mount_panorama_lap_matches_provenance(panorama_lap):
    # PROVENANCE.md: 6.25 km closed lap, 175 m elevation span, climb s = 1250-2400 m about +11 %.
    assert panorama_lap.closed and panorama_lap.length == pytest.approx(6250.0, rel=3e-3)
    s = np.linspace(0.0, panorama_lap.length, 3000)
    f = panorama_lap.frames(s)
    assert np.ptp(f.origin[:, 2]) == pytest.approx(175.4, abs=1.0)
    assert _mean_grade(panorama_lap, 1250.0, 2400.0) == pytest.approx(0.11, abs=0.005)
    # PROVENANCE says the descent s = 3200-4100 m averages "about -15 %"; the data give -12.3 %
    # net (the steepest 250 m window is -14.4 %), so the check brackets the measured value.
    assert -0.13 < _mean_grade(panorama_lap, 3200.0, 4100.0) < -0.115
    assert np.abs(f.euler_zyx[:, 2]).max() < np.radians(10.0)


@needs_data
def test_mount_panorama_sector(panorama_lap):
    d = import_bounds3d_csv(DATA / "tumrt-3d" / "mount_panorama_bounds_3d.csv", s_from=2000.0, s_to=4000.0,
                            name="panorama_sector", smoothing={"spacing_m": 2.0, "strength": 2.0})
    assert d["closed"] is False
    sector = ribbon_from_track_dict(d)
    assert sector.length == pytest.approx(2000.0, rel=2e-3)
    drop = sector.point(sector.length)[2] - sector.point(0.0)[2]
    assert drop == pytest.approx(panorama_lap.point(4000.0)[2] - panorama_lap.point(2000.0)[2], abs=1.0)
    assert drop == pytest.approx(-65.3, abs=1.5)
    # the descent inside the sector (lap s = 3200-4000 m) matches the full lap's
    assert _mean_grade(sector, 1200.0, sector.length) == pytest.approx(
        _mean_grade(panorama_lap, 3200.0, 4000.0), abs=0.003)


def test_track_dict_errors(circle_csv):
    d = import_centerline_csv(circle_csv)
    with pytest.raises(TrackError, match=r"track 'ring': missing key 'centerline'"):
        ribbon_from_track_dict({k: v for k, v in d.items() if k != "centerline"})
    cl = {k: v for k, v in d["centerline"].items() if k != "width_left_m"}
    with pytest.raises(TrackError, match=r"missing key 'centerline\.width_left_m'"):
        ribbon_from_track_dict({**d, "centerline": cl})
    with pytest.raises(TrackError, match=r"unknown key\(s\) in 'smoothing': spacing"):
        ribbon_from_track_dict({**d, "smoothing": {"spacing": 2.0}})
    flat = {**d, "centerline": {k: v for k, v in d["centerline"].items() if k not in ("z_m", "bank_rad")}}
    f = ribbon_from_track_dict(flat).frames(np.linspace(0.0, 10.0, 3))
    np.testing.assert_allclose(f.euler_zyx[:, 1:], 0.0, atol=1e-12)  # z and bank default to zeros
