"""Sweep benchmark: a 5 x 3 double-track sweep on the short sector (brake balance x aero balance)
against 15 cold solves of the same points, for 1 and 2 local workers.

    BENCH sweep=5x3 workers=W points=15 wall_s=T cold_total_s=T0 ratio=R

T: the sweep's wall time (one NLP per worker, warm starts along the snake order, files written);
T0: the sum of 15 independent `solve_case` calls (each builds its NLP and starts cold).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from mltp.config import load_run
from mltp.pipeline import solve_case
from mltp.sweeps import parse_axis, plan, run_sweep

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "demo.yaml"
AXES = ["car.brakes.balance=0.50:0.70:5", "car.aero.balance=0.40,0.45,0.50"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=40)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    base = [f"mesh.nodes={args.nodes}", "mesh.spacing_m=null"]
    axes = [parse_axis(a) for a in AXES]

    cold_total, cold_converged = 0.0, 0
    for point in plan(axes):
        run = load_run(CONFIG, [*base, *point.overrides(axes)])
        t0 = time.perf_counter()
        cold_converged += solve_case(run).converged
        cold_total += time.perf_counter() - t0
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            result = run_sweep(CONFIG, axes, Path(out), base_overrides=base, workers=workers, plot=False)
            wall = time.perf_counter() - t0
        converged = sum(r["status"] == "converged" for r in result.rows)
        print(f"BENCH sweep=5x3 workers={workers} points={len(result.rows)} wall_s={wall:.2f} "
              f"cold_total_s={cold_total:.2f} ratio={wall / cold_total:.3f} converged={converged} "
              f"cold_converged={cold_converged} nodes={args.nodes + 1}")


if __name__ == "__main__":
    main()
