"""Process settings that make IPOPT's KKT solves (MUMPS) faster, applied once before the first solve.

- glibc's malloc keeps the memory it frees (`mallopt(M_MMAP_MAX, 0)` and a trim threshold of
  2 GiB). MUMPS allocates its factor and work arrays anew at every factorization; above glibc's
  mmap threshold they were mapped fresh each time and the kernel zeroed every page again: on the
  multibody at 1 m on Mount Panorama two thirds of the CPU time of the KKT solves was system time.
- casadi's own OpenBLAS (which MUMPS calls; numpy has its own) runs on one thread. The fronts of
  the collocation KKT matrices are a few hundred rows, too small for a second thread to pay.
- MUMPS's dense kernels run on scipy's OpenBLAS, built for this CPU, instead of casadi's, built
  for CORE2 (`mltp.ocp.mumps_blas`).

Each setting shortens the KKT solves without raising the peak memory (docs/performance.md,
`mltp/ocp/linear_solver_runtime.py`). One thread changes the order of the sums inside MUMPS, hence the last bits of every iterate: a
solve whose path is that sensitive (the closed skidpad lap of the multibody before the restoration
stop of `mltp.ocp.solver.PRIMAL_MAX_RESTO_ITER`) may end elsewhere.

A variable the user set (`OPENBLAS_NUM_THREADS`, glibc's `MALLOC_MMAP_MAX_`) is left as it is;
another C library than glibc, or a casadi without its own OpenBLAS, leaves that part out.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
from pathlib import Path

import casadi as ca

from mltp.ocp.mumps_blas import route

M_TRIM_THRESHOLD = -1  # glibc's mallopt parameter numbers (malloc.h)
M_MMAP_MAX = -4
TRIM_THRESHOLD = 2**31 - 1  # bytes of free heap top kept instead of being returned to the system

_applied: dict | None = None


def tune_process() -> dict:
    """Apply the settings (once per process); returns what holds: {"malloc_keeps_memory": bool,
    "openblas_threads": int, or None where casadi has no OpenBLAS of its own, "mumps_blas": the
    OpenBLAS core of MUMPS's dense kernels where they run on scipy's, else None}."""
    global _applied
    if _applied is None:
        _applied = {"malloc_keeps_memory": _keep_freed_memory(), "openblas_threads": _openblas_threads(),
                    "mumps_blas": route()}
    return dict(_applied)


def _keep_freed_memory() -> bool:
    if "MALLOC_MMAP_MAX_" in os.environ:
        return False
    name = ctypes.util.find_library("c")
    libc = ctypes.CDLL(name) if name else None
    if libc is None or not hasattr(libc, "gnu_get_libc_version") or not hasattr(libc, "mallopt"):
        return False
    return bool(libc.mallopt(M_MMAP_MAX, 0)) and bool(libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def casadi_openblas() -> ctypes.CDLL | None:
    """The OpenBLAS shipped in casadi's package folder (MUMPS's BLAS), or None."""
    found = sorted(Path(ca.__file__).parent.glob("libcasadi-tp-openblas.so*"))
    if not found:
        return None
    lib = ctypes.CDLL(str(found[0]))
    return lib if hasattr(lib, "openblas_set_num_threads") else None


def _openblas_threads() -> int | None:
    lib = casadi_openblas()
    if lib is None:
        return None
    if "OPENBLAS_NUM_THREADS" not in os.environ:
        lib.openblas_set_num_threads(1)
    return int(lib.openblas_get_num_threads())
