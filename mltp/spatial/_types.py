"""Coercion of inputs to casadi types, shared by the spatial kernels.

Kernels accept casadi SX, MX or DM, or anything numpy can turn into an array (floats, lists,
ndarrays). Non-casadi input becomes a DM, so the kernels always return casadi matrices of the
widest type among their arguments (DM mixes with SX or MX).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def as_casadi(x):
    """Return x unchanged if it is a casadi matrix, else as a DM (column vector for 1-D input)."""
    if isinstance(x, CASADI_TYPES):
        return x
    return ca.DM(np.asarray(x, dtype=float))
