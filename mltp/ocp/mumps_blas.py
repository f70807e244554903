"""MUMPS's dense kernels on scipy's OpenBLAS instead of the OpenBLAS that casadi ships.

casadi's wheel carries OpenBLAS 0.3.24 built for one target only, CORE2 (SSE3, no AVX or FMA), and
MUMPS, IPOPT's linear solver, does its frontal-matrix updates with it. scipy's wheel carries an
OpenBLAS built for every target of its platform (DYNAMIC_ARCH), its symbols prefixed `scipy_`.
`route()` compiles a shim once (`mltp.ocp.compiled.compile_library`, cached) that defines MUMPS's
level-3 and level-2 routines under their Fortran names and forwards each call to scipy's; it loads
the shim into the process's global symbol scope and then loads casadi's MUMPS library itself, whose
undefined BLAS symbols the dynamic linker resolves in that scope first. The order matters: casadi
opens its IPOPT plugin with RTLD_DEEPBIND, which would search the plugin's own dependencies
(casadi's OpenBLAS) first; MUMPS loaded beforehand is bound already, and the plugin reuses it.
The other BLAS and LAPACK routines MUMPS and IPOPT call stay casadi's (routing MUMPS's level-1
calls too made no difference).

Measured on the hill-climb's 1 m multibody NLP, 24 IPOPT iterations from a fixed start (an AMD EPYC
where scipy's OpenBLAS runs its SkylakeX kernels; this machine is noisy, so several runs each, one
after the other): KKT solves 48.3, 64.2 and 51.2 s routed against 65.0, 54.4, 66.7 and 60.8 s
with casadi's (medians 51.2 against 63.0 s); with scipy's on two threads 46.0 s. The iterates
differ in their last bits (another summation order), the same optimum.

`MLTP_MUMPS_BLAS=casadi` keeps casadi's. Without a C compiler, off Linux, with a scipy whose
OpenBLAS lacks the routines, or once MUMPS has been loaded (a solve already ran in this process),
nothing is routed.
"""
from __future__ import annotations

import ctypes
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import scipy

from mltp.ocp.compiled import cache_dir, compile_library

#: the BLAS routines of MUMPS's factorization and solve that go to scipy's OpenBLAS, with their
#: Fortran arguments (pointers, then the hidden lengths of the character arguments, passed through)
ROUTINES = {
    "dgemm": "const char*, const char*, const int*, const int*, const int*, const double*, const double*, "
             "const int*, const double*, const int*, const double*, double*, const int*, size_t, size_t",
    "dgemmt": "const char*, const char*, const char*, const int*, const int*, const double*, const double*, "
              "const int*, const double*, const int*, const double*, double*, const int*, size_t, size_t, size_t",
    "dtrsm": "const char*, const char*, const char*, const char*, const int*, const int*, const double*, "
             "const double*, const int*, double*, const int*, size_t, size_t, size_t, size_t",
    "dgemv": "const char*, const int*, const int*, const double*, const double*, const int*, const double*, "
             "const int*, const double*, double*, const int*, size_t",
}

ENV = "MLTP_MUMPS_BLAS"


def shim_source() -> str:
    """C source of the shim: each routine forwards to scipy_<name>_ and counts its calls."""
    lines = ["#include <stddef.h>", "static unsigned long long calls;",
             "unsigned long long mltp_blas_calls(void) { return calls; }"]
    for name, signature in ROUTINES.items():
        types = [t.strip() for t in signature.split(",")]
        params = ", ".join(f"{t} a{i}" for i, t in enumerate(types))
        args = ", ".join(f"a{i}" for i in range(len(types)))
        lines += [f"extern void scipy_{name}_({signature});",
                  f"void {name}_({params}) {{ calls++; scipy_{name}_({args}); }}"]
    return "\n".join(lines) + "\n"


def scipy_openblas() -> tuple[Path, ctypes.CDLL] | None:
    """scipy's bundled OpenBLAS (its path and the loaded library) if it exports every routine of
    ROUTINES under its `scipy_` names."""
    folder = Path(scipy.__file__).resolve().parent.parent / "scipy.libs"
    for path in sorted(folder.glob("libscipy_openblas*.so*")):
        lib = ctypes.CDLL(str(path))
        if all(hasattr(lib, f"scipy_{name}_") for name in ROUTINES):
            return path, lib
    return None


def casadi_mumps() -> Path | None:
    found = sorted(Path(ca.__file__).parent.glob("libcoinmumps.so.*"))
    return found[0] if found else None


def _mumps_loaded() -> bool:
    maps = Path("/proc/self/maps")
    return maps.is_file() and "libcoinmumps" in maps.read_text()


_shim: ctypes.CDLL | None = None


def route() -> str | None:
    """Route MUMPS's dense kernels to scipy's OpenBLAS (before the first solve; `tune_process` calls
    it once per process), on one thread unless OPENBLAS_NUM_THREADS says otherwise. Returns the OpenBLAS core scipy's
    library runs (e.g. "SkylakeX"), or None where nothing was routed."""
    global _shim
    if os.environ.get(ENV) == "casadi" or os.uname().sysname != "Linux" or _mumps_loaded():
        return None
    found, mumps = scipy_openblas(), casadi_mumps()
    if found is None or mumps is None:
        return None
    blas, lib = found
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        source = Path(tmp, "mltp_mumps_blas.c")
        source.write_text(shim_source())
        try:
            shim = compile_library("mltp_mumps_blas", source,
                                   (f"-L{blas.parent}", f"-l:{blas.name}", f"-Wl,-rpath,{blas.parent}"))
        except (OSError, subprocess.CalledProcessError):
            return None
    if shim is None:
        return None
    _shim = ctypes.CDLL(str(shim), mode=ctypes.RTLD_GLOBAL)
    _shim.mltp_blas_calls.restype = ctypes.c_ulonglong
    ctypes.CDLL(str(mumps))
    if "OPENBLAS_NUM_THREADS" not in os.environ:
        lib.scipy_openblas_set_num_threads(1)
    lib.scipy_openblas_get_corename.restype = ctypes.c_char_p
    return lib.scipy_openblas_get_corename().decode()


def calls() -> int | None:
    """How many calls of ROUTINES went through the shim so far; None where nothing was routed."""
    return None if _shim is None else int(_shim.mltp_blas_calls())
