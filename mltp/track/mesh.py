"""Placement of the mesh nodes s_0 = 0 < s_1 < ... < s_N = length along a ribbon (DESIGN.md sec. 4).

"uniform": s_k = k L / N.
"curvature": nodes equidistributed under the density

    rho(s) = 1 + curvature_weight * kappa_bar(s) / mean(kappa_bar),

where kappa_bar is |geodesic curvature| smoothed by a Gaussian of standard deviation two mean node
spacings (so that the density changes over several intervals and neighbouring intervals have
similar lengths). With F(s) = int_0^s rho / int_0^L rho, the nodes are s_k = F^-1(k / N)
(inverse-CDF equidistribution), so the local spacing is proportional to 1 / rho. On a closed lap
node N lies at s = L, the same place as node 0; the smoothing then wraps round the start line.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.ndimage import gaussian_filter1d

from mltp.track.ribbon import Ribbon

PLACEMENTS = ("uniform", "curvature")
_GRID_STEP = 0.5  # [m] finest step of the curvature grid
_GRID_PER_INTERVAL = 20  # at least this many curvature samples per mesh interval
_SMOOTHING_INTERVALS = 2.0  # Gaussian standard deviation, in mean node spacings


def interval_count(length: float, *, nodes: int | None = None, spacing: float | None = None) -> int:
    """N of a mesh of `length` [m]: `nodes`, or ceil(length / spacing) (the mean spacing at most `spacing`)."""
    if nodes is not None:
        if int(nodes) != nodes or nodes < 1:
            raise ValueError(f"place_nodes: nodes must be a positive integer, got {nodes}")
        return int(nodes)
    if not spacing > 0.0:
        raise ValueError(f"place_nodes: spacing must be positive, got {spacing}")
    return max(1, math.ceil(length / spacing))


def place_nodes(ribbon: Ribbon, *, nodes: int | None = None, spacing: float | None = None,
                placement: str = "uniform", curvature_weight: float = 0.5) -> np.ndarray:
    """N + 1 node arc lengths from 0 to ribbon.length; give exactly one of nodes (= N) or spacing.

    With `spacing` [m], N = ceil(length / spacing) (the mean spacing is at most `spacing`).
    """
    if (nodes is None) == (spacing is None):
        raise ValueError("place_nodes: give exactly one of nodes or spacing")
    if placement not in PLACEMENTS:
        raise ValueError(f"place_nodes: placement must be one of {PLACEMENTS}, got {placement!r}")
    if curvature_weight < 0.0:
        raise ValueError(f"place_nodes: curvature_weight must be >= 0, got {curvature_weight}")
    length = ribbon.length
    n = interval_count(length, nodes=nodes, spacing=spacing)
    uniform = np.linspace(0.0, length, n + 1)
    if placement == "uniform" or curvature_weight == 0.0:
        return uniform
    n_grid = max(math.ceil(length / _GRID_STEP), _GRID_PER_INTERVAL * n)
    grid = np.linspace(0.0, length, n_grid + 1)
    step = length / n_grid
    sigma = _SMOOTHING_INTERVALS * (length / n) / step
    if ribbon.closed:  # periodic grid without the repeated end point, wrapped by the filter
        kappa = gaussian_filter1d(np.abs(ribbon.curvature(grid[:-1])), sigma, mode="wrap")
        kappa = np.append(kappa, kappa[0])
    else:
        kappa = gaussian_filter1d(np.abs(ribbon.curvature(grid)), sigma, mode="nearest")
    mean_kappa = float(np.mean(kappa))
    if mean_kappa == 0.0:
        return uniform
    density = 1.0 + curvature_weight * kappa / mean_kappa
    cdf = cumulative_trapezoid(density, grid, initial=0.0)
    s = np.interp(np.linspace(0.0, cdf[-1], n + 1), cdf, grid)
    s[0], s[-1] = 0.0, length
    return s
