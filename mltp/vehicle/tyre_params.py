"""Coefficients of the Magic Formula steady-state force model (Pacejka, Tire and Vehicle Dynamics,
3rd ed., sec. 4.3.2), named as in a TYDEX property file (.tir) but in the book's case (pCx1 for
PCX1, LMUX for LMUX).

Two versions share the coefficients: "61" (MF 6.1: camber through sin(gamma), the camber
stiffness K_y,gamma0 and the inflation-pressure terms) and "52" (MF 5.2: camber gamma itself
through the shifts pHy3 and pVy3). Every coefficient defaults to its neutral value: shifts,
pressure terms and variations 0, scaling factors lambda 1, the cornering-stiffness shape pKy4 2,
so that a car YAML's short coefficient block is the same model with the other coefficients zero
(and the slip angle itself in place of its tangent, `slip_tangent`).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

VERSIONS = ("61", "52")
SIDES = ("symmetric", "left", "right")


@dataclass(frozen=True)
class MagicFormula:
    Fz0: float  # nominal load F_z0 (FNOMIN) [N]
    version: str = "52"
    p: float = 0.0  # inflation pressure (INFLPRES) [Pa]
    p0: float = 0.0  # nominal pressure (NOMPRES) [Pa]; 0: no pressure dependence
    side: str = "symmetric"  # the side the coefficients were fitted for (TYRESIDE): left, right, symmetric
    iso_angles: bool = False  # slip and inclination angles of ISO 8855, opposite ours (`mltp.vehicle.tyre`)
    slip_tangent: bool = True  # the formulas take tan(alpha) (the book, a .tir file); False: alpha (the YAML block)
    # longitudinal, pure slip (4.E9-4.E18)
    pCx1: float = 1.6
    pDx1: float = 1.0
    pDx2: float = 0.0
    pDx3: float = 0.0
    pEx1: float = 0.0
    pEx2: float = 0.0
    pEx3: float = 0.0
    pEx4: float = 0.0
    pKx1: float = 20.0
    pKx2: float = 0.0
    pKx3: float = 0.0
    pHx1: float = 0.0
    pHx2: float = 0.0
    pVx1: float = 0.0
    pVx2: float = 0.0
    ppx1: float = 0.0
    ppx2: float = 0.0
    ppx3: float = 0.0
    ppx4: float = 0.0
    # lateral, pure slip (4.E19-4.E30)
    pCy1: float = 1.3
    pDy1: float = 1.0
    pDy2: float = 0.0
    pDy3: float = 0.0
    pEy1: float = 0.0
    pEy2: float = 0.0
    pEy3: float = 0.0
    pEy4: float = 0.0
    pEy5: float = 0.0
    pKy1: float = 20.0
    pKy2: float = 2.0
    pKy3: float = 0.0
    pKy4: float = 2.0
    pKy5: float = 0.0
    pKy6: float = 0.0
    pKy7: float = 0.0
    pHy1: float = 0.0
    pHy2: float = 0.0
    pHy3: float = 0.0
    pVy1: float = 0.0
    pVy2: float = 0.0
    pVy3: float = 0.0
    pVy4: float = 0.0
    ppy1: float = 0.0
    ppy2: float = 0.0
    ppy3: float = 0.0
    ppy4: float = 0.0
    ppy5: float = 0.0
    # combined slip (4.E50-4.E67)
    rBx1: float = 0.0
    rBx2: float = 0.0
    rBx3: float = 0.0
    rCx1: float = 1.0
    rEx1: float = 0.0
    rEx2: float = 0.0
    rHx1: float = 0.0
    rBy1: float = 0.0
    rBy2: float = 0.0
    rBy3: float = 0.0
    rBy4: float = 0.0
    rCy1: float = 1.0
    rEy1: float = 0.0
    rEy2: float = 0.0
    rHy1: float = 0.0
    rHy2: float = 0.0
    rVy1: float = 0.0
    rVy2: float = 0.0
    rVy3: float = 0.0
    rVy4: float = 0.0
    rVy5: float = 0.0
    rVy6: float = 0.0
    # scaling factors lambda (4.E7-4.E8)
    LFZO: float = 1.0
    LCX: float = 1.0
    LMUX: float = 1.0
    LEX: float = 1.0
    LKX: float = 1.0
    LHX: float = 1.0
    LVX: float = 1.0
    LGAX: float = 1.0
    LCY: float = 1.0
    LMUY: float = 1.0
    LEY: float = 1.0
    LKY: float = 1.0
    LKYC: float = 1.0
    LHY: float = 1.0
    LVY: float = 1.0
    LGAY: float = 1.0
    LXAL: float = 1.0
    LYKA: float = 1.0
    LVYKA: float = 1.0

    def __post_init__(self):
        if self.version not in VERSIONS:
            raise ValueError(f"Magic Formula version {self.version!r}: expected one of {VERSIONS}")
        if self.side not in SIDES:
            raise ValueError(f"tyre side {self.side!r}: expected one of {SIDES}")


#: the coefficient names (everything but the load, version and pressures)
COEFFICIENTS = tuple(f.name for f in fields(MagicFormula) if f.name not in ("Fz0", "version", "p", "p0", "side", "iso_angles", "slip_tangent"))
