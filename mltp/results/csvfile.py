"""CSV tables, written atomically (`mltp.atomic`)."""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Iterable, Sequence

from mltp.atomic import replacing


def _cell(value) -> str:
    if isinstance(value, (float, int)) and not isinstance(value, bool):
        return f"{value:.9g}"
    return str(value)


def write_csv(out: str | Path, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write `header` and `rows` (numbers in %.9g, anything else as text) to `out`."""
    out = Path(out)
    with replacing(out) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows([_cell(v) for v in row] for row in rows)
    return out
