"""Newton projection of a start onto the collocation equations of a subsystem of the states.

A start mapped from the double-track (`mltp.ocp.model_mapping`) carries the planar motion well but
balances the vertical states (chassis height, pitch, roll, their rates, the suspension travels and
rates) point by point, quasi-statically: along the mesh they are not a solution of their own stiff
dynamics, and their collocation equations (paper eq. 29) hold the start's largest residuals (on the
shipped hill-climb's 2 m mesh 3.9e3, in the hairpin where the double-track slides).

With every other variable held, the collocation equations of a subset S of the states, at every
collocation point of every interval, form a square system in the values of S at the interval's own
points and at its end node (node 0 stays as given: an open sector pins it). For the vertical
subsystem that is an implicit (Radau) integration of the vertical dynamics under the given planar
motion, solved for all intervals at once by Newton's method on the exact Jacobian rows.

Measured with the projection of `VehicleModel.vertical_states` (IPOPT from the projected start),
the 2 m multibody level from the mapped 1 m double-track: on the hill-climb the start's largest
residual fell from 3.9e3 to 13 and IPOPT took 36 iterations (45 s) instead of 110, to the same
objective (50.347826); on Mount Panorama s = 2000-4000 m 27 instead of 34, but to another optimum
of that coarse mesh (46.468696 against 46.468348, a drift through the Esses), which made the 1 m
mesh slower (see `mltp.pipeline.start_vector`, where it is a setting, off by default). Other
subsets, same problems: the wheel states alone (travels and rates) left the chassis rows at 3.9e3
and took 139 iterations on the hill-climb; heave and wheels (no pitch, roll) 89 on Panorama; the
vertical states and the wheel speeds 36 on Panorama, into the same drift. The double-track's wheel
speeds, projected on the 1 m hill-climb's start from its 4 m mesh: 181 iterations instead of 132.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl

from mltp.ocp.transcription import Transcription

#: (w, p) -> (g, dg/dw as a scipy sparse matrix): the transcription's residuals and exact Jacobian
Jacobian = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, sp.spmatrix]]


@dataclass(frozen=True)
class Projection:
    """How a projection went: Newton iterations, the subsystem's largest residual before and after."""

    iterations: int
    residual_before: float
    residual_after: float


def subsystem_indices(tr: Transcription, states: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the square subsystem: the collocation (and, for Legendre, continuity) rows of
    `states` in every interval, and the variables of `states` at each interval's own collocation
    points and its end node."""
    nx, nz, N, col = tr.model.nx, tr.model.nz, tr.N, tr.colloc
    d = col.degree
    dc = d - 1 if col.ends_at_one else d
    n_int = d * (nx + nz) + (0 if col.ends_at_one else nx)
    S = np.asarray(states, dtype=int)
    k = np.arange(N)[:, None, None]
    row_offsets = np.arange(d) * (nx + nz)
    if not col.ends_at_one:
        row_offsets = np.append(row_offsets, d * (nx + nz))  # continuity into node k+1
    rows = k * n_int + row_offsets[None, :, None] + S[None, None, :]
    own = tr.slices["xc"].start + k * (nx * dc) + np.arange(dc)[None, :, None] * nx + S[None, None, :]
    node = tr.slices["x"].start + (k + 1) * nx + S[None, None, :]
    return rows.ravel(), np.concatenate([own, node], axis=1).ravel()


def project_states(tr: Transcription, w: np.ndarray, p: np.ndarray, jacobian: Jacobian,
                   states: tuple[int, ...], max_iter: int = 12, tol: float = 1e-8) -> tuple[np.ndarray, Projection]:
    """w with the variables of `states` re-solved so that their collocation equations hold (to `tol`,
    in the scaled residuals) with every other variable of w held; Newton steps are clipped to the
    variable bounds, and the iterate with the smallest residual is returned (the start itself when
    no step improves it, e.g. a singular subsystem)."""
    rows, cols = subsystem_indices(tr, states)
    best, w_best = np.inf, w
    before, iterations = None, 0
    current = np.array(w, dtype=float)
    for it in range(max_iter + 1):
        g, J = jacobian(current, p)
        r = np.asarray(g, dtype=float).ravel()[rows]
        residual = float(np.abs(r).max()) if np.all(np.isfinite(r)) else np.inf
        if before is None:
            before = residual
        if residual < best:
            best, w_best, iterations = residual, current.copy(), it
        if residual < tol or it == max_iter or not np.isfinite(residual):
            break
        A = sp.csr_matrix(J)[rows][:, cols].tocsc()
        step = spl.spsolve(A, r)
        if not np.all(np.isfinite(step)):
            break
        current = current.copy()
        current[cols] = np.clip(current[cols] - step, tr.lbw[cols], tr.ubw[cols])
    return w_best, Projection(iterations, before, best)
