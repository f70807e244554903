"""Road patches: the ribbon's surface around a point of the mesh, as polynomials in arc length.

The multibody tyre contact evaluates the road where each wheel is, on a surface fixed in space, so
that the road does no work on the car (issue: an energy-true contact). The ribbon surface is
p(s, n) = c(s) + n y_s(s) (`mltp.track.ribbon`). Around a reference arc length s_r a patch holds
c(s_r + r u) and y_s(s_r + r u) for u in [-1, 1] as polynomials of degree PATCH_DEGREE in u,
interpolating the ribbon at the Chebyshev points of the first kind (within a factor of about 2 of
the best uniform fit). Every point of the mesh carries its own patch, each an accurate piece of the
same surface, so the contact geometry depends on where the wheel is and not on which point of the
mesh asks.

The reach r covers the wheels: the car's reach (its longest CoM-to-axle distance plus a wheel
radius, with a margin) divided by 1 - w |omega_z|, the factor by which arc length on the centre line
outruns arc length at the inside edge (w its width) of a bend.

A tangent patch (reach 1, c(s_r) + u x_s, y_s) is the road frame's plane: the contact the paper
uses (sec. 2.3), kept to measure what the plane's motion does.

Layout (PATCH_SIZE): reach [m], then c's coefficients (3 rows of PATCH_DEGREE + 1, ascending
powers of u), then y_s's.
"""
from __future__ import annotations

import numpy as np

PATCH_DEGREE = 6
PATCH_SIZE = 1 + 6 * (PATCH_DEGREE + 1)
#: the reach's margin over the wheels' farthest distance from the reference point
REACH_MARGIN = 1.25
#: the smallest 1 - w |omega_z| the reach is divided by (an edge folding over itself is refused
#: by the track check long before)
MIN_EDGE_STRETCH = 0.25

_U = np.cos(np.pi * (np.arange(PATCH_DEGREE + 1) + 0.5) / (PATCH_DEGREE + 1))  # Chebyshev points
_VANDERMONDE_INV = np.linalg.inv(np.vander(_U, PATCH_DEGREE + 1, increasing=True))


def patch_reach(car_reach: float, kappa: np.ndarray, width_left: np.ndarray, width_right: np.ndarray) -> np.ndarray:
    """Reach of the patches at points of geodesic curvature kappa (left turns positive)."""
    inside = np.where(kappa > 0.0, width_left, width_right)
    stretch = np.clip(1.0 - inside * np.abs(kappa), MIN_EDGE_STRETCH, 1.0)
    return REACH_MARGIN * car_reach / stretch


def surface_patches(surface, s: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """(len(s), PATCH_SIZE) patches of the ribbon surface `surface` (s -> (c (n, 3), y_s (n, 3)))."""
    s, reach = np.asarray(s, float), np.asarray(reach, float)
    samples = s[:, None] + reach[:, None] * _U[None, :]
    c, y = surface(samples.ravel())
    shape = (len(s), PATCH_DEGREE + 1, 3)
    c_coef = np.einsum("ij,mjk->mki", _VANDERMONDE_INV, c.reshape(shape))
    y_coef = np.einsum("ij,mjk->mki", _VANDERMONDE_INV, y.reshape(shape))
    return np.hstack([reach[:, None], c_coef.reshape(len(s), -1), y_coef.reshape(len(s), -1)])


def tangent_patches(origin: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """(n, PATCH_SIZE) the road planes of frames (origin (n, 3), R_gs (n, 3, 3)) as patches."""
    n = len(origin)
    c_coef = np.zeros((n, 3, PATCH_DEGREE + 1))
    y_coef = np.zeros((n, 3, PATCH_DEGREE + 1))
    c_coef[:, :, 0], c_coef[:, :, 1] = origin, rotation[:, :, 0]
    y_coef[:, :, 0] = rotation[:, :, 1]
    return np.hstack([np.ones((n, 1)), c_coef.reshape(n, -1), y_coef.reshape(n, -1)])
