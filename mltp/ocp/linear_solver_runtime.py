"""A process setting that makes IPOPT's KKT solves (MUMPS) faster, applied before the first solve.

glibc's malloc keeps the memory it frees (`mallopt(M_MMAP_MAX, 0)` and a trim threshold of 2 GiB).
MUMPS allocates its factor and work arrays anew at every factorization; above glibc's mmap threshold
they were mapped fresh each time and the kernel zeroed every page again: on the multibody at 1 m on
Mount Panorama two thirds of the CPU time of the KKT solves was system time. Measured there (10
IPOPT iterations from the 2 m level's solution, 2 cores, three runs each, medians): KKT wall 17.6 s
before, 14.2 s with this; the peak memory stayed at 1.7 GB. The arithmetic is unchanged. The whole
`benchmarks/bench_aba.py --tracks panorama` varied more than that on this machine the same hour
(216, 238 and 266 s before, 253 and 213 s with it). (casadi's OpenBLAS on one thread as well gave
12.5 s, but it changes the sums inside MUMPS, and the closed skidpad lap of the multibody then ended
in another local optimum, not the steady one.)

A user's own `MALLOC_MMAP_MAX_` is left as it is, and another C library than glibc gets nothing.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os

M_TRIM_THRESHOLD = -1  # glibc's mallopt parameter numbers (malloc.h)
M_MMAP_MAX = -4
TRIM_THRESHOLD = 2**31 - 1  # bytes of free heap top kept instead of being returned to the system

_applied: bool | None = None


def tune_process() -> bool:
    """Apply the setting (once per process); returns whether malloc now keeps freed memory."""
    global _applied
    if _applied is None:
        _applied = _keep_freed_memory()
    return _applied


def _keep_freed_memory() -> bool:
    if "MALLOC_MMAP_MAX_" in os.environ:
        return False
    name = ctypes.util.find_library("c")
    libc = ctypes.CDLL(name) if name else None
    if libc is None or not hasattr(libc, "gnu_get_libc_version") or not hasattr(libc, "mallopt"):
        return False
    return bool(libc.mallopt(M_MMAP_MAX, 0)) and bool(libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
