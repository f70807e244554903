"""`mltp regress`: pass, drift (exit 1), --update, bad baselines (exit 2)."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from mltp.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def _write(path: Path, expected) -> Path:
    cases = [{"name": "short-40", "config": str(ROOT / "configs" / "demo.yaml"),
              "overrides": ["mesh.nodes=40", "mesh.spacing_m=null"], "model": "dt", "expected_s": expected,
              "tolerance_s": 1e-3}]
    path.write_text(yaml.safe_dump({"cases": cases}))
    return path


@pytest.mark.slow
def test_drift_fails_update_fixes(tmp_path):
    path = _write(tmp_path / "b.yaml", 1.0)
    result = runner.invoke(app, ["regress", str(path)])
    assert result.exit_code == 1, result.output
    assert "FAIL" in result.output
    result = runner.invoke(app, ["regress", str(path), "--update"])
    assert result.exit_code == 0, result.output
    expected = yaml.safe_load(path.read_text())["cases"][0]["expected_s"]
    assert 5.0 < expected < 15.0
    result = runner.invoke(app, ["regress", str(path)])
    assert result.exit_code == 0, result.output
    assert "pass" in result.output


def test_bad_baselines_are_input_errors(tmp_path):
    path = tmp_path / "b.yaml"
    path.write_text("cases:\n- name: x\n  config: nowhere.yaml\n  tolerance_s: 0.001\n")
    result = runner.invoke(app, ["regress", str(path)])
    assert result.exit_code == 2
    assert "nowhere.yaml" in result.output and "Traceback" not in result.output
    path.write_text("cases:\n- name: x\n  config: nowhere.yaml\n  tolerence_s: 0.001\n")
    result = runner.invoke(app, ["regress", str(path)])
    assert result.exit_code == 2 and "tolerence_s" in result.output


def test_project_baselines_load():
    from mltp.regress import load_baselines

    cases = load_baselines(ROOT / "tests" / "regression" / "baselines.yaml")
    assert len(cases) == 3 and all(c.expected_s is not None for c in cases)
    assert {c.model for c in cases} == {"dt", "aba"}  # CI watches both models


@pytest.mark.slow
def test_missing_value_hints_update_and_update_keeps_comments(tmp_path):
    path = tmp_path / "b.yaml"
    path.write_text(
        "# my baselines: keep this line\n"
        "cases:\n"
        f"  - name: short-40   # the demo, coarse\n"
        f"    config: {ROOT / 'configs' / 'demo.yaml'}\n"
        "    overrides: [mesh.nodes=40, mesh.spacing_m=null]\n"
        "    tolerance_s: 1.0e-3  # one millisecond\n")
    result = runner.invoke(app, ["regress", str(path)])
    assert result.exit_code == 1, result.output
    assert "no expected value for short-40" in result.output and "--update" in result.output
    result = runner.invoke(app, ["regress", str(path), "--update"])
    assert result.exit_code == 0, result.output
    text = path.read_text()
    assert "# my baselines: keep this line" in text and "# the demo, coarse" in text and "# one millisecond" in text
    expected = yaml.safe_load(text)["cases"][0]["expected_s"]
    assert 5.0 < expected < 15.0
    path.write_text(text.replace(f"expected_s: {expected}", "expected_s: 1.0  # stale"))
    result = runner.invoke(app, ["regress", str(path), "--update"])
    assert result.exit_code == 0, result.output
    text = path.read_text()
    assert yaml.safe_load(text)["cases"][0]["expected_s"] == expected and "# stale" in text
