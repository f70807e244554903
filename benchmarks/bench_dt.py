"""Benchmark: the double-track on 2 km 3D sectors at the paper's density (about 1.3 m per node).

Tracks: the shipped hill-climb, and the Mount Panorama sector s = 2000-4000 m imported from
../shared/data/tracks/tumrt-3d/ (skipped with a note when the shared data is absent).
Prints one line per case:
BENCH model=dt track=NAME nodes=N variables=NV constraints=NG iterations=K wall_s=T status=S
plus where the time went (IPOPT's own timers of the function evaluations).
Usage: python benchmarks/bench_dt.py [--spacing 1.3] [--repeat 1]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

from mltp.config import load_run
from mltp.pipeline import solve_case
from sectors import PANORAMA, panorama_sector

ROOT = Path(__file__).resolve().parents[1]


def config_for(track: Path, folder: Path, spacing: float) -> Path:
    cfg = {"car": str(ROOT / "cars" / "fsae.yaml"), "track": str(track), "model": "dt",
           "mesh": {"spacing_m": spacing, "placement": "uniform"}, "start": {"speed_mps": 15.0}}
    path = folder / f"bench_{track.stem}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spacing", type=float, default=1.3)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tracks = [ROOT / "tracks" / "hillclimb.yaml"]
        panorama = panorama_sector(folder)
        if panorama is not None:
            tracks.append(panorama)
        else:
            print(f"note: {PANORAMA} absent, Mount Panorama skipped", file=sys.stderr)
        failed = False
        for track in tracks:
            run = load_run(config_for(track, folder, args.spacing))
            walls = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                m = solve_case(run).models["dt"]
                walls.append(time.perf_counter() - t0)
            a = m.attrs
            print(f"BENCH model=dt track={run.ribbon.name} nodes={m.nodes} variables={m.n_variables} "
                  f"constraints={m.n_constraints} iterations={m.iterations} wall_s={statistics.median(walls):.1f} "
                  f"status={m.status} lap_time_s={m.lap_time:.3f}")
            evals = sum(a.get(f"time_nlp_{k}_s", 0.0) for k in ("f", "g", "grad_f", "jac_g", "hess_l"))
            print(f"  time: solve {m.solve_wall_s:.1f} s, of which function/derivative evaluations {evals:.1f} s "
                  f"(jac_g {a.get('time_nlp_jac_g_s', 0):.1f}, hess_l {a.get('time_nlp_hess_l_s', 0):.1f}); "
                  f"the rest is the linear solver (MUMPS) and IPOPT", flush=True)
            failed |= m.status != "converged"
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
