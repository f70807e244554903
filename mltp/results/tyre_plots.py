"""A picture of a tyre's Magic Formula: pure lateral and longitudinal force against slip at several
loads, the camber's effect on the lateral force, and the combined-slip force envelope at the
nominal load (`mltp tyre plot`). Writes one PNG and never prints.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure

from mltp.atomic import replacing
from mltp.results.plots import DPI, STYLE
from mltp.vehicle.tyre_curves import LOAD_SHARES, forces
from mltp.vehicle.tyre_params import MagicFormula

FIGSIZE = (12.0, 8.0)  # [in]
SLIP_ANGLE_MAX = np.radians(15.0)
SLIP_RATIO_MAX = 0.3
CAMBERS_DEG = (-4.0, -2.0, 0.0, 2.0)
#: slip angles [deg] of the combined-slip curves, each swept over the slip ratios
COMBINED_ANGLES_DEG = (0.0, 2.0, 4.0, 6.0, 8.0)


def tyre_figure(mf: MagicFormula, title: str) -> Figure:
    fig = Figure(figsize=FIGSIZE)
    axes = fig.subplots(2, 2)
    alpha = np.linspace(-SLIP_ANGLE_MAX, SLIP_ANGLE_MAX, 301)
    kappa = np.linspace(-SLIP_RATIO_MAX, SLIP_RATIO_MAX, 301)
    fz0 = mf.Fz0 * mf.LFZO
    zero = np.zeros_like(alpha)
    for share in LOAD_SHARES:
        fz = np.full_like(alpha, share * fz0)
        axes[0, 0].plot(np.degrees(alpha), forces(mf, fz, zero, alpha, zero)[1], label=f"{share * fz0:,.0f} N")
        axes[0, 1].plot(kappa, forces(mf, fz, kappa, zero, zero)[0], label=f"{share * fz0:,.0f} N")
    for camber in CAMBERS_DEG:
        fy = forces(mf, np.full_like(alpha, fz0), zero, alpha, np.full_like(alpha, np.radians(camber)))[1]
        axes[1, 0].plot(np.degrees(alpha), fy, label=f"camber {camber:+.0f} deg")
    for angle in COMBINED_ANGLES_DEG:
        fx, fy = forces(mf, np.full_like(kappa, fz0), kappa, np.full_like(kappa, np.radians(angle)), zero)
        axes[1, 1].plot(fx, fy, label=f"alpha {angle:.0f} deg")
    labels = (("slip angle alpha [deg]", "F_y [N]", "pure lateral slip, zero camber"),
              ("slip ratio kappa [-]", "F_x [N]", "pure longitudinal slip, zero camber"),
              ("slip angle alpha [deg]", "F_y [N]", f"camber at F_z0 = {fz0:,.0f} N"),
              ("F_x [N]", "F_y [N]", f"combined slip at F_z0, kappa from {-SLIP_RATIO_MAX} to {SLIP_RATIO_MAX}"))
    for ax, (x, y, what) in zip(axes.ravel(), labels):
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(what)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_tyre(mf: MagicFormula, title: str, out: Path) -> Path:
    """Write `tyre_figure` to `out` (PNG, atomically); returns the path."""
    out = Path(out)
    with rc_context(STYLE), replacing(out, suffix=".png") as tmp:
        tyre_figure(mf, title).savefig(tmp, dpi=DPI, format="png")
    return out
