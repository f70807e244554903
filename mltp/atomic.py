"""Files written atomically, with the permissions any other tool would give them.

`replacing(path)` yields a temporary path in the destination folder; when the block ends without an
exception the file gets the mode the umask leaves of 0666 (or, with `keep_mode`, the mode of the
file it replaces) and is renamed over `path` in one step; on an exception it is removed. A crash
or Ctrl-C therefore never leaves a half-written file under the final name.
"""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def replacing(path: str | Path, suffix: str = ".tmp", keep_mode: bool = False) -> Iterator[Path]:
    """A temporary file beside `path` that becomes `path` when the block succeeds."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        mode = path.stat().st_mode & 0o777 if keep_mode and path.exists() else 0o666 & ~_umask()
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
