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
@pytest.mark.slow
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


def test_bad_warm_starts_are_input_errors(demo60, tmp_path):
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    demo = root / "configs" / "demo.yaml"
    text = tmp_path / "notes.h5"
    text.write_text("not a result")
    truncated = tmp_path / "cut.h5"
    truncated.write_bytes(demo60.read_bytes()[:5000])
    skid = tmp_path / "skid.yaml"
    skid.write_text(f"car: {root / 'cars' / 'fsae.yaml'}\ntrack: {root / 'tracks' / 'skidpad.yaml'}\n"
                    "mesh: {nodes: 20, placement: uniform}\n")
    for bad, fragment in ((text, "mltp result file"), (truncated, "mltp result file")):
        result = runner.invoke(app, ["solve", str(demo), "--nodes", "20", "--warm-start", str(bad),
                                     "--out", str(tmp_path / "x.h5")])
        assert result.exit_code == 2 and fragment in " ".join(result.output.split()) and "Traceback" not in result.output
    result = runner.invoke(app, ["solve", str(skid), "--warm-start", str(demo60), "--out", str(tmp_path / "x.h5")])
    assert result.exit_code == 2 and "on this track" in " ".join(result.output.split())
    assert not (tmp_path / "x.h5").exists()


def test_multibody_without_a_suspension_is_refused_before_any_solve(tmp_path):
    import yaml
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    car = yaml.safe_load((root / "cars" / "fsae.yaml").read_text())
    car.pop("suspension")
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(car))
    config = tmp_path / "run.yaml"
    config.write_text(f"car: car.yaml\ntrack: {root / 'tracks' / 'short.yaml'}\nmodel: aba\n")
    start = time.perf_counter()
    result = runner.invoke(app, ["solve", str(config), "--out", str(tmp_path / "x.h5"), "--quiet"])
    assert result.exit_code == 2 and "suspension" in result.output
    assert time.perf_counter() - start < 5.0  # no double-track solve first


def _demo():
    from pathlib import Path

    return Path(__file__).resolve().parents[1] / "configs" / "demo.yaml"


@pytest.mark.parametrize("override, fragment", [
    ("car.chassis.cog_height_m=100", "roll the car over"),
    ("car.wheels.radius_m=5", "overlap front and rear"),
    ("car.tyre.lateral.pKy1=-5", "pKy1"),
    ("car.tyre.longitudinal.pCx1=100", "pCx1"),
    ("car.tyre.lateral.pDy2=-1", "stays positive"),
    ("start.n_m=50", "within the corridor"),
    ("mesh.spacing_m=1.0e6", "at least 2 intervals"),
])
def test_physically_impossible_setups_are_refused(tmp_path, override, fragment):
    result = runner.invoke(app, ["solve", str(_demo()), "--set", override, "--out", str(tmp_path / "x.h5")])
    assert result.exit_code == 2, result.output
    assert fragment in " ".join(result.output.split()) and "Traceback" not in result.output
    assert not (tmp_path / "x.h5").exists()


def test_optimize_bounds_must_be_values_the_key_may_take(tmp_path):
    result = runner.invoke(app, ["solve", str(_demo()), "--optimize", "car.brakes.balance=-5:5",
                                 "--out", str(tmp_path / "x.h5")])
    assert result.exit_code == 2 and "brakes.balance" in result.output


def test_sweeps_of_one_point_or_too_many_are_refused_and_write_nothing(tmp_path):
    out = tmp_path / "sweep"
    for spec in ("car.brakes.balance=0.6", "car.brakes.balance=0.5:0.7:100000000"):
        result = runner.invoke(app, ["sweep", str(_demo()), "--set", spec, "-o", str(out)])
        assert result.exit_code == 2, result.output
        assert "Traceback" not in result.output
    assert not out.exists()
    file = tmp_path / "file"
    file.write_text("x")
    result = runner.invoke(app, ["sweep", str(_demo()), "--set", "car.brakes.balance=0.5,0.6", "-o", str(file)])
    assert result.exit_code == 2 and "folder" in result.output


@pytest.mark.parametrize("args", [["--nodes", "100000000000000000000"], ["--set", "mesh.spacing_m=1e-9"]])
def test_meshes_beyond_the_memory_are_refused_with_the_estimate(tmp_path, args):
    start = time.perf_counter()
    commands = [["solve", str(_demo()), *args, "--out", str(tmp_path / "x.h5")]]
    if args[0] == "--nodes":  # a sweep's --set are its axes
        commands.append(["sweep", str(_demo()), *args, "--set", "car.brakes.balance=0.5,0.6", "-o", str(tmp_path / "s")])
    for command in commands:
        result = runner.invoke(app, command)
        assert result.exit_code == 2, result.output
        text = " ".join(result.output.split())
        assert "GiB" in text and "at most about" in text and "Traceback" not in text
    assert time.perf_counter() - start < 10.0
    assert not list(tmp_path.iterdir())


def test_output_paths_that_are_folders_are_refused(demo60, tmp_path):
    root = _demo().parent.parent
    for command in (["schema", "-o", str(tmp_path)], ["summary", str(demo60), "--csv", str(tmp_path)],
                    ["track", "show", str(root / "tracks" / "short.yaml"), "-o", str(tmp_path)],
                    ["track", "show", str(root / "tracks" / "short.yaml"), "--nodes", "-5", "-o", str(tmp_path / "t.png")],
                    ["schema", "-o", str(tmp_path / "missing" / "s.json")]):
        result = runner.invoke(app, command)
        assert result.exit_code == 2, (command, result.output)
        assert "Traceback" not in result.output
    assert not list(tmp_path.iterdir())


def test_track_import_of_a_binary_file_or_into_a_missing_folder(tmp_path):
    binary = tmp_path / "lap.csv"
    binary.write_bytes(bytes(range(256)) * 20)
    for source, out in ((binary, tmp_path / "t.yaml"), (binary, tmp_path / "missing" / "t.yaml")):
        result = runner.invoke(app, ["track", "import", str(source), "--format", "centerline", "-o", str(out)])
        assert result.exit_code == 2, result.output
        assert "Traceback" not in result.output
    assert [p.name for p in tmp_path.iterdir()] == ["lap.csv"]


def _track_file(tmp_path, x, y, z, closed=True):
    import yaml

    path = tmp_path / "track.yaml"
    n = len(x)
    path.write_text(yaml.safe_dump({"name": "t", "closed": closed, "centerline": {
        "x_m": [float(v) for v in x], "y_m": [float(v) for v in y], "z_m": [float(v) for v in z],
        "bank_rad": [0.0] * n, "width_left_m": [4.0] * n, "width_right_m": [4.0] * n}}))
    return path


def _figure_eight(lift: float):
    import numpy as np

    t = np.linspace(0.0, 2 * np.pi, 240, endpoint=False)
    # a lemniscate of 300 m lobes; one branch through the crossing lifted by `lift`
    x, y = 300.0 * np.sin(t), 150.0 * np.sin(2 * t)
    z = lift * np.cos(t) ** 2 * (np.cos(t) > 0)
    return x, y, z


@pytest.mark.slow
@pytest.mark.parametrize("lift, refused", [(0.0, True), (6.0, False)])
def test_a_track_that_runs_into_itself_is_refused_unless_bridged(tmp_path, lift, refused):
    path = _track_file(tmp_path, *_figure_eight(lift))
    result = runner.invoke(app, ["track", "show", str(path), "-o", str(tmp_path / "t.png")])
    if refused:
        assert result.exit_code == 2 and "does not run into itself" in result.output, result.output
        assert "Traceback" not in result.output and not (tmp_path / "t.png").exists()
    else:
        assert result.exit_code == 0, result.output


def test_a_grade_no_road_has_is_refused(tmp_path):
    import numpy as np

    x = np.linspace(0.0, 200.0, 41)
    result = runner.invoke(app, ["track", "show", str(_track_file(tmp_path, x, 0 * x, 1.0 * x, closed=False)),
                                 "-o", str(tmp_path / "t.png")])
    assert result.exit_code == 2 and "grades of at most 50 %" in result.output and "climbs 100 %" in result.output


def test_help_texts_show_what_was_written():
    sweep = runner.invoke(app, ["sweep", "--help"])
    assert "KEY=a:b:n" in sweep.output and "<bool>" not in sweep.output
    solve = runner.invoke(app, ["solve", "--help"])
    assert "--quiet" in solve.output and "<bool>" not in solve.output


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_an_input_error_and_writes_nothing(tmp_path):
    from mltp.sweeps import SCHEDULER_TIMEOUT_S

    out = tmp_path / "sweep"
    t0 = time.perf_counter()
    result = runner.invoke(app, ["sweep", str(_demo()), "--set", "car.brakes.balance=0.5:0.6:2", "-o", str(out),
                                 "--scheduler", "tcp://127.0.0.1:9"])
    assert result.exit_code == 2 and "--scheduler" in result.output and "Traceback" not in result.output
    assert not out.exists()
    assert time.perf_counter() - t0 < SCHEDULER_TIMEOUT_S + 20


def test_an_internal_error_is_one_line_unless_debug(monkeypatch, capsys):
    import mltp.cli as cli

    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(cli, "load_run", broken)
    with pytest.raises(SystemExit) as info:
        cli.main(["validate", str(_demo())])
    assert info.value.code == cli.EXIT_INTERNAL
    text = capsys.readouterr().err
    assert "internal error: RuntimeError: boom" in text and "--debug" in text and "Traceback" not in text
    with pytest.raises(RuntimeError, match="boom"):
        cli.main(["validate", str(_demo()), "--debug"])


def test_a_file_that_is_not_a_mapping_is_quoted_briefly(tmp_path):
    car = tmp_path / "car.yaml"
    car.write_text("root:x:0:0:root:/root:/bin/bash\n" * 40)
    run = tmp_path / "run.yaml"
    run.write_text(f"car: car.yaml\ntrack: {_demo().parents[1] / 'tracks' / 'short.yaml'}\n")
    result = runner.invoke(app, ["validate", str(run)])
    assert result.exit_code == 2 and "a mapping of keys" in result.output
    assert result.output.count("bash") <= 1 and "root:x:0" in result.output  # no emoji for :x:


def test_a_banking_no_road_has_is_refused(tmp_path):
    import numpy as np
    import yaml

    x = np.linspace(0.0, 200.0, 41)
    path = _track_file(tmp_path, x, 0 * x, 0 * x, closed=False)
    doc = yaml.safe_load(path.read_text())
    doc["centerline"]["bank_rad"] = [1.2] * len(x)
    path.write_text(yaml.safe_dump(doc))
    result = runner.invoke(app, ["track", "show", str(path), "-o", str(tmp_path / "t.png")])
    assert result.exit_code == 2 and "banking of at most 45 deg" in result.output, result.output
