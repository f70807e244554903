"""Benchmark: where the multibody's sector time differs from the double-track's, by stiffening the
multibody's compliances one at a time (issue 28, item 3).

Each variant is the multibody of the run config's car with some compliances made stiffer by
STIFFENING (the springs and the tyres' radial stiffness; their dampers by its square root, so each
mode keeps its damping ratio):
- multibody: the car as given;
- stiff suspension: springs x STIFFENING, the travel (and with it roll, pitch, the kinematic camber
  and toe change, and the load transfer's lag) shrunk by as much;
- stiff tyres: the tyres' radial stiffness x STIFFENING (their deflection and loaded-radius change);
- stiff both: the two together, the nearest this model comes to the double-track's rigid body;
- fixed camber and toe: the uprights keep their design-position angles at every travel
  (`car.suspension.camber_toe_from_travel=false`), the kinematic camber and toe change removed.
The double-track of the same run is the reference. `--sector panorama` puts the config's car and
settings on the Mount Panorama sector (`sectors.panorama_sector`) instead of the config's track;
`--set KEY=VALUE` overrides a run setting as `mltp solve --set` does (e.g. mesh.spacing_m=1.0).
Prints, per variant,
BENCH variant=V track=T nodes=N variables=NV iterations=K wall_s=W lap_s=S vs_dt_pct=D status=S
then a Markdown table; `--results DIR` writes each variant's HDF5 result there (for `mltp plot`).
Usage: python benchmarks/bench_decomposition.py [CONFIG] [--nodes N] [--stiffening 10]
[--sector panorama] [--set KEY=VALUE ...] [--variants multibody,stiff_tyres] [--results DIR]
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import yaml

from mltp.config import load_run
from mltp.pipeline import solve_case
from mltp.results.h5io import write_result
from sectors import panorama_sector

ROOT = Path(__file__).resolve().parents[1]

#: how much stiffer a stiffened compliance is: its natural frequency rises by the square root
STIFFENING = 10.0


def variants(car_file: Path, factor: float) -> dict[str, list[str]]:
    """The `--set` overrides of each variant, from the car file's own rates."""
    suspension = yaml.safe_load(car_file.read_text())["suspension"]
    springs = []
    for axle in ("front", "rear"):
        springs += [f"car.suspension.{axle}.spring_rate_Npm={suspension[axle]['spring_rate_Npm'] * factor!r}",
                    f"car.suspension.{axle}.damping_Nspm={suspension[axle]['damping_Nspm'] * math.sqrt(factor)!r}"]
    tyres = [f"car.suspension.tyre_radial_stiffness_Npm={suspension['tyre_radial_stiffness_Npm'] * factor!r}",
             f"car.suspension.tyre_radial_damping_Nspm={suspension['tyre_radial_damping_Nspm'] * math.sqrt(factor)!r}"]
    return {"multibody": [], "stiff suspension": springs, "stiff tyres": tyres, "stiff both": springs + tyres,
            "fixed camber and toe": ["car.suspension.camber_toe_from_travel=false"]}


def sector_config(config: Path, folder: Path) -> Path:
    """A copy of `config` on the Mount Panorama sector, its car path made absolute."""
    track = panorama_sector(folder)
    if track is None:
        raise SystemExit("the Mount Panorama data is absent (../shared/data/tracks/tumrt-3d/)")
    cfg = yaml.safe_load(config.read_text())
    cfg["car"] = str((config.parent / cfg["car"]).resolve())
    cfg["track"] = str(track)
    path = folder / f"{config.stem}_panorama.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("config", nargs="?", type=Path, default=ROOT / "configs" / "demo.yaml")
    ap.add_argument("--nodes", type=int, default=None, help="mesh intervals (default: the config's mesh)")
    ap.add_argument("--stiffening", type=float, default=STIFFENING)
    ap.add_argument("--sector", choices=("panorama",), default=None, help="the track instead of the config's")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a run setting, repeatable")
    ap.add_argument("--variants", default=None, help="comma-separated subset, e.g. multibody,stiff_tyres")
    ap.add_argument("--results", type=Path, default=None, help="folder for each variant's HDF5 result")
    args = ap.parse_args()
    base = ([f"mesh.nodes={args.nodes}", "mesh.spacing_m=null"] if args.nodes else []) + args.set
    with tempfile.TemporaryDirectory() as tmp:
        config = sector_config(args.config, Path(tmp)) if args.sector else args.config
        run = load_run(config, base)
        chosen = variants(Path(run.car_source), args.stiffening)
        if args.variants:
            keys = [v.replace("_", " ") for v in args.variants.split(",")]
            unknown = [k for k in keys if k not in chosen]
            if unknown:
                ap.error(f"--variants: unknown {unknown}; expected some of {[k.replace(' ', '_') for k in chosen]}")
            chosen = {k: chosen[k] for k in keys}
        rows, dt_lap, failed = [], None, False
        for name, overrides in chosen.items():
            case = load_run(config, base + overrides)
            t0 = time.perf_counter()
            result = solve_case(case, model="aba")
            wall = time.perf_counter() - t0
            dt, aba = result.models["dt"], result.models["aba"]
            if dt_lap is None:
                dt_lap = dt.lap_time
                rows.append(("double-track", dt.nodes, dt.n_variables, dt.iterations, dt.solve_wall_s, dt.lap_time,
                             0.0, dt.status))
            share = 100.0 * (aba.lap_time - dt_lap) / dt_lap
            rows.append((name, aba.nodes, aba.n_variables, aba.iterations, wall, aba.lap_time, share, aba.status))
            failed |= not result.converged
            if args.results is not None:
                write_result(args.results / f"{run.ribbon.name}_{name.replace(' ', '_')}.h5", result)
            print(f"BENCH variant={name.replace(' ', '_')} track={run.ribbon.name} nodes={aba.nodes} "
                  f"variables={aba.n_variables} iterations={aba.iterations} wall_s={wall:.1f} "
                  f"lap_s={aba.lap_time:.6f} vs_dt_pct={share:+.3f} status={aba.status}", flush=True)
    print("\n| variant | nodes | variables | iterations | wall s | sector s | against the double-track | status |")
    print("|---|---|---|---|---|---|---|---|")
    for name, nodes, nv, its, wall, lap, share, status in rows:
        print(f"| {name} | {nodes} | {nv} | {its} | {wall:.1f} | {lap:.6f} | {share:+.3f} % | {status} |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
