"""Sweeps: the plan (pure), the CLI end to end (files, summary, resume, warm starts) and failures."""
from __future__ import annotations

import csv
import shutil
from pathlib import Path

import h5py
import pytest
from typer.testing import CliRunner

from mltp.cli import app
from mltp.config import InputError
from mltp.sweeps import Axis, Frontier, Job, Outcome, grid_distance, parse_axis, plan, run_sweep, snake_order, split_chains

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "configs" / "demo.yaml"
SMALL = ["mesh.nodes=40", "mesh.spacing_m=null"]
runner = CliRunner()


def test_parse_axis_range_and_list():
    assert parse_axis("car.brakes.balance=0.5:0.7:5").values == (0.5, 0.55, 0.6, 0.65, 0.7)
    assert parse_axis("car.aero.balance=0.35,0.40,0.45").values == (0.35, 0.4, 0.45)
    assert parse_axis("car.aero.cl=3.1").values == (3.1,)


@pytest.mark.parametrize("text, fragment", [
    ("mesh.nodes=40,60", "cannot be swept"),
    ("car.brakes.balance=0.5:0.7", "a:b:n"),
    ("car.brakes.balance=0.5,x", "a:b:n"),
    ("car.brakes.balance=0.5,0.5", "distinct"),
    ("car.brakes.balance", "KEY=SPEC"),
])
def test_parse_axis_rejects(text, fragment):
    with pytest.raises(InputError) as exc:
        parse_axis(text)
    assert fragment in str(exc.value)


def test_snake_order_visits_every_point_by_unit_steps():
    for shape in [(5,), (5, 3), (2, 3, 4)]:
        order = snake_order(shape)
        assert len(order) == len(set(order)) == int(__import__("math").prod(shape))
        for a, b in zip(order, order[1:]):
            assert sum(abs(i - j) for i, j in zip(a, b)) == 1, (a, b)


def test_plan_and_chains():
    axes = [Axis("car.brakes.balance", (0.5, 0.6)), Axis("car.aero.balance", (0.4, 0.45, 0.5))]
    points = plan(axes)
    assert [p.values for p in points[:4]] == [(0.5, 0.4), (0.5, 0.45), (0.5, 0.5), (0.6, 0.5)]
    assert points[3].overrides(axes) == [("car.brakes.balance", 0.6), ("car.aero.balance", 0.5)]
    chains = split_chains(points, 2)
    assert [len(c) for c in chains] == [3, 3] and chains[0] + chains[1] == points
    assert len(split_chains(points[:1], 4)) == 1
    with pytest.raises(InputError):
        plan([axes[0], axes[0]])


def _grid_jobs(shape=(5, 3), done=()):
    axes = [Axis("car.brakes.balance", tuple(0.5 + 0.05 * i for i in range(shape[0]))),
            Axis("car.aero.balance", tuple(0.4 + 0.05 * j for j in range(shape[1])))]
    return [Job(p, None, Path(f"{p.position}.h5"), p.position in done) for p in plan(axes)]


def test_frontier_keeps_free_workers_on_neighbours_of_solved_points():
    """Two workers on 5 x 3; worker A is stuck on its seed: worker B solves the other 14 points, each
    warm-started from a solved point one grid step away, and nothing is handed out twice."""
    jobs = _grid_jobs()
    index = {j.point.position: j.point.index for j in jobs}
    frontier = Frontier(jobs, "dt", seeds=2)
    a, b = frontier.next(), frontier.next()
    assert (a.position, b.position) == (0, 8)  # heads of the two halves of the snake order
    assert a.warm is None and b.warm is None  # nothing solved yet: cold
    solved_by = {}
    task, seen = b, {a.position, b.position}
    while task is not None:
        frontier.record(Outcome(task.position, "converged", None, {"dt": task.position}))
        task = frontier.next(last=task.position)
        if task is not None:
            assert task.position not in seen
            seen.add(task.position)
            source = task.warm["dt"]
            assert grid_distance(index[task.position], index[source]) == 1
            solved_by[task.position] = source
    assert seen == set(index) and len(solved_by) == 13
    assert frontier.exhausted


def test_frontier_failed_points_start_nobody_and_cold_fallback():
    jobs = _grid_jobs((3, 1))
    frontier = Frontier(jobs, "dt", seeds=1)
    first = frontier.next()
    frontier.record(Outcome(first.position, "Infeasible_Problem_Detected", None, None))
    second = frontier.next(last=first.position)
    assert second.warm is None and second.guess is None  # still nothing solved: cold again
    frontier.record(Outcome(second.position, "converged", None, {"dt": "solution"}))
    third = frontier.next(last=second.position)
    assert third.warm == {"dt": "solution"}
    assert frontier.next() is None


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    result = runner.invoke(app, ["sweep", str(DEMO), "--set", "car.brakes.balance=0.55:0.65:3", "--nodes", "40",
                                 "-o", str(out)])
    return result, out


@pytest.mark.slow
def test_sweep_writes_points_summary_and_figures(swept):
    result, out = swept
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    files = sorted(out.glob("brakes.balance=*.h5"))
    assert len(files) == 3
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[:5] == ["file", "track", "model", "status", "lap_time_s"]
    assert [float(r["car.brakes.balance"]) for r in rows] == [0.55, 0.6, 0.65]
    assert all(r["status"] == "converged" for r in rows)
    shas = set()
    for r in rows:
        with h5py.File(r["file"]) as f:
            assert f["dt"].attrs["status"] == "converged"
            assert f"balance: {float(r['car.brakes.balance'])}" in f.attrs["config_yaml"]
            shas.add(f.attrs["config_sha256"])
    assert len(shas) == 3
    # warm starts (primal and dual) from the neighbour: far fewer iterations than the cold first point
    its = [int(r["iterations"]) for r in rows]
    assert max(its[1:]) < its[0] / 2, its
    with h5py.File(out / "summary.h5") as f:
        assert list(f["car.brakes.balance"][()]) == [0.55, 0.6, 0.65]
    assert (out / "sweep_car_brakes_balance.png").is_file()


def test_sweep_rerun_resumes(swept):
    _, out = swept
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("brakes.balance=*.h5")}
    result = runner.invoke(app, ["sweep", str(DEMO), "--set", "car.brakes.balance=0.55:0.65:3", "--nodes", "40",
                                 "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "0 solved, 3 already done" in result.output
    assert {p: p.stat().st_mtime_ns for p in out.glob("brakes.balance=*.h5")} == stamps


@pytest.mark.slow
def test_a_second_range_extends_the_summary_and_marks_the_best(swept, tmp_path):
    """A second sweep into the same folder: its summary and plot cover the first's points too, in
    parameter order, and the fastest converged point is named (and starred in the plot)."""
    _, first = swept
    for path in first.glob("*.h5"):
        if path.name != "summary.h5":
            shutil.copy(path, tmp_path / path.name)
    shutil.copy(first / "summary.h5", tmp_path / "summary.h5")
    result = runner.invoke(app, ["sweep", str(DEMO), "--set", "car.brakes.balance=0.5,0.7", "--nodes", "40",
                                 "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())  # the table title wraps at the console width
    assert "2 solved, 0 already done, 5 results in the folder" in text
    with open(tmp_path / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["car.brakes.balance"]) for r in rows] == [0.5, 0.55, 0.6, 0.65, 0.7]
    fastest = min(rows, key=lambda r: float(r["lap_time_s"]))
    assert f"best: car.brakes.balance = {float(fastest['car.brakes.balance']):g}: " in text
    summary = runner.invoke(app, ["summary", *[r["file"] for r in rows]])
    assert summary.exit_code == 0 and "car.brakes.balance" in summary.output


def test_sweep_bad_key_is_input_error(tmp_path):
    result = runner.invoke(app, ["sweep", str(DEMO), "--set", "mesh.nodes=40,60", "-o", str(tmp_path)])
    assert result.exit_code == 2
    assert "cannot be swept" in result.output and "Traceback" not in result.output
    result = runner.invoke(app, ["sweep", str(DEMO), "--set", "car.brakes.balance=0.5,1.5", "-o", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert "brakes.balance" in result.output
    assert not list(tmp_path.glob("*.h5"))


def test_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path):
    axes = [parse_axis("car.brakes.balance=0.55,0.6")]
    seen = []
    result = run_sweep(DEMO, axes, tmp_path, base_overrides=[*SMALL, "solver.max_iter=5"], plot=False,
                       on_point=lambda o, done, total: seen.append((o.status, done, total)))
    assert [s[1:] for s in seen] == [(1, 2), (2, 2)]
    assert not result.converged
    assert [r["status"] for r in result.rows] == ["Maximum_Iterations_Exceeded"] * 2
    assert all(Path(r["file"]).is_file() for r in result.rows)  # recorded with IPOPT's status


@pytest.mark.slow
def test_multibody_sweep_warm_starts_each_point_and_writes_both_models(tmp_path):
    """--model aba: every point file holds /dt and /aba (as `mltp solve --model aba`); the first point's
    multibody starts from its mapped double-track, the next from the first's solution (primal and
    dual): the files hold what a `CaseSolver` warm-started the same way computes.

    (Not asserted: that a point lands where a standalone solve of its setup lands. The multibody NLP on
    this coarse mesh has far-apart local optima and which one a start reaches changes with small setup
    steps: standalone, brake balance 0.62 lands at 9.348 s while the sweep from 0.60 reaches 8.868 s;
    aero balance 0.40 lands at 9.907 s, 0.45 at 8.868 s, and a sweep 0.40 -> 0.45 at 10.000 s.)"""
    from mltp.config import load_run
    from mltp.case_solver import CaseSolver

    axes = [parse_axis("car.brakes.balance=0.60,0.62")]
    result = run_sweep(DEMO, axes, tmp_path, model="aba", base_overrides=SMALL, plot=False)
    assert result.converged, [r["status"] for r in result.rows]
    for r in result.rows:
        with h5py.File(r["file"]) as f:
            assert f["dt"].attrs["status"] == f["aba"].attrs["status"] == "converged"
    first, second = (int(r["iterations"]) for r in result.rows)
    assert second < first / 2, (first, second)
    runs = [load_run(DEMO, [*SMALL, f"car.brakes.balance={v}"]) for v in (0.60, 0.62)]
    solver = CaseSolver(runs[0], "aba")
    alone_first, warm = solver.solve(runs[0])
    alone_second, _ = solver.solve(runs[1], warm=warm)
    for row, alone in zip(result.rows, (alone_first, alone_second)):
        assert row["lap_time_s"] == pytest.approx(alone.models["aba"].lap_time, abs=1e-6)


@pytest.mark.slow
def test_interrupted_sweep_keeps_finished_points_and_resumes(tmp_path):
    """SIGINT (Ctrl-C) once the first of 12 points is written: exit 130, the finished points' files intact
    and readable, no temporary file left; the rerun solves only the rest. (12 points at N = 200: the 11
    warm points take about 3.3 s. It failed intermittently, the sweep solving every point and exiting 0,
    while Python's handler raised KeyboardInterrupt wherever the signal came, and one raised in a
    finaliser is dropped: see `mltp.interrupt` and tests/test_interrupt.py.)"""
    import signal
    import subprocess
    import sys
    import time

    values = "car.aero.cl=" + ",".join(f"{3.0 + 0.05 * i:.2f}" for i in range(12))
    args = [str(Path(sys.executable).parent / "mltp"), "sweep", str(DEMO), "--set", values, "--nodes", "200",
            "-o", str(tmp_path)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 300
    while not list(tmp_path.glob("aero.cl=*.h5")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    output = proc.communicate(timeout=120)[0]
    assert proc.returncode == 130, output
    assert "Traceback" not in output
    done = list(tmp_path.glob("aero.cl=*.h5"))
    assert 1 <= len(done) < 12
    for path in done:
        with h5py.File(path) as f:
            assert f["dt"].attrs["status"] == "converged"
    assert not list(tmp_path.glob("*.tmp*"))
    rerun = runner.invoke(app, ["sweep", str(DEMO), "--set", values, "--nodes", "200", "-o", str(tmp_path)])
    assert rerun.exit_code == 0, rerun.output
    assert f"{12 - len(done)} solved, {len(done)} already done" in rerun.output
