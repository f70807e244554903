"""CSV tables written atomically: a temporary file in the destination folder, then a rename, so
that a crash or Ctrl-C never leaves a half-written table under the final name."""
from __future__ import annotations

import csv
import os
import tempfile
from pathlib import Path
from typing import Iterable, Sequence


def _cell(value) -> str:
    if isinstance(value, (float, int)) and not isinstance(value, bool):
        return f"{value:.9g}"
    return str(value)


def write_csv(out: str | Path, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write `header` and `rows` (numbers in %.9g, anything else as text) to `out`."""
    out = Path(out)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows([_cell(v) for v in row] for row in rows)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
