"""Ahead-of-time compilation of the small per-block Functions, with a disk cache.

The block residuals, Jacobians and Hessians (`mltp.ocp.derivatives`) are generated as C by casadi,
compiled once with the system C compiler and loaded with `casadi.external`, because compiled
code evaluates them several times faster than casadi's SX virtual machine (docs/performance.md,
`mltp/ocp/compiled.py`). The shared object is cached under
`$MLTP_CACHE` (default `~/.cache/mltp`) by the SHA-256 of the generated source, the flags and the
host CPU, so the compile cost (seconds for the double-track, 1-2 minutes for the multibody's
collocation-point Hessian) is paid once per car and model. Without a C compiler the SX Function is
returned.
"""
from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

#: -O2 for the host's instruction set (FMA, AVX): the fastest evaluation for a compile time that is
#: paid once per car (against -O1 and -O3: docs/performance.md, `mltp/ocp/compiled.py`)
HOST_FLAGS = ("-O2", "-march=native")
#: for a compiler that cannot name the host's CPU (the probe below fails)
PORTABLE_FLAGS = ("-O1",)
LINK_FLAGS = ("-fPIC", "-shared")


def cache_dir() -> Path:
    return Path(os.environ.get("MLTP_CACHE", Path.home() / ".cache" / "mltp"))


def compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


@functools.lru_cache(maxsize=None)
def compile_flags(cc: str) -> tuple[tuple[str, ...], str]:
    """The optimisation flags for `cc` and the host signature they depend on: `-march=native` code may
    not run on another CPU that shares the cache (a Dask cluster's common home directory), so the
    target options gcc resolves for this host go into the cache key."""
    probe = subprocess.run([cc, "-march=native", "-Q", "--help=target"], capture_output=True, text=True)
    if probe.returncode != 0:
        return PORTABLE_FLAGS, ""
    return HOST_FLAGS, probe.stdout


def compile_library(name: str, source: Path, libraries: tuple[str, ...] = ()) -> Path | None:
    """The shared object built from the C file `source` with this host's flags and linked against
    `libraries` (linker arguments) and libm, cached under `cache_dir()` by the SHA-256 of the source,
    the flags, the host and `libraries`; None without a C compiler. The build is moved into place
    atomically: a concurrent process sees all or nothing."""
    cc = compiler()
    if cc is None:
        return None
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    flags, host = compile_flags(cc)
    key = source.read_bytes() + " ".join(flags + LINK_FLAGS).encode() + host.encode() + " ".join(libraries).encode()
    library = folder / f"{name}_{hashlib.sha256(key).hexdigest()[:24]}.so"
    if not verified(library):
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            partial = Path(tmp, library.name)
            subprocess.run([cc, *flags, *LINK_FLAGS, str(source), "-o", str(partial), *libraries, "-lm"],
                           check=True, capture_output=True)
            digest = Path(tmp, "digest")
            digest.write_text(_digest(partial))
            os.replace(digest, _digest_path(library))
            os.replace(partial, library)
    return library


def _digest_path(library: Path) -> Path:
    return library.with_name(library.name + ".sha256")


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def verified(library: Path) -> bool:
    """Whether `library` is the one this cache built: its SHA-256 equals the one recorded beside it
    when it was compiled (a library without that record, or changed since, is built again)."""
    record = _digest_path(library)
    if not library.is_file() or not record.is_file():
        return False
    return record.read_text().strip() == _digest(library)


def _source(fn: ca.Function, reverse: bool, folder: str) -> Path:
    """The C source of `fn` (and with `reverse` its first-order reverse derivative, casadi's `adj1_`
    naming, which `casadi.external` finds) written into `folder`."""
    gen = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
    gen.add(fn)
    if reverse:
        gen.add(fn.reverse(1))
    gen.generate(folder + os.sep)
    return Path(folder, f"{fn.name()}.c")


def compile_function(fn: ca.Function, reverse: bool = False) -> ca.Function:
    """`fn` as a compiled external Function (same inputs and outputs), or `fn` itself if no compiler.
    With `reverse`, its first-order reverse derivative is compiled into the same library, so that the
    external can be differentiated once."""
    return compile_all([(fn, reverse)])[0]


def compile_all(functions: list[tuple[ca.Function, bool]], workers: int | None = None) -> list[ca.Function]:
    """The external Functions of (Function, reverse) pairs (the Functions themselves without a
    compiler): the sources are generated one after the other, the missing libraries compiled side
    by side, `workers` at a time (default: one per CPU)."""
    if compiler() is None:
        return [fn for fn, _ in functions]
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        sources = []
        for i, (fn, reverse) in enumerate(functions):
            sub = Path(tmp, str(i))
            sub.mkdir()
            sources.append((fn.name(), _source(fn, reverse, str(sub))))
        with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            libraries = list(pool.map(lambda item: compile_library(*item), sources))
    return [ca.external(fn.name(), str(lib)) for (fn, _), lib in zip(functions, libraries)]
