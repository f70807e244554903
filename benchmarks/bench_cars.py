"""Benchmark: every shipped car on every closed circuit of ../shared/data/tracks/, closed lap,
uniform 3 m spacing, Radau degree 3; the double-track, or with --model aba the multibody (solved
after and warm-started from the double-track; the line's figures are the multibody's).

Circuits: the eight racetrack-database circuits, Berlin and Modena (centre line + widths) and the
full Mount Panorama lap (3D bounds). Prints one line per case,
BENCH model=M car=C track=T km=L nodes=N variables=NV iterations=K wall_s=W lap_s=S v_max_kmh=V
max_lat_g=G v_top_kmh=VT status=S (iterations of the fine mesh; wall_s the whole case, continuation
included; v_top_kmh the drag-limited top speed, `mltp.vehicle.scales.top_speed`)
then a Markdown table (also written to --out DIR/bench_cars_MODEL.md with the BENCH lines, and a
plot of wall time per km and lap times, bench_cars_MODEL.png). Cases run in --workers processes
side by side.
Usage: python benchmarks/bench_cars.py [--cars fsae,gt] [--tracks Monza,berlin_2018] [--workers 1]
       [--model dt|aba] [--spacing 3] [--max-wall SECONDS] [--ipopt OPTION=VALUE] [--out DIR]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "tracks"
CENTRELINES = sorted((DATA / "racetrack-database").glob("*.csv")) + sorted((DATA / "tumftm-grto").glob("*.csv"))
PANORAMA = DATA / "tumrt-3d" / "mount_panorama_bounds_3d.csv"


def track_files(folder: Path, names: set[str] | None) -> list[Path]:
    """The closed circuits as track YAML files in `folder` (imported with mltp's own importers)."""
    from mltp.track.importers import import_bounds3d_csv, import_centerline_csv, write_track_yaml
    out = []
    sources = [(p, import_centerline_csv) for p in CENTRELINES]
    if PANORAMA.is_file():
        sources.append((PANORAMA, import_bounds3d_csv))
    for path, reader in sources:
        if names and path.stem not in names:
            continue
        target = folder / f"{path.stem}.yaml"
        write_track_yaml(target, reader(path, closed=True, name=path.stem))
        out.append(target)
    return out


def run_case(car: Path, track: Path, folder: Path, spacing: float, model: str, max_wall: float,
             ipopt: dict | None = None) -> dict:
    from mltp.config import load_run
    from mltp.pipeline import solve_case
    from mltp.vehicle.scales import top_speed
    cfg = {"car": str(car), "track": str(track), "model": model,
           "mesh": {"spacing_m": spacing, "placement": "uniform", "degree": 3},
           "solver": {"max_wall_time_s": max_wall, **({"ipopt_options": ipopt} if ipopt else {})}}
    path = folder / f"run_{car.stem}_{track.stem}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    run = load_run(path)
    t0 = time.perf_counter()
    m = solve_case(run).models[model]
    wall = time.perf_counter() - t0
    ay = np.asarray(m.channels["extra/ay"].data)
    return {"model": model, "car": car.stem, "track": track.stem, "km": run.ribbon.length / 1000.0, "nodes": m.nodes,
            "variables": m.n_variables, "iterations": m.iterations, "wall_s": wall, "lap_s": m.lap_time,
            "v_max_kmh": 3.6 * float(np.max(m.channels["speed"].data)), "max_lat_g": float(np.max(np.abs(ay))) / 9.81,
            "v_top_kmh": 3.6 * top_speed(run.car), "status": m.status}


def bench_line(r: dict) -> str:
    return (f"BENCH model={r['model']} car={r['car']} track={r['track']} km={r['km']:.2f} nodes={r['nodes']} variables={r['variables']} "
            f"iterations={r['iterations']} wall_s={r['wall_s']:.1f} lap_s={r['lap_s']:.3f} "
            f"v_max_kmh={r['v_max_kmh']:.1f} max_lat_g={r['max_lat_g']:.2f} v_top_kmh={r['v_top_kmh']:.1f} "
            f"status={r['status']}")


def markdown(rows: list[dict]) -> str:
    head = "| car | track | km | nodes | variables | iterations | wall s | s/km | lap s | v max km/h | max lat g | status |"
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        lines.append(f"| {r['car']} | {r['track']} | {r['km']:.2f} | {r['nodes']} | {r['variables']} | "
                     f"{r['iterations']} | {r['wall_s']:.1f} | {r['wall_s'] / r['km']:.1f} | {r['lap_s']:.3f} | "
                     f"{r['v_max_kmh']:.1f} | {r['max_lat_g']:.2f} | {r['status']} |")
    per_km = [r["wall_s"] / r["km"] for r in rows]
    ok = sum(r["status"] == "converged" for r in rows)
    lines.append("")
    lines.append(f"{ok} of {len(rows)} converged; median wall time {statistics.median(per_km):.1f} s per km "
                 f"(max {max(per_km):.1f}).")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path, model: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cars = sorted({r["car"] for r in rows})
    tracks = sorted({r["track"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    width = 0.8 / len(cars)
    for i, car in enumerate(cars):
        sel = {r["track"]: r for r in rows if r["car"] == car}
        x = np.arange(len(tracks)) + i * width
        axes[0].bar(x, [sel[t]["wall_s"] / sel[t]["km"] if t in sel else 0 for t in tracks], width, label=car)
        axes[1].bar(x, [sel[t]["lap_s"] if t in sel and sel[t]["status"] == "converged" else 0 for t in tracks],
                    width, label=car)
    for ax, label in zip(axes, ("wall time per km of track [s/km]", "lap time [s] (converged)")):
        ax.set_xticks(np.arange(len(tracks)) + 0.4 - width / 2, tracks, rotation=45, ha="right")
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    axes[0].axhline(10.0, color="k", lw=0.8, ls="--")
    axes[1].legend(fontsize=8)
    fig.suptitle(f"mltp bench-cars: {'double-track' if model == 'dt' else 'multibody'}, closed laps")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cars", default="", help="comma-separated car file stems (default: every car in cars/)")
    ap.add_argument("--tracks", default="", help="comma-separated track file stems (default: every closed circuit)")
    ap.add_argument("--spacing", type=float, default=3.0)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--model", choices=("dt", "aba"), default="dt")
    ap.add_argument("--max-wall", type=float, default=1800.0, help="wall-time limit of each IPOPT solve [s]")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bench_cars")
    ap.add_argument("--ipopt", action="append", default=[], metavar="OPTION=VALUE",
                    help="an IPOPT option for every solve (solver.ipopt_options), repeatable")
    args = ap.parse_args()
    ipopt = {k: yaml.safe_load(v) for k, v in (item.split("=", 1) for item in args.ipopt)}
    if not DATA.is_dir():
        print(f"note: {DATA} absent: no circuits to run", file=sys.stderr)
        return 0
    cars = sorted((ROOT / "cars").glob("*.yaml"))
    if args.cars:
        by_stem = {c.stem: c for c in cars}
        cars = [by_stem[name] for name in args.cars.split(",") if name in by_stem]
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tracks = track_files(folder, set(args.tracks.split(",")) if args.tracks else None)
        cases = [(car, track) for track in tracks for car in cars]
        rows = []
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = [pool.submit(run_case, car, track, folder, args.spacing, args.model, args.max_wall, ipopt)
                       for car, track in cases]
            with (args.out / f"bench_cars_{args.model}.log").open("w") as log:
                for future in futures:
                    rows.append(future.result())
                    print(bench_line(rows[-1]), flush=True)
                    log.write(bench_line(rows[-1]) + "\n")
                    log.flush()
    table = markdown(rows)
    print(table)
    stem = f"bench_cars_{args.model}"
    (args.out / f"{stem}.md").write_text("\n".join(bench_line(r) for r in rows) + "\n\n" + table + "\n")
    plot(rows, args.out / f"{stem}.png", args.model)
    return 0 if all(r["status"] == "converged" for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
