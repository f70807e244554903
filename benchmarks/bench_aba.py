"""Benchmark: the multibody (ABA) model on the 2 km 3D sectors, warm-started from the double-track
and cold (from the quasi-static centre-line guess), next to the double-track itself.

Prints one line per solve:
BENCH model=aba track=NAME nodes=N variables=NV constraints=NG iterations=K wall_s=T status=S
(`start=warm` includes the double-track solve, the mapping and the multibody's mesh ladder, listed as
nodes:iterations per coarse mesh, so its wall_s is the whole case's and the dt line is part of it;
`start=cold` is the multibody alone, on the configured mesh only),
with the final mesh's solve time `final_s`, the part of it in function/derivative evaluations
`eval_s`, and the part in the KKT solves `kkt_s` (MUMPS's factorizations and back-solves, from
IPOPT's timing statistics of the final mesh's last try); the rest is IPOPT's own vector algebra.
`factorizations` counts that solve's KKT factorizations: one per iteration, more where IPOPT's
inertia correction (Waechter and Biegler 2006, sec. 3.1) refactors with a Hessian regularisation
after a first try without (on the hill-climb's 1 m mesh 77 for 42 iterations).
The default spacing, 1.0 m, is the paper's density: its multibody NLP had 156,000 variables on a
2 km sector; ours has 75 per node (24 states at a node and at 2 own Radau points, 2 controls, h),
so 2,000 nodes. `--project-start` sets `solver.project_multibody_start` (`mltp.strategy.stage.start_vector`).
`--set KEY=VALUE` overrides a run setting as `mltp solve --set` does (an IPOPT option:
`--set solver.ipopt_options.corrector_type=affine`), to compare it in the same hour against a run
without it.
Usage: python benchmarks/bench_aba.py [--spacing 1.0] [--starts warm,cold] [--tracks hillclimb,panorama]
[--project-start] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import dataclasses
import re
import sys
import tempfile
import time
from pathlib import Path

import yaml

from mltp.config import load_run
from mltp.ocp.collocation import collocation
from mltp.ocp.warmstart import cold_trajectory
from mltp.pipeline import build_multibody, setup_vector, solve_case
from mltp.strategy.continuation import mesh_frames
from mltp.strategy.stage import solve_stage
from mltp.results.h5io import write_result
from sectors import panorama_sector

ROOT = Path(__file__).resolve().parents[1]


#: IPOPT's function and derivative evaluations (casadi's t_wall_nlp_* statistics); the rest is MUMPS and IPOPT
EVALUATIONS = ("f", "g", "grad_f", "jac_g", "hess_l")


#: IPOPT's timing statistics: the wall time of its linear-system solves (factorizations included)
KKT_WALL = re.compile(r"StdAugSystemSolverMultiSolve\.*:.*wall:\s*([0-9.]+)\)")

#: IPOPT's log at print level 6: the factorizations one iteration's step needed
TRIAL_FACTORIZATIONS = re.compile(r"Number of trial factorizations performed:\s*(\d+)")

#: the IPOPT log's print level: 6 is the lowest that reports the trial factorizations
LOG_LEVEL = 6


def kkt_fields(log: Path) -> str:
    """` kkt_s=T factorizations=F` from the IPOPT log `log` (the last solve written to it: the final
    mesh), leaving out what the log does not have."""
    text = log.read_text(errors="replace") if log.is_file() else ""
    found = KKT_WALL.findall(text)
    trials = TRIAL_FACTORIZATIONS.findall(text)
    return (f" kkt_s={float(found[-1]):.1f}" if found else "") + \
        (f" factorizations={sum(map(int, trials))}" if trials else "")


def with_ipopt_log(run, log: Path):
    """`run` with IPOPT writing its log and timing statistics to `log`: file options, which a run
    config may not set (`mltp.config.ipopt_whitelist`), given here to the solver settings directly."""
    solver = run.settings.solver
    options = {**solver.extra_options, "output_file": str(log), "file_print_level": LOG_LEVEL,
               "print_timing_statistics": "yes"}
    settings = dataclasses.replace(run.settings, solver=dataclasses.replace(solver, extra_options=options))
    return dataclasses.replace(run, settings=settings)


def _line(model, name, m, wall, start, kkt=""):
    a = m.attrs
    evals = sum(a.get(f"time_nlp_{k}_s", 0.0) for k in EVALUATIONS)
    print(f"BENCH model={model} track={name} nodes={m.nodes} variables={m.n_variables} "
          f"constraints={m.n_constraints} iterations={m.iterations} wall_s={wall:.1f} status={m.status} "
          f"start={start} lap_time_s={m.lap_time:.3f} final_s={a.get('stage_wall_s', float('nan')):.1f} "
          f"eval_s={evals:.1f}{kkt}{_ladder(a)}{_multipliers(a)}", flush=True)


def _progress(stage: str, info) -> None:
    """Every 25th IPOPT iteration of each stage (double-track, ladder levels, final mesh) on stderr:
    a 1 m solve runs for minutes."""
    if info.iteration % 25 == 0:
        print(f"  {stage}: iteration {info.iteration}, objective {info.objective:.4f}, "
              f"inf_pr {info.inf_pr:.1e}, {info.elapsed_s:.0f} s", file=sys.stderr, flush=True)


def _multipliers(attrs) -> str:
    """The final mesh's start multipliers (see `mltp.strategy.stage.start_multipliers`)."""
    if "start_multipliers" not in attrs:
        return ""
    return f" multipliers={attrs['start_multipliers']} multiplier_ratio={attrs['start_multiplier_ratio']:.3g}"


def _ladder(attrs) -> str:
    """The multibody's coarse meshes, as nodes:iterations (see `mltp.strategy.continuation.multibody_start`)."""
    if "ladder_nodes" not in attrs:
        return ""
    steps = ",".join(f"{n}:{k}" for n, k in zip(attrs["ladder_nodes"], attrs["ladder_iterations"]))
    return f" ladder={steps} ladder_status={attrs['ladder_status']}"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spacing", type=float, default=1.0)
    ap.add_argument("--starts", default="warm", help="warm (from the double-track), cold (from the centre-line "
                    "guess), or both: warm,cold")
    ap.add_argument("--tracks", default="hillclimb,panorama")
    ap.add_argument("--results", type=Path, default=None, help="folder for the HDF5 results")
    ap.add_argument("--project-start", action="store_true", help="project the multibody's mapped and resampled "
                    "starts (solver.project_multibody_start)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a run setting as `mltp solve --set` does, repeatable "
                    "(e.g. solver.ipopt_options.corrector_type=affine)")
    args = ap.parse_args()
    starts = set(args.starts.split(","))
    if not starts or not starts <= {"warm", "cold"}:
        ap.error(f"--starts: expected warm, cold or warm,cold, got {args.starts!r}")
    failed = False
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tracks = {"hillclimb": ROOT / "tracks" / "hillclimb.yaml"}
        panorama = panorama_sector(folder)
        if panorama is not None:
            tracks["panorama"] = panorama
        for key in args.tracks.split(","):
            if key not in tracks:
                print(f"note: track {key} unavailable, skipped", file=sys.stderr)
                continue
            log = folder / f"{key}_ipopt.txt"  # each solve rewrites it: it ends with the last one's statistics
            cfg = {"car": str(ROOT / "cars" / "fsae.yaml"), "track": str(tracks[key]), "model": "aba",
                   "mesh": {"spacing_m": args.spacing, "placement": "uniform"}, "start": {"speed_mps": 15.0},
                   "solver": {"project_multibody_start": args.project_start}}
            path = folder / f"{key}.yaml"
            path.write_text(yaml.safe_dump(cfg))
            run = with_ipopt_log(load_run(path, overrides=args.set), log)
            if "warm" in starts:
                t0 = time.perf_counter()
                result = solve_case(run, model="aba", progress=_progress)
                wall = time.perf_counter() - t0
                _line("dt", run.ribbon.name, result.models["dt"], result.models["dt"].solve_wall_s, "cold")
                _line("aba", run.ribbon.name, result.models["aba"], wall, "warm", kkt_fields(log))
                if args.results is not None:
                    write_result(args.results / f"{key}_aba.h5", result)
                failed |= not result.converged
            if "cold" in starts:
                aba = build_multibody(run)
                frames = mesh_frames(run)
                col = collocation(run.settings.mesh.scheme, run.settings.mesh.degree)
                t0 = time.perf_counter()
                guess = cold_trajectory(aba, run.car, frames, col, run.settings.start.speed)
                stage = solve_stage(aba, run.car, frames, run.settings, guess, setup_vector(run.car), "aba", _progress)
                wall = time.perf_counter() - t0
                evals = sum(stage.out.timings.get(f"nlp_{k}", 0.0) for k in EVALUATIONS)
                print(f"BENCH model=aba track={run.ribbon.name} nodes={stage.tr.N + 1} variables="
                      f"{stage.tr.n_variables} constraints={stage.tr.n_constraints} iterations="
                      f"{stage.out.iterations} wall_s={wall:.1f} status={stage.out.status} start=cold "
                      f"lap_time_s={float(stage.traj.h.sum()):.3f} final_s={stage.out.wall_s:.1f} "
                      f"eval_s={evals:.1f}{kkt_fields(log)}", flush=True)
                failed |= not stage.out.converged
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
