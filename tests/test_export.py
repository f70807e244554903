"""`mltp export`: the node channels of a result as CSV, the racing line against the track frames."""
from __future__ import annotations

import csv

import h5py
import numpy as np
from typer.testing import CliRunner

from mltp.cli import app
from mltp.track.ribbon import euler_zyx_to_rotation

runner = CliRunner()


def _read(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], float)


def test_export_rows_units_and_racing_line(demo60, tmp_path):
    out = tmp_path / "run.csv"
    result = runner.invoke(app, ["export", str(demo60), "--out", str(out)])
    assert result.exit_code == 0, result.output
    header, rows = _read(out)
    col = {name.split(" [")[0]: i for i, name in enumerate(header)}
    assert header[0] == "s [m]" and all(h.endswith("]") for h in header)
    assert len(set(col)) == len(header)  # no channel twice
    with h5py.File(demo60) as f:
        dt, track = f["dt"], f["track"]
        assert rows.shape[0] == len(dt["s"])
        np.testing.assert_allclose(rows[:, col["t"]], dt["t"][()], rtol=1e-8)
        np.testing.assert_allclose(rows[:, col["Fz_rl"]], dt["tyres/Fz"][:, 2], rtol=1e-8)
        # the double-track's CoM sits on its node's frame: o_k + n y_s, y_s from the stored Euler angles
        y_axis = euler_zyx_to_rotation(track["euler_zyx"][()])[:, :, 1]
        expected = track["origin"][()] + dt["n"][()][:, None] * y_axis
    line = rows[:, [col["line_x"], col["line_y"], col["line_z"]]]
    np.testing.assert_allclose(line, expected, atol=1e-6)
    for name in ("throttle", "brake"):
        assert 0.0 <= rows[:, col[name]].min() and rows[:, col[name]].max() <= 100.0 + 1e-9
    assert rows[:, col["throttle"]].max() > 50.0 and rows[:, col["brake"]].max() > 5.0  # the demo brakes


def test_export_of_a_missing_model_is_an_input_error(demo60, tmp_path):
    result = runner.invoke(app, ["export", str(demo60), "--out", str(tmp_path / "x.csv"), "--model", "aba"])
    assert result.exit_code == 2
    assert "/aba" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "x.csv").exists()
    result = runner.invoke(app, ["export", str(demo60), "--out", str(demo60)])
    assert result.exit_code == 2
