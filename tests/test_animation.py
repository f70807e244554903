"""`mltp animate`: a GIF of the lap, frames uniform in time, the footprint where the car is."""
from __future__ import annotations

import h5py
import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from mltp.cli import app
from mltp.results.animation import _footprint, frame_times, read_motion

runner = CliRunner()


@pytest.mark.slow
def test_gif_of_the_demo(demo60, tmp_path):
    out = tmp_path / "lap.gif"
    result = runner.invoke(app, ["animate", str(demo60), "--out", str(out), "--fps", "10", "--playback", "4"])
    assert result.exit_code == 0, result.output
    motion = read_motion(demo60, "dt")
    with h5py.File(demo60) as f:
        assert abs(motion.t[-1] - f["dt"].attrs["lap_time_s"]) < 1e-9
        np.testing.assert_allclose(motion.xy, f["dt/line"][:, :2])
    with Image.open(out) as gif:
        assert gif.n_frames == len(frame_times(motion, 10.0, 4.0))
    assert [p.name for p in tmp_path.iterdir()] == ["lap.gif"]  # no temporary file left


def test_footprint_is_centred_and_turned():
    corners = _footprint(3.0, -2.0, np.pi / 2, 2.0, 1.0)
    np.testing.assert_allclose(corners[:, :].mean(axis=0)[0], 3.0, atol=1e-12)  # symmetric about the heading
    assert corners[:, 1].max() > -2.0 + 1.0  # the nose points along +y
    np.testing.assert_allclose(np.ptp(corners[:, 0]), 1.0)


def test_bad_output_is_an_input_error(demo60, tmp_path):
    result = runner.invoke(app, ["animate", str(demo60), "--out", str(tmp_path / "lap.avi")])
    assert result.exit_code == 2 and ".gif" in result.output
    result = runner.invoke(app, ["animate", str(demo60), "--out", str(tmp_path / "x.gif"), "--model", "aba"])
    assert result.exit_code == 2 and "/aba" in result.output
    assert not list(tmp_path.iterdir())
