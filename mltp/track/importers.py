"""Track files: CSV importers, the track YAML layout, and the ribbon built from a track dict.

Track YAML layout (shipped tracks and importer output; SI units, suffixes name them):

    name: hillclimb
    closed: false
    description: "how it was generated / where the data came from (with licence)"
    smoothing: {spacing_m: 2.0, strength: 1.0}   # optional; Ribbon.from_samples resample_spacing, smoothing
    centerline:
      x_m: [...]
      y_m: [...]
      z_m: [...]            # optional, default zeros
      bank_rad: [...]       # optional, default zeros; roll of {S} about x_s, positive raises the left edge
      width_left_m: [...]
      width_right_m: [...]

Lists are written in flow style; lengths are rounded to 1 mm and angles to 1e-5 rad.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import yaml

from mltp.atomic import replacing
from mltp.track.ribbon import Ribbon, TrackError

LENGTH_DECIMALS = 3  # 1 mm
ANGLE_DECIMALS = 5  # 1e-5 rad
CENTERLINE_COLUMNS = ("x_m", "y_m", "w_tr_right_m", "w_tr_left_m")
CENTERLINE_OPTIONAL = ("z_m", "bank_rad")
BOUNDS3D_COLUMNS = ("right_bound_x", "right_bound_y", "right_bound_z",
                    "left_bound_x", "left_bound_y", "left_bound_z")
MIN_ROWS = 4


# ------------------------------------------------------------------------------- track dicts
def track_to_dict(*, name: str, closed: bool, description: str, x, y, width_left, width_right,
                  z=None, bank=None, smoothing: dict | None = None) -> dict:
    """The track dict of the YAML layout above, with values rounded (mm, 1e-5 rad).

    `smoothing` holds `spacing_m` and/or `strength`; z and bank are omitted when not given.
    """
    def lengths(a):
        return [round(float(v), LENGTH_DECIMALS) for v in np.asarray(a, float).ravel()]

    centerline = {"x_m": lengths(x), "y_m": lengths(y)}
    if z is not None:
        centerline["z_m"] = lengths(z)
    if bank is not None:
        centerline["bank_rad"] = [round(float(v), ANGLE_DECIMALS) for v in np.asarray(bank, float).ravel()]
    centerline["width_left_m"] = lengths(width_left)
    centerline["width_right_m"] = lengths(width_right)
    data = {"name": name, "closed": bool(closed), "description": description}
    if smoothing:
        data["smoothing"] = {k: float(v) for k, v in smoothing.items()}
    data["centerline"] = centerline
    return data


class _TrackDumper(yaml.SafeDumper):
    """Block-style mappings with flow-style lists (one list of numbers per line block)."""


_TrackDumper.add_representer(
    list, lambda dumper, value: dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=True))


def write_track_yaml(path, data: dict) -> None:
    """Write a track dict (see `track_to_dict`) to `path` in the YAML layout, atomically."""
    text = yaml.dump(data, Dumper=_TrackDumper, sort_keys=False, default_flow_style=False, width=100)
    with replacing(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def read_track_yaml(path) -> dict:
    """Load a track YAML file into a dict (no validation; `ribbon_from_track_dict` checks it)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise TrackError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise TrackError(f"{path}: expected a mapping at the top level")
    return data


def ribbon_from_track_dict(d: dict) -> Ribbon:
    """Build (and check) the Ribbon of a track dict in the YAML layout."""
    name = d.get("name", "<unnamed>")
    for key in ("closed", "centerline"):
        if key not in d:
            raise TrackError(f"track '{name}': missing key '{key}'")
    cl = d["centerline"]
    for key in ("x_m", "y_m", "width_left_m", "width_right_m"):
        if key not in cl:
            raise TrackError(f"track '{name}': missing key 'centerline.{key}'")
    n = len(cl["x_m"])
    zeros = [0.0] * n
    options = {}
    smoothing = d.get("smoothing") or {}
    unknown = set(smoothing) - {"spacing_m", "strength"}
    if unknown:
        raise TrackError(f"track '{name}': unknown key(s) in 'smoothing': {', '.join(sorted(unknown))} "
                         f"(allowed: spacing_m, strength)")
    if "spacing_m" in smoothing:
        options["resample_spacing"] = float(smoothing["spacing_m"])
    if "strength" in smoothing:
        options["smoothing"] = float(smoothing["strength"])
    return Ribbon.from_samples(cl["x_m"], cl["y_m"], cl.get("z_m", zeros), cl.get("bank_rad", zeros),
                               cl["width_left_m"], cl["width_right_m"], closed=bool(d["closed"]),
                               name=str(name), **options)


# ----------------------------------------------------------------------------------- CSV input
#: the largest track CSV read (a 1 m centre line of 100 km is about 6 MB)
MAX_CSV_BYTES = 256 * 2**20

def _read_csv_columns(path: Path, required, optional=()) -> dict[str, np.ndarray]:
    """Numeric columns of a CSV file whose first non-empty line is the header (optionally after '#')."""
    try:
        if path.stat().st_size > MAX_CSV_BYTES:
            raise TrackError(f"{path}: larger than {MAX_CSV_BYTES // 2**20} MiB; expected a track CSV")
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise TrackError(f"{path}: cannot read: {exc}") from exc
    except UnicodeDecodeError:
        raise TrackError(f"{path}: not a text file (not UTF-8); expected a CSV of numbers") from None
    rows = [(i + 1, line) for i, line in enumerate(lines) if line.strip()]
    if not rows:
        raise TrackError(f"{path}: empty file")
    header_line, header = rows[0]
    header = [c.strip() for c in next(csv.reader([header.lstrip().lstrip("#")]))]
    missing = [c for c in required if c not in header]
    if missing:
        raise TrackError(f"{path}: missing column(s) {', '.join(missing)} (header on line {header_line}: "
                         f"{', '.join(header)}; required: {', '.join(required)})")
    wanted = [c for c in (*required, *optional) if c in header]
    index = {c: header.index(c) for c in wanted}
    body = rows[1:]
    if len(body) < MIN_ROWS:
        raise TrackError(f"{path}: {len(body)} data row(s); at least {MIN_ROWS} are needed")
    out = {c: np.empty(len(body)) for c in wanted}
    for r, (line_no, line) in enumerate(body):
        cells = next(csv.reader([line]))
        for c, j in index.items():
            try:
                value = float(cells[j])
            except (IndexError, ValueError):
                cell = cells[j].strip() if j < len(cells) else "<missing>"
                raise TrackError(f"{path}: line {line_no}, column {c}: not a number: {cell!r}") from None
            if not math.isfinite(value):
                raise TrackError(f"{path}: line {line_no}, column {c}: not finite: {value}")
            out[c][r] = value
    return out


def _chord_arc_length(points: np.ndarray) -> np.ndarray:
    return np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))))


def _sector(path: Path, s: np.ndarray, s_from, s_to) -> np.ndarray:
    """Indices of the samples with s_from <= s <= s_to (s = cumulative chord length of the samples)."""
    lo = 0.0 if s_from is None else float(s_from)
    hi = s[-1] if s_to is None else float(s_to)
    if not 0.0 <= lo < hi <= s[-1]:
        raise TrackError(f"{path}: sector s_from = {lo:.1f} m, s_to = {hi:.1f} m must satisfy "
                         f"0 <= s_from < s_to <= {s[-1]:.1f} m (length of the data)")
    keep = np.flatnonzero((s >= lo) & (s <= hi))
    if keep.size < MIN_ROWS:
        raise TrackError(f"{path}: sector s = {lo:.1f}..{hi:.1f} m holds {keep.size} samples; "
                         f"at least {MIN_ROWS} are needed")
    return keep


def _describe(path: Path, kind: str, closed: bool, s_from, s_to) -> str:
    text = f"imported from {path.name} ({kind})"
    if s_from is not None or s_to is not None:
        text += f", sector s = {s_from or 0.0:g}..{'end' if s_to is None else f'{s_to:g}'} m"
    text += "; closed lap" if closed else "; open sector"
    return text + ". Third-party data: see the licence and provenance beside the source file."


def import_centerline_csv(path, *, closed: bool = True, s_from: float | None = None,
                          s_to: float | None = None, name: str | None = None,
                          smoothing: dict | None = None) -> dict:
    """Track dict from a centre-line CSV: columns x_m, y_m, w_tr_right_m, w_tr_left_m [, z_m, bank_rad].

    s_from / s_to [m] cut a sector by the cumulative chord length of the samples; the result is then
    open. `smoothing` ({spacing_m, strength}) is stored in the dict for the ribbon fit.
    """
    path = Path(path)
    cols = _read_csv_columns(path, CENTERLINE_COLUMNS, CENTERLINE_OPTIONAL)
    n = cols["x_m"].size
    z = cols.get("z_m", np.zeros(n))
    bank = cols.get("bank_rad", np.zeros(n))
    s = _chord_arc_length(np.column_stack((cols["x_m"], cols["y_m"], z)))
    cut = s_from is not None or s_to is not None
    keep = _sector(path, s, s_from, s_to) if cut else np.arange(n)
    closed = closed and not cut
    return track_to_dict(name=name or path.stem, closed=closed,
                         description=_describe(path, "centre line with widths", closed, s_from, s_to),
                         x=cols["x_m"][keep], y=cols["y_m"][keep], z=z[keep], bank=bank[keep],
                         width_left=cols["w_tr_left_m"][keep], width_right=cols["w_tr_right_m"][keep],
                         smoothing=smoothing)


def bounds_to_centerline(right: np.ndarray, left: np.ndarray, *, closed: bool):
    """Centre line, half widths and banking from paired 3D bounds (arrays (n, 3)).

    Centre c = (left + right) / 2. The bound-to-bound vector b = left - right is taken
    perpendicular to the travel direction t (centred differences of c): b_perp = b - (b . t) t;
    each half width is |b_perp| / 2. In {S}, y_s = R e_y has z-component cos(pitch) sin(roll)
    (R = Rz Ry Rx), and b_perp is along y_s, so roll = asin(b_perp,z / (|b_perp| cos(pitch)))
    with cos(pitch) = |t_xy|: a higher left bound gives positive roll (left edge raised).
    Returns c, width (same on both sides), bank and the fraction of rows whose labelled left
    bound lies to the left of t (1 for correctly labelled data).
    """
    centre = 0.5 * (left + right)
    if closed:
        tangent = np.roll(centre, -1, axis=0) - np.roll(centre, 1, axis=0)
    else:
        tangent = np.gradient(centre, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    b = left - right
    b_perp = b - np.sum(b * tangent, axis=1)[:, None] * tangent
    distance = np.linalg.norm(b_perp, axis=1)
    cos_pitch = np.linalg.norm(tangent[:, :2], axis=1)
    bank = np.arcsin(np.clip(b_perp[:, 2] / (distance * cos_pitch), -1.0, 1.0))
    left_side = tangent[:, 0] * b[:, 1] - tangent[:, 1] * b[:, 0] > 0.0
    return centre, 0.5 * distance, bank, float(np.mean(left_side))


def import_bounds3d_csv(path, *, closed: bool = True, s_from: float | None = None,
                        s_to: float | None = None, name: str | None = None,
                        smoothing: dict | None = None) -> dict:
    """Track dict from 3D track bounds: columns right_bound_{x,y,z}, left_bound_{x,y,z} [m].

    See `bounds_to_centerline` for the centre line, widths and banking. Raw bounds are noisy:
    the ribbon fit smooths them (pass e.g. smoothing={"spacing_m": 2.0, "strength": 2.0}).
    s_from / s_to [m] cut a sector by the cumulative chord length of the centre samples (result
    open). On a closed lap a last row that repeats the first is dropped.
    """
    path = Path(path)
    cols = _read_csv_columns(path, BOUNDS3D_COLUMNS)
    right = np.column_stack([cols[f"right_bound_{a}"] for a in "xyz"])
    left = np.column_stack([cols[f"left_bound_{a}"] for a in "xyz"])
    repeats = np.allclose(right[0], right[-1]) and np.allclose(left[0], left[-1])
    rows = slice(0, -1) if closed and repeats else slice(None)
    centre, half_width, bank, left_fraction = bounds_to_centerline(right[rows], left[rows], closed=closed)
    if left_fraction < 0.5:
        raise TrackError(f"{path}: columns left_bound_* lie to the right of the direction of travel in "
                         f"{100 * (1 - left_fraction):.0f} % of rows: left and right bounds swapped?")
    s = _chord_arc_length(centre)
    cut = s_from is not None or s_to is not None
    keep = _sector(path, s, s_from, s_to) if cut else np.arange(centre.shape[0])
    closed = closed and not cut
    return track_to_dict(name=name or path.stem, closed=closed,
                         description=_describe(path, "3D left/right bounds", closed, s_from, s_to),
                         x=centre[keep, 0], y=centre[keep, 1], z=centre[keep, 2], bank=bank[keep],
                         width_left=half_width[keep], width_right=half_width[keep], smoothing=smoothing)
