"""Where an NLP iterate violates its constraints: each row of g named by its place on the track.

The rows of a `Transcription` come in blocks (`Transcription.row_counts`): per interval, each
collocation point's state rows and algebraic rows (then, for Legendre, the continuity rows); per
node, the along-track position, the lateral position, the algebraic rows and the model's path
constraints; last, a closed lap's periodicity rows. `worst_rows` names the largest violations so that
a failed solve can say where along the track it stopped short (DESIGN.md sec. 1.1: exit code 1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mltp.ocp.transcription import Transcription


@dataclass(frozen=True)
class RowViolation:
    s: float  # arc length of the row's node or interval start [m]
    kind: str  # "collocation", "algebraic", "continuity", "position", "track edge", "path", "periodic"
    name: str  # the state, algebraic variable or path constraint of the row
    violation: float  # distance of g from [lbg, ubg], in the NLP's scaled units


def row_labels(tr: Transcription) -> tuple[np.ndarray, list[str], list[str]]:
    """For every row of g: its arc length, kind and name."""
    m = tr.model
    nx, nz, N, d = m.nx, m.nz, tr.N, tr.colloc.degree
    n_int, n_node, n_periodic = tr.row_counts()
    point_kinds = ["collocation"] * nx + ["algebraic"] * nz
    point_names = list(m.state_names) + list(m.alg_names)
    int_kinds = point_kinds * d + ([] if tr.colloc.ends_at_one else ["continuity"] * nx)
    int_names = point_names * d + ([] if tr.colloc.ends_at_one else list(m.state_names))
    path_names = [f"path {i}" for i in range(m.n_path)]
    node_kinds = ["position", "track edge"] + ["algebraic"] * nz + ["path"] * m.n_path
    node_names = ["s", "n"] + list(m.alg_names) + path_names
    s = tr.frames.s
    arc = np.concatenate([np.repeat(s[:-1], n_int), np.repeat(s, n_node), np.full(n_periodic, s[-1])])
    periodic_names = [name for name, keep in zip(m.state_names, m.periodic) if keep]
    if m.lateral_periodic and n_periodic:
        periodic_names.append("n")
    kinds = int_kinds * N + node_kinds * (N + 1) + ["periodic"] * n_periodic
    names = int_names * N + node_names * (N + 1) + periodic_names[:n_periodic]
    return arc, kinds, names


def violations(tr: Transcription, g: np.ndarray) -> np.ndarray:
    """Distance of each row of g from its bounds [lbg, ubg] (zero where it holds)."""
    return np.maximum(np.maximum(tr.lbg - g, g - tr.ubg), 0.0)


def worst_rows(tr: Transcription, g: np.ndarray, count: int = 3) -> list[RowViolation]:
    """The `count` largest violations of g, largest first, each at a different arc length."""
    viol = violations(tr, g)
    arc, kinds, names = row_labels(tr)
    out: list[RowViolation] = []
    seen: set[float] = set()
    for i in np.argsort(-viol, kind="stable"):
        if viol[i] <= 0.0 or len(out) == count:
            break
        if float(arc[i]) in seen:
            continue
        seen.add(float(arc[i]))
        out.append(RowViolation(float(arc[i]), kinds[i], names[i], float(viol[i])))
    return out
