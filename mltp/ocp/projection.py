"""Projection of a start onto the collocation equations of a subsystem of the states.

A start mapped from the double-track (`mltp.ocp.model_mapping`) carries the planar motion well but
balances the vertical states (chassis height, pitch, roll, their rates, the suspension travels and
rates) point by point, quasi-statically: along the mesh they are not a solution of their own stiff
dynamics, and their collocation equations (paper eq. 29) hold the start's largest residuals (on the
shipped hill-climb's 2 m mesh 3.9e3, in the hairpin where the double-track slides).

With every other variable held, the collocation equations of a subset S of the states, at every
collocation point of every interval, form a square system in the values of S at the interval's own
points and at its end node (node 0 stays as given: an open sector pins it). For the vertical
subsystem that is an implicit (Radau) integration of the vertical dynamics under the given planar
motion, solved for all intervals at once by Newton's method on the exact Jacobian rows, with a
Levenberg-Marquardt safeguard (`project_states`).

The safeguard is there because a resampled start can put the damped Newton step far outside its
region of validity (a sign-alternating step in the suspension-rate rows that no step fraction
makes a descent): Levenberg-Marquardt still reaches the residual's minimum (docs/performance.md,
`mltp/ocp/projection.py`).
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


#: Levenberg-Marquardt damping (`project_states`): its first value as a fraction of the largest
#: diagonal entry of A^T A, and its factors after a step taken and after a step rejected
LM_START = 1e-3
LM_DECREASE = 5.0
LM_INCREASE = 10.0


def project_states(tr: Transcription, w: np.ndarray, p: np.ndarray, jacobian: Jacobian,
                   states: tuple[int, ...], max_iter: int = 30, tol: float = 1e-8, max_halvings: int = 8,
                   max_rejections: int = 10) -> tuple[np.ndarray, Projection]:
    """w with the variables of `states` re-solved so that their collocation equations r = 0 hold (to
    `tol`, the largest scaled residual) with every other variable of w held, on the exact Jacobian
    rows A of the subsystem. Each step is clipped to the variable bounds and taken when it lowers the
    residual's 2-norm. Damped Newton first: Newton's step A dv = -r, halved up to `max_halvings`
    times (on the demo's unresolved 7 m mesh full steps drove the residual from 43 to 6e3). Where no
    fraction of it helps, Levenberg-Marquardt (Nocedal and Wright, Numerical Optimization, 2nd ed.,
    sec. 10.3) for the remaining iterations: (A^T A + lambda I) dv = -A^T r, lambda starting at
    LM_START times the largest diagonal entry of A^T A, divided by LM_DECREASE after each step taken
    and multiplied by LM_INCREASE after each rejected one; after `max_rejections` rejections in a row
    the iteration stops where it is. Returns the iterate and how it went."""
    rows, cols = subsystem_indices(tr, states)
    lo, hi = tr.lbw[cols], tr.ubw[cols]

    def residual_at(v):
        g, J = jacobian(v, p)
        r = np.asarray(g, dtype=float).ravel()[rows]
        return (r, sp.csr_matrix(J)[rows][:, cols].tocsc()) if np.all(np.isfinite(r)) else (None, None)

    def lowers(step, norm):
        """The clipped trial point of `step` and its residual, or None where it does not lower `norm`."""
        if not np.all(np.isfinite(step)):
            return None
        trial = current.copy()
        trial[cols] = np.clip(current[cols] - step, lo, hi)
        r_trial, A_trial = residual_at(trial)
        return (trial, r_trial, A_trial) if r_trial is not None and np.linalg.norm(r_trial) < norm else None

    current = np.array(w, dtype=float)
    r, A = residual_at(current)
    if r is None:
        return current, Projection(0, np.inf, np.inf)
    before, iterations, damping = float(np.abs(r).max()), 0, 0.0
    while iterations < max_iter and np.abs(r).max() >= tol:
        norm, taken = np.linalg.norm(r), None
        if damping == 0.0:
            newton = spl.spsolve(A, r)
            for halving in range(max_halvings + 1):
                taken = lowers(0.5**halving * newton, norm)
                if taken is not None:
                    break
        if taken is None:
            normal, gradient = (A.T @ A).tocsc(), A.T @ r
            damping = damping or LM_START * float(normal.diagonal().max())
            identity = sp.identity(len(cols), format="csc")
            for _ in range(max_rejections):
                taken = lowers(spl.spsolve(normal + damping * identity, gradient), norm)
                if taken is not None:
                    damping /= LM_DECREASE
                    break
                damping *= LM_INCREASE
        if taken is None:
            break
        current, r, A = taken
        iterations += 1
    return current, Projection(iterations, before, float(np.abs(r).max()))
