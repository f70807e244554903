"""What cannot be driven is refused before the solve (exit 2, naming the file and key), and a solve
that fails says where along the track its constraints are violated most (exit 1)."""
from __future__ import annotations

import json
from pathlib import Path

import yaml
from typer.testing import CliRunner

from mltp.cli import app

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "configs" / "demo.yaml"
runner = CliRunner()


def invoke(*args):
    result = runner.invoke(app, [str(a) for a in args])
    assert "Traceback" not in result.output
    return result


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
