"""The energy audit of double-track results (`mltp check energy --model dt`): an open sector and a
closed lap close their balance, friction dissipates, a tampered result fails."""
from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import yaml
from typer.testing import CliRunner

from mltp.cli import app
from mltp.energy_audit import audit_file

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_double_track_audit_of_the_open_sector(demo60, tmp_path):
    """The demo (N = 60): the energy change against the work of drive, brakes, drag, tyre friction
    and gravity closes to 1e-3 of the drive work (the quadrature's error); the banked corner lifts
    the car by more than its planar gravity accounts for (`potential_gap` > 0)."""
    audit = audit_file(demo60, "dt")
    assert audit.model == "dt" and audit.work["drive"] > 0.0
    assert abs(audit.relative(audit.residual)) < 1e-3
    assert audit.max_friction_power <= 0.0 and audit.max_slip_power <= 0.0
    assert audit.work["gravity"] < 0.0  # the sector climbs
    assert audit.potential_gap > 0.0
    result = runner.invoke(app, ["check", "energy", str(demo60), "--model", "dt"])
    assert result.exit_code == 0, result.output
    assert "double-track" in result.output and "pass" in result.output
    # a result whose last speed is not the one the forces produced fails the audit
    tampered = tmp_path / "tampered.h5"
    shutil.copy(demo60, tampered)
    with h5py.File(tampered, "r+") as f:
        f["dt/states"][-1, 3] *= 1.01
    bad = audit_file(tampered, "dt")
    assert abs(bad.relative(bad.residual)) > 1e-3
    assert runner.invoke(app, ["check", "energy", str(tampered), "--model", "dt"]).exit_code == 1


def test_double_track_audit_of_a_closed_lap(tmp_path):
    """The skidpad, closed: the energy at the end is the start's, the work of the forces sums to
    zero within 1e-3 of the drive work, and on the flat circle gravity does no work and the planar
    kinematics miss no climb."""
    config = tmp_path / "skidpad.yaml"
    config.write_text(yaml.safe_dump({"car": str(ROOT / "cars" / "fsae.yaml"), "track": str(ROOT / "tracks" / "skidpad.yaml"),
                                      "mesh": {"nodes": 40, "placement": "uniform"}}))
    out = tmp_path / "skidpad.h5"
    result = runner.invoke(app, ["solve", str(config), "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    audit = audit_file(out, "dt")
    assert abs(audit.relative(audit.energy_change)) < 1e-6
    assert abs(audit.relative(audit.residual)) < 1e-3
    assert abs(audit.relative(audit.work["gravity"])) < 1e-9 and abs(audit.relative(audit.potential_gap)) < 1e-9
    assert audit.max_friction_power <= 0.0 and audit.max_slip_power <= 0.0
