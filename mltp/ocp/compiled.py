"""Ahead-of-time compilation of the small per-block derivative Functions, with a disk cache.

The block Jacobians and Hessians (`mltp.ocp.derivatives`) are generated as C by casadi, compiled
once with the system C compiler and loaded with `casadi.external`; evaluated over a 1,500-interval
mesh they run about 4x faster than casadi's SX virtual machine. The shared object is cached under
`$MLTP_CACHE` (default `~/.cache/mltp`) by the SHA-256 of the generated source, so the compile cost
(a few seconds) is paid once per car and model. Without a C compiler the SX Function is returned.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

COMPILE_FLAGS = ("-O1", "-fPIC", "-shared")


def cache_dir() -> Path:
    return Path(os.environ.get("MLTP_CACHE", Path.home() / ".cache" / "mltp"))


def compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


def compile_function(fn: ca.Function) -> ca.Function:
    """`fn` as a compiled external Function (same inputs and outputs), or `fn` itself if no compiler."""
    cc = compiler()
    if cc is None:
        return fn
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        gen = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
        gen.add(fn)
        gen.generate(tmp + os.sep)
        source = Path(tmp, f"{fn.name()}.c")
        digest = hashlib.sha256(source.read_bytes() + " ".join(COMPILE_FLAGS).encode()).hexdigest()[:24]
        library = folder / f"{fn.name()}_{digest}.so"
        if not library.exists():
            partial = Path(tmp, library.name)
            subprocess.run([cc, *COMPILE_FLAGS, str(source), "-o", str(partial), "-lm"], check=True,
                           capture_output=True)
            os.replace(partial, library)  # atomic: a concurrent process sees all or nothing
    return ca.external(fn.name(), str(library))
