"""`mltp compare`: delta-T against distance and by corner, across setups and tracks."""
from __future__ import annotations

import csv
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from mltp.cli import app
from mltp.results.compare import compare_runs

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


@pytest.fixture(scope="module")
def other_setup(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("compare") / "rearward.h5"
    result = runner.invoke(app, ["solve", str(ROOT / "configs" / "demo.yaml"), "--nodes", "40", "--set",
                                 "mesh.spacing_m=null", "--set", "car.brakes.balance=0.55", "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.slow
def test_delta_t_and_corners_add_up_to_the_lap_times(demo60, other_setup, tmp_path):
    c = compare_runs([demo60, other_setup])
    laps = []
    for path in (demo60, other_setup):
        with h5py.File(path) as f:
            laps.append(f["dt"].attrs["lap_time_s"])
    assert np.all(c.delta_t[0] == 0.0)
    assert c.delta_t[1][0] == pytest.approx(0.0, abs=1e-12)
    assert c.delta_t[1][-1] == pytest.approx(laps[1] - laps[0], abs=1e-9)  # both end at the sector's end
    corners, total = c.segments[:-1], c.segments[-1]
    assert len(corners) >= 2  # the demo: the banked corner, then the run to the end
    assert sum(seg.delta(1) for seg in corners) == pytest.approx(total.delta(1), abs=1e-9)
    assert total.times == pytest.approx(tuple(laps), abs=1e-9)
    result = runner.invoke(app, ["compare", str(demo60), str(other_setup), "--out", str(tmp_path / "cmp")])
    assert result.exit_code == 0, result.output
    with open(tmp_path / "cmp" / "compare.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[-1]["segment"] == "total"
    delta = [k for k in rows[-1] if " - " in k]
    assert float(rows[-1][delta[0]]) == pytest.approx(laps[1] - laps[0], abs=1e-4)
    for name in ("compare_speed_delta", "compare_offset", "compare_inputs", "compare_tyre_loads"):
        assert (tmp_path / "cmp" / f"{name}.png").is_file()


def test_compare_refuses_one_run_and_other_tracks(demo60, tmp_path):
    result = runner.invoke(app, ["compare", str(demo60), "--out", str(tmp_path / "a")])
    assert result.exit_code == 2 and "two runs" in result.output
    skid = tmp_path / "skid.yaml"
    skid.write_text(f"car: {ROOT / 'cars' / 'fsae.yaml'}\ntrack: {ROOT / 'tracks' / 'skidpad.yaml'}\n"
                    "mesh: {nodes: 20, placement: uniform}\n")
    other = tmp_path / "skid.h5"
    assert runner.invoke(app, ["solve", str(skid), "--out", str(other), "--quiet"]).exit_code == 0
    result = runner.invoke(app, ["compare", str(demo60), str(other), "--out", str(tmp_path / "b")])
    assert result.exit_code == 2 and "different tracks" in result.output
    assert "Traceback" not in result.output
