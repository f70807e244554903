"""What a solve needs before it starts: the mesh intervals of a run and an estimate of its memory.

The estimate is the peak resident memory of `mltp solve` as a base plus a cost per mesh interval,
both read off solves of the demo at two mesh sizes (docs/performance.md): the
double-track's NLP with its KKT factors, and for the multibody the double-track it starts from plus
its own. A run whose estimate exceeds MEMORY_SHARE of the machine's memory is refused before any
array of its size is made.
"""
from __future__ import annotations

import os

from mltp.config import InputError, LoadedRun, Problem
from mltp.track.mesh import interval_count

BASE_BYTES = {"dt": 150e6, "aba": 330e6}  # interpreter, casadi, IPOPT and the compiled libraries
INTERVAL_BYTES = {"dt": 0.26e6, "aba": 0.26e6 + 0.54e6}  # per mesh interval
#: the share of the machine's memory a solve may plan to use
MEMORY_SHARE = 0.8


def mesh_intervals(run: LoadedRun) -> int:
    """N of the run's mesh (`mltp.track.mesh.interval_count`)."""
    mesh = run.settings.mesh
    return interval_count(run.ribbon.length, nodes=mesh.nodes, spacing=mesh.spacing)


def machine_memory() -> float:
    """Physical memory of this machine [bytes]."""
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def estimated_memory(intervals: int, model: str) -> float:
    return BASE_BYTES[model] + intervals * INTERVAL_BYTES[model]


def check_memory(run: LoadedRun, model: str) -> None:
    """InputError when the run's mesh needs more memory than this machine can give it."""
    n = mesh_intervals(run)
    need, have = estimated_memory(n, model), MEMORY_SHARE * machine_memory()
    if need > have:
        by_nodes = run.settings.mesh.nodes is not None
        key, value = ("mesh.nodes", n) if by_nodes else ("mesh.spacing_m", run.settings.mesh.spacing)
        most = int((have - BASE_BYTES[model]) / INTERVAL_BYTES[model])
        raise InputError([Problem(source=str(run.config_path), key=key, value=value,
                                  expected=f"a mesh this machine can hold: {n:,} intervals need about "
                                           f"{need / 2**30:,.1f} GiB for the {model} model, "
                                           f"{MEMORY_SHARE:.0%} of its memory is {have / 2**30:.1f} GiB "
                                           f"(at most about {most:,} intervals)")])
