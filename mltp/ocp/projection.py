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
motion, solved for all intervals at once by a damped Newton method on the exact Jacobian rows.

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
    S = list(states)
    node, own = tr.state_variables()
    cols = np.concatenate([own[:, :, S], node[1:, None, S]], axis=1)
    return tr.state_rows()[:, :, S].ravel(), cols.ravel()


def project_states(tr: Transcription, w: np.ndarray, p: np.ndarray, jacobian: Jacobian,
                   states: tuple[int, ...], max_iter: int = 12, tol: float = 1e-8,
                   max_halvings: int = 8) -> tuple[np.ndarray, Projection]:
    """w with the variables of `states` re-solved so that their collocation equations hold (to `tol`,
    the largest scaled residual) with every other variable of w held. Damped Newton: each step is
    clipped to the variable bounds and halved (up to `max_halvings` times) until the residual's
    2-norm decreases; without such a step the iteration stops where it is (on the demo's unresolved
    7 m mesh full steps drove the residual from 43 to 6e3). Returns the iterate and how it went."""
    rows, cols = subsystem_indices(tr, states)

    def residual_at(v):
        g, J = jacobian(v, p)
        r = np.asarray(g, dtype=float).ravel()[rows]
        return (r, J) if np.all(np.isfinite(r)) else (None, None)

    current = np.array(w, dtype=float)
    r, J = residual_at(current)
    if r is None:
        return current, Projection(0, np.inf, np.inf)
    before, iterations = float(np.abs(r).max()), 0
    while iterations < max_iter and np.abs(r).max() >= tol:
        step = spl.spsolve(sp.csr_matrix(J)[rows][:, cols].tocsc(), r)
        if not np.all(np.isfinite(step)):
            break
        norm, alpha, accepted = np.linalg.norm(r), 1.0, False
        for _ in range(max_halvings + 1):
            trial = current.copy()
            trial[cols] = np.clip(current[cols] - alpha * step, tr.lbw[cols], tr.ubw[cols])
            r_trial, J_trial = residual_at(trial)
            if r_trial is not None and np.linalg.norm(r_trial) < norm:
                current, r, J, accepted = trial, r_trial, J_trial, True
                break
            alpha *= 0.5
        if not accepted:
            break
        iterations += 1
    return current, Projection(iterations, before, float(np.abs(r).max()))
