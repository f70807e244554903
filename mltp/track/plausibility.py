"""Checks that a ribbon is a road a car could be on: no grade or banking steeper than a road has,
and no two parts of it that overlap in plan view at the same height (a flat figure-eight; a crossing on a
bridge, with the clearance of one, is a road).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from mltp.track.ribbon import Ribbon

#: the steepest grade accepted, rise per horizontal run (the steepest public roads are about 0.35)
MAX_GRADE = 0.5
#: the steepest banking accepted [deg] (the steepest banked ovals are about 31 deg, velodromes 45)
MAX_BANK_DEG = 45.0
#: vertical distance between two parts of the road that cross in plan view, below which they meet [m]
BRIDGE_CLEARANCE_M = 2.0
#: sampling of the checks, as a share of the narrowest width of the track
SAMPLE_SHARE = 0.5


def problems(ribbon: Ribbon) -> list[str]:
    """What makes the ribbon implausible, each as an "expected ..." phrase; empty when nothing."""
    width = ribbon.frames(np.linspace(0.0, ribbon.length, 201))
    narrowest = float(np.min(width.width_left + width.width_right))
    n = int(np.clip(np.ceil(ribbon.length / (SAMPLE_SHARE * narrowest)), 200, 200_000))
    fr = ribbon.frames(np.linspace(0.0, ribbon.length, n + 1))
    found = []
    tangent = fr.rotation[:, :, 0]
    grade = np.abs(tangent[:, 2]) / np.maximum(np.hypot(tangent[:, 0], tangent[:, 1]), 1e-12)
    worst = int(np.argmax(grade))
    if grade[worst] > MAX_GRADE:
        found.append(f"grades of at most {100 * MAX_GRADE:.0f} % (the centre line climbs {100 * grade[worst]:.0f} % "
                     f"at s = {fr.s[worst]:.1f} m)")
    lateral = fr.rotation[:, :, 1]
    bank = np.degrees(np.arcsin(np.clip(np.abs(lateral[:, 2]), 0.0, 1.0)))
    steepest = int(np.argmax(bank))
    if bank[steepest] > MAX_BANK_DEG:
        found.append(f"banking of at most {MAX_BANK_DEG:g} deg (the road leans {bank[steepest]:.0f} deg at "
                     f"s = {fr.s[steepest]:.1f} m)")
    crossing = _self_overlap(fr, ribbon.length, ribbon.closed)
    if crossing is not None:
        a, b = crossing
        found.append(f"a road that does not run into itself (at s = {a:.1f} m and s = {b:.1f} m its surfaces overlap "
                     f"in plan view less than {BRIDGE_CLEARANCE_M:g} m apart in height)")
    return found


def _self_overlap(fr, length: float, closed: bool) -> tuple[float, float] | None:
    """Arc lengths of two points of the road whose surfaces overlap in plan view within the
    bridge clearance, far apart along the road (more than twice the sum of their widths)."""
    xy = fr.origin[:, :2]
    half = 0.5 * (fr.width_left + fr.width_right)
    pairs = cKDTree(xy).query_pairs(r=2.0 * float(np.max(half)), output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    ds = np.abs(fr.s[i] - fr.s[j])
    if closed:
        ds = np.minimum(ds, length - ds)
    reach = half[i] + half[j]
    close = (np.linalg.norm(xy[i] - xy[j], axis=1) < reach) & (ds > 2.0 * reach) \
        & (np.abs(fr.origin[i, 2] - fr.origin[j, 2]) < BRIDGE_CLEARANCE_M)
    if not np.any(close):
        return None
    k = int(np.argmax(close))
    return float(fr.s[i[k]]), float(fr.s[j[k]])
