"""Force curves of a tyre on a grid of loads, cambers, slip ratios and slip angles (combined slip:
every slip ratio with every slip angle), for `mltp tyre curves` and `mltp tyre plot`.

Angles as in `mltp.vehicle.tyre`: tan(alpha) = -v_sy / |v_cx| (Pacejka's), camber > 0 with the
wheel top leaning to +y; the forces are the tyre's on a left wheel.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mltp.vehicle import tyre
from mltp.vehicle.tyre_params import MagicFormula

#: the CSV's columns, in order
COLUMNS = ("fz_N", "camber_rad", "slip_ratio", "slip_angle_rad", "fx_N", "fy_N")
#: default grid: loads as multiples of the nominal load, cambers [rad], slip ratios, slip angles [rad]
LOAD_SHARES = (0.25, 0.5, 1.0, 1.5, 2.0)
CAMBERS = tuple(np.radians((-4.0, -2.0, 0.0, 2.0)))
SLIP_RATIOS = tuple(np.linspace(-0.3, 0.3, 25))
SLIP_ANGLES = tuple(np.radians(np.linspace(-12.0, 12.0, 25)))


@dataclass(frozen=True)
class Grid:
    loads: tuple[float, ...]  # [N]
    cambers: tuple[float, ...]  # [rad]
    slip_ratios: tuple[float, ...]
    slip_angles: tuple[float, ...]  # [rad]


def default_grid(mf: MagicFormula) -> Grid:
    return Grid(tuple(share * mf.Fz0 * mf.LFZO for share in LOAD_SHARES), CAMBERS, SLIP_RATIOS, SLIP_ANGLES)


def forces(mf: MagicFormula, fz, kappa, alpha, gamma) -> tuple[np.ndarray, np.ndarray]:
    """(Fx, Fy) of a left wheel, elementwise over numpy arrays of equal shape."""
    shape = np.shape(fz)
    args = [np.asarray(v, float).reshape(-1, 1) for v in (fz, kappa, alpha, gamma)]
    fx, fy = tyre.wheel_forces(mf, *args, left=True)
    return np.asarray(fx, float).reshape(shape), np.asarray(fy, float).reshape(shape)


def curves(mf: MagicFormula, grid: Grid) -> np.ndarray:
    """The rows of COLUMNS: every load x camber x slip ratio x slip angle of `grid`."""
    fz, gamma, kappa, alpha = (a.ravel() for a in np.meshgrid(grid.loads, grid.cambers, grid.slip_ratios,
                                                               grid.slip_angles, indexing="ij"))
    fx, fy = forces(mf, fz, kappa, alpha, gamma)
    return np.column_stack([fz, gamma, kappa, alpha, fx, fy])
