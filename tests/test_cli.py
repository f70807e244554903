"""End to end through the command line: solve, validate, schema, summary, track import, bad input,
what cannot be driven."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import pytest
import yaml
from typer.testing import CliRunner

from mltp.cli import app

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
DEMO = ROOT / "configs" / "demo.yaml"
runner = CliRunner()


def invoke(*args):
    result = runner.invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


def test_solve_short_sector_exit_0_and_contract(demo60):
    out = demo60  # solved through the CLI with exit code 0 (the fixture asserts it)
    checker = SHARED / "tools" / "check_h5_contract.py"
    if checker.is_file():
        proc = subprocess.run([sys.executable, str(checker), str(out), "dt"], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    with h5py.File(out) as f:
        g = f["dt"]
        assert g.attrs["status"] == "converged"
        assert g.attrs["nodes"] == 61
        assert g["tyres/Fz"].shape == (61, 4)
        assert list(g["states"].attrs["names"])[:4] == ["s", "n", "xi", "vx"]
        assert "car:" in f.attrs["config_yaml"] and "centerline:" in f.attrs["config_yaml"]
        assert abs(g["vx"][0] - 15.0) < 1e-9  # the start speed of the config
    assert not list(out.parent.glob("*.tmp.h5")), "temporary file left behind"


def test_summary_csv_and_markdown(demo60, tmp_path):
    out = demo60
    csv_file = tmp_path / "s.csv"
    result = invoke("summary", out, "--csv", csv_file, "--markdown")
    assert result.exit_code == 0
    assert "| dt |" in result.output or "dt" in result.output
    lines = csv_file.read_text().splitlines()
    assert lines[0].startswith("file,track,model,status,lap_time_s")
    assert ",dt,converged," in lines[1]


def test_solve_json_output(tmp_path):
    out = tmp_path / "j.h5"
    result = invoke("solve", DEMO, "--nodes", 40, "--out", out, "--json")
    assert result.exit_code == 0, result.output
    payload = json.loads(result.output)
    assert payload["models"][0]["status"] == "converged"
    assert payload["models"][0]["nodes"] == 41


def test_not_converged_exit_1_result_written(tmp_path):
    out = tmp_path / "nc.h5"
    result = invoke("solve", DEMO, "--nodes", 40, "--out", out, "--quiet", "--set", "solver.max_iter=3")
    assert result.exit_code == 1
    with h5py.File(out) as f:
        assert f["dt"].attrs["status"] == "Maximum_Iterations_Exceeded"


def test_warm_start_from_file_converges_fast(demo60, tmp_path):
    source = demo60
    out = tmp_path / "w.h5"
    result = invoke("solve", DEMO, "--nodes", 60, "--out", out, "--quiet", "--warm-start", source)
    assert result.exit_code == 0, result.output
    with h5py.File(out) as f, h5py.File(source) as g:
        assert f["dt"].attrs["warm_started_from"].endswith(":/dt")
        assert f["dt"].attrs["iterations"] < g["dt"].attrs["iterations"]
        assert abs(f["dt"].attrs["lap_time_s"] - g["dt"].attrs["lap_time_s"]) < 1e-5


@pytest.mark.slow
def test_continuation_solves_a_quarter_mesh_first_and_reaches_the_cold_optimum(tmp_path):
    """The demo as shipped (1.5 m, 194 intervals): with continuation (the default) its 48-interval
    mesh is solved first and starts the fine mesh (primal warm start); the fine mesh reaches the
    optimum of the cold start. Whether that is faster depends on the track, so it is measured
    (docs/performance.md), not asserted. Both at tol 1e-8, so that the two laps compare to 1e-6 with
    the solver's own error well inside it."""
    paths = {}
    for flag in ("true", "false"):
        paths[flag] = tmp_path / f"continuation_{flag}.h5"
        result = invoke("solve", DEMO, "--out", paths[flag], "--quiet", "--set", f"solver.continuation={flag}",
                        "--set", "solver.tol=1e-8")
        assert result.exit_code == 0, result.output
    with h5py.File(paths["true"]) as f, h5py.File(paths["false"]) as g:
        ladder, cold = f["dt"].attrs, g["dt"].attrs
        assert ladder["coarse_nodes"] == 49 and ladder["coarse_status"] == "converged"
        assert cold["coarse_nodes"] == 0 and ladder["nodes"] == cold["nodes"] == 195
        assert "first_try_status" not in ladder
        assert ladder["lap_time_s"] == pytest.approx(cold["lap_time_s"], rel=1e-6)
        assert ladder["coarse_iterations"] > 0


@pytest.mark.parametrize("override, key", [
    ("car.brakes.balance=1.4", "car.brakes.balance"),
    ("car.chassis.mass_kg=-3", "car.chassis.mass_kg"),
    ("mesh.nodez=10", "mesh.nodez"),
    ("nonsense", "nonsense"),
])
def test_bad_override_exit_2_nothing_written(tmp_path, override, key):
    out = tmp_path / "bad.h5"
    result = invoke("solve", DEMO, "--out", out, "--set", override)
    assert result.exit_code == 2
    assert key in result.output
    assert not out.exists()


def test_validate_reports_file_key_and_line(tmp_path):
    car = (ROOT / "cars" / "fsae.yaml").read_text().replace("balance: 0.60", "balance: 1.60")
    (tmp_path / "car.yaml").write_text(car)
    cfg = DEMO.read_text().replace("../cars/fsae.yaml", str(tmp_path / "car.yaml"))
    cfg = cfg.replace("../tracks/short.yaml", str(ROOT / "tracks" / "short.yaml"))
    (tmp_path / "run.yaml").write_text(cfg)
    result = invoke("validate", tmp_path / "run.yaml")
    assert result.exit_code == 2
    line = 1 + car.splitlines().index("  balance: 1.60")
    assert f"car.yaml:{line}" in result.output and "brakes.balance" in result.output


def test_validate_good_and_missing_file(tmp_path):
    assert invoke("validate", DEMO).exit_code == 0
    result = invoke("validate", tmp_path / "missing.yaml")
    assert result.exit_code == 2
    assert "missing.yaml" in result.output


def test_schema_kinds(tmp_path):
    result = invoke("schema", "car")
    assert result.exit_code == 0
    assert json.loads(result.output)["additionalProperties"] is False
    assert invoke("schema", "wheel").exit_code == 2
    invoke("schema", "run", "-o", tmp_path / "run.json")
    assert "properties" in json.loads((tmp_path / "run.json").read_text())


@pytest.mark.skipif(not (SHARED / "data" / "tracks").is_dir(), reason="../shared/data/tracks is absent")
def test_track_import_bounds3d_sector_then_validate(tmp_path):
    out = tmp_path / "panorama.yaml"
    src = SHARED / "data" / "tracks" / "tumrt-3d" / "mount_panorama_bounds_3d.csv"
    result = invoke("track", "import", src, "--format", "bounds3d", "--from", 2000, "--to", 2400, "-o", out)
    assert result.exit_code == 0, result.output
    assert "open" in result.output
    cfg = DEMO.read_text().replace("../tracks/short.yaml", str(out)).replace("../cars/fsae.yaml",
                                                                             str(ROOT / "cars" / "fsae.yaml"))
    (tmp_path / "run.yaml").write_text(cfg)
    assert invoke("validate", tmp_path / "run.yaml").exit_code == 0


def test_track_import_bad_format_exit_2(tmp_path):
    result = invoke("track", "import", DEMO, "--format", "kml", "-o", tmp_path / "x.yaml")
    assert result.exit_code == 2
    assert not (tmp_path / "x.yaml").exists()


# What cannot be driven is refused before the solve (exit 2, naming the file and key), and a solve
# that fails says where along the track its constraints are violated most (exit 1).


def squeezed(text: str) -> str:
    return "".join(text.split())  # rich wraps long lines


def _config(tmp_path: Path, track: Path, car_edit=None, track_edit=None, **run) -> Path:
    car = yaml.safe_load((ROOT / "cars" / "fsae.yaml").read_text())
    if car_edit:
        car_edit(car)
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(car))
    data = yaml.safe_load(track.read_text())
    if track_edit:
        track_edit(data)
    (tmp_path / "track.yaml").write_text(yaml.safe_dump(data))
    cfg = {"car": "car.yaml", "track": "track.yaml", "mesh": {"nodes": 40}, **run}
    (tmp_path / "run.yaml").write_text(yaml.safe_dump(cfg))
    return tmp_path / "run.yaml"


def test_track_narrower_than_the_car_exits_2(tmp_path):
    def narrow(t):
        n = len(t["centerline"]["x_m"])
        t["centerline"]["width_left_m"] = [0.6] * n
        t["centerline"]["width_right_m"] = [0.6] * n
    cfg = _config(tmp_path, ROOT / "tracks" / "short.yaml", track_edit=narrow)
    out = tmp_path / "r.h5"
    result = invoke("solve", cfg, "--out", out)
    assert result.exit_code == 2, result.output
    text = squeezed(result.output)
    assert "track.yaml" in text and "atleastaswideasthecar(1.4m" in text
    assert not out.exists()


def test_hairpin_tighter_than_the_turning_circle_exits_2(tmp_path):
    """The skidpad's circle (9.1 m, 1.5 m either side) with 2 degrees of steering at the wheels:
    the tightest turn (1.55 m / tan 2 deg = 44 m) is wider than the corridor's outer edge."""
    def stiff_steering(c):
        c["steering"]["max_steering_wheel_deg"] = 10.0
    cfg = _config(tmp_path, ROOT / "tracks" / "skidpad.yaml", car_edit=stiff_steering)
    result = invoke("solve", cfg, "--out", tmp_path / "r.h5")
    assert result.exit_code == 2, result.output
    text = squeezed(result.output)
    assert "car.yaml" in text and "steering.max_steering_wheel_deg" in text and "hairpin" in text


def test_start_speed_above_the_top_speed_exits_2(tmp_path):
    cfg = _config(tmp_path, ROOT / "tracks" / "short.yaml", start={"speed_mps": 100.0})
    result = invoke("solve", cfg, "--out", tmp_path / "r.h5")
    assert result.exit_code == 2, result.output
    assert "start.speed_mps" in squeezed(result.output)


def test_failed_solve_names_where_it_is_violated_most(tmp_path):
    out = tmp_path / "nc.h5"
    result = invoke("solve", DEMO, "--nodes", 40, "--out", out, "--set", "solver.max_iter=3")
    assert result.exit_code == 1
    assert "largest constraint violation" in result.output and "s =" in result.output
    result = invoke("solve", DEMO, "--nodes", 40, "--out", tmp_path / "nc2.h5", "--json", "--set", "solver.max_iter=3")
    payload = json.loads(result.output)
    worst = payload["extra"]["dt"]["worst_violation"]
    assert 0.0 <= worst["s_m"] <= 300.0 and worst["value"] > 0.0 and worst["row"]


def test_hardpoints_that_disagree_with_the_chassis_exit_2(tmp_path):
    def moved(c):
        c["suspension"]["front"]["left"]["wheel_centre_m"][0] += 0.1
    cfg = _config(tmp_path, ROOT / "tracks" / "short.yaml", car_edit=moved)
    result = invoke("validate", cfg)
    assert result.exit_code == 2, result.output
    text = squeezed(result.output)
    assert "car.yaml" in text and "suspension.front.left.wheel_centre_m" in text


def test_progress_to_a_file_is_one_line_per_iteration(tmp_path):
    """Without a terminal (a log file, CI), the IPOPT progress is plain lines, no carriage returns."""
    result = runner.invoke(app, ["solve", str(DEMO), "--nodes", "20", "--set", "mesh.spacing_m=null",
                                 "--out", str(tmp_path / "p.h5")])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.output.splitlines() if " iter " in line]
    assert len(lines) > 5 and "\r" not in result.output
    assert [int(line.split(" iter ")[1].split()[0]) for line in lines[:3]] == [0, 1, 2]


@pytest.mark.slow
def test_out_may_not_name_an_input_and_a_failed_solve_keeps_the_converged_result(tmp_path):
    config = tmp_path / "run.yaml"
    config.write_text(DEMO.read_text().replace("car: ../cars/fsae.yaml", f"car: {ROOT / 'cars' / 'fsae.yaml'}")
                      .replace("track: ../tracks/short.yaml", f"track: {ROOT / 'tracks' / 'short.yaml'}"))
    before = config.read_text()
    result = runner.invoke(app, ["solve", str(config), "--out", str(config), "--quiet"])
    assert result.exit_code == 2 and "neither an input file" in result.output
    assert config.read_text() == before
    out = tmp_path / "r.h5"
    small = ["--nodes", "20"]
    assert runner.invoke(app, ["solve", str(config), *small, "--out", str(out), "--quiet"]).exit_code == 0
    stamp = out.stat().st_mtime_ns
    result = runner.invoke(app, ["solve", str(config), *small, "--set", "solver.max_iter=3", "--out", str(out)])
    assert result.exit_code == 1
    assert out.stat().st_mtime_ns == stamp  # the converged result stands
    failed = tmp_path / "r.failed.h5"
    assert failed.is_file() and "r.failed.h5" in " ".join(result.output.split())
    with h5py.File(failed) as f:
        assert f["dt"].attrs["status"] != "converged"


def test_result_files_honour_the_umask(tmp_path):
    import os

    old = os.umask(0o027)
    try:
        out = tmp_path / "r.h5"
        assert runner.invoke(app, ["solve", str(DEMO), "--nodes", "20", "--out", str(out), "--quiet"]).exit_code == 0
        assert out.stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(old)


def test_console_markup_in_user_text_is_printed_as_is(tmp_path):
    result = runner.invoke(app, ["validate", str(DEMO), "--set", "car.[/x]=1"])
    assert result.exit_code == 2, result.output
    assert "[/x]" in result.output and "Traceback" not in result.output
