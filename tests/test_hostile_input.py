"""Hostile and careless input files: refused before any work, exit 2, one message, no traceback."""
from __future__ import annotations

import os
import time

import pytest
from typer.testing import CliRunner

from mltp.cli import app

runner = CliRunner()


def _bomb(levels: int = 9) -> str:
    """A 'billion laughs' document: each level lists the previous one 9 times (9^levels values)."""
    lines = ['l0: &l0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("content, fragment", [
    (_bomb(), "aliases expanded"),
    ("a: " + "[" * 10_000 + "]" * 10_000 + "\n", "nested at most"),
    ("a: 1\x00\n", "valid YAML"),
    ("car: [/x]\n", "car"),
])
def test_bad_yaml_is_refused_quickly(tmp_path, content, fragment):
    config = tmp_path / "run.yaml"
    config.write_text(content)
    start = time.perf_counter()
    result = runner.invoke(app, ["validate", str(config)])
    assert time.perf_counter() - start < 10.0
    assert result.exit_code == 2, result.output
    assert fragment in " ".join(result.output.split()) and "Traceback" not in result.output


def test_special_files_are_refused(tmp_path):
    fifo = tmp_path / "run.yaml"
    os.mkfifo(fifo)
    result = runner.invoke(app, ["validate", str(fifo)])
    assert result.exit_code == 2 and "regular file" in result.output
    result = runner.invoke(app, ["validate", str(tmp_path)])
    assert result.exit_code == 2 and "Traceback" not in result.output
