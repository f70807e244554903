"""Read a TYDEX tyre property file (.tir) into the Magic Formula coefficients of `mltp.vehicle.tyre`.

A .tir file is a list of `[SECTION]`s of `KEY = value` lines; values are numbers or quoted
strings, `$` starts a comment to the end of the line, and lines starting with `!` or `$` are
comments. Tables in braces (`{...}` headers followed by rows of numbers, as in `[SHAPE]`) are
skipped. Keys are case-insensitive. Read: `[MODEL]` FITTYP (61: MF 6.1; 6, 52: MF 5.2) and
TYRESIDE, `[UNITS]` (the force and length units, converted to SI; angles must be radians),
`[OPERATING_CONDITIONS]` INFLPRES and NOMPRES, `[VERTICAL]` FNOMIN, and every coefficient of
`mltp.vehicle.tyre_params.MagicFormula` by its file name (PCX1, RBY3, LMUY, ...) in whatever
section it stands. The aligning-moment, overturning, rolling-resistance and turn-slip
coefficients are read past, as the planner uses forces only.
"""
from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

from mltp.config.errors import InputError, Problem
from mltp.vehicle import tyre
from mltp.vehicle.tyre_params import COEFFICIENTS, MagicFormula

#: FITTYP -> our Magic Formula version
FITTYPES = {61: "61", 6: "52", 52: "52"}
#: the file's [UNITS] names of force and length, in N and m
FORCE_UNITS = {"newton": 1.0, "n": 1.0, "kilonewton": 1000.0, "kn": 1000.0, "pound_force": 4.4482216152605,
               "lbf": 4.4482216152605}
LENGTH_UNITS = {"meter": 1.0, "metre": 1.0, "m": 1.0, "millimeter": 1e-3, "mm": 1e-3, "centimeter": 1e-2,
                "cm": 1e-2, "inch": 0.0254, "in": 0.0254, "foot": 0.3048, "ft": 0.3048}
SIDES = {"left": "left", "right": "right", "symmetric": "symmetric", "unknown": "symmetric"}

_LINE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*?)\s*$")
#: the files' own names of our coefficients (PCX1 -> pCx1)
_NAMES = {name.upper(): name for name in COEFFICIENTS}


def _value(text: str):
    """A value of a KEY = value line: a quoted string, or a number (None when it is neither)."""
    text = text.split("$", 1)[0].strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1].strip()
    try:
        return float(text)
    except ValueError:
        return None


def read_entries(path: Path) -> dict[tuple[str, str], tuple[object, int]]:
    """Every `KEY = value` of the file by (SECTION, KEY), upper case, with its value and line number."""
    label = str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError([Problem(label, "", f"a readable .tir file ({exc.strerror})")]) from None
    if b"\0" in raw:
        raise InputError([Problem(label, "", "a text .tir file (this one holds NUL bytes)")])
    entries: dict[tuple[str, str], tuple[object, int]] = {}
    problems: list[Problem] = []
    section, in_table = "", False
    for number, line in enumerate(raw.decode("utf-8", errors="replace").splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped[0] in "!$":
            continue
        if stripped.startswith("["):
            section, in_table = stripped.strip("[] \t").split("]")[0].upper(), False
            continue
        if stripped.startswith("{"):
            in_table = True
            continue
        match = _LINE.match(line)
        if match is None:
            if not in_table:
                problems.append(Problem(label, section, "KEY = value lines in [SECTION]s", line=number,
                                        value=stripped))
            continue
        key, text = match.group(1).upper(), match.group(2)
        value = _value(text)
        if value is None:
            problems.append(Problem(label, f"{section}.{key}", "a number or a quoted string", line=number,
                                    value=text.split("$", 1)[0].strip()))
            continue
        entries[(section, key)] = (value, number)
    if problems:
        raise InputError(problems)
    return entries


def read_tir(path: str | Path, inflation_pressure: float | None = None) -> MagicFormula:
    """The Magic Formula of a .tir file; `inflation_pressure` [Pa] replaces the file's INFLPRES.
    InputError (file, section.key, line) for what is missing or not understood."""
    path = Path(path)
    label = str(path)
    entries = read_entries(path)
    by_key: dict[str, tuple[str, object, int]] = {}
    for (section, key), (value, line) in entries.items():
        by_key.setdefault(key, (section, value, line))
    problems: list[Problem] = []

    def text(key: str, default: str) -> str:
        return str(by_key[key][1]).strip().lower() if key in by_key else default

    def where(key: str) -> tuple[str, int | None]:
        return (f"{by_key[key][0]}.{key}", by_key[key][2]) if key in by_key else (key, None)

    fittype = by_key.get("FITTYP")
    version = None
    if fittype is None:
        problems.append(Problem(label, "MODEL.FITTYP", "the Magic Formula version, 61 (MF 6.1) or 6 / 52 (MF 5.2)"))
    elif not isinstance(fittype[1], float) or int(fittype[1]) not in FITTYPES or fittype[1] != int(fittype[1]):
        problems.append(Problem(label, f"{fittype[0]}.FITTYP", "61 (MF 6.1) or 6 / 52 (MF 5.2)", line=fittype[2],
                                value=fittype[1]))
    else:
        version = FITTYPES[int(fittype[1])]
    scales = {}
    for key, units, default in (("FORCE", FORCE_UNITS, "newton"), ("LENGTH", LENGTH_UNITS, "meter")):
        name = text(key, default)
        if name not in units:
            problems.append(Problem(label, where(key)[0], f"one of {', '.join(sorted(units))}", line=where(key)[1],
                                    value=name))
        scales[key] = units.get(name, 1.0)
    if text("ANGLE", "radians") not in ("radians", "radian", "rad"):
        problems.append(Problem(label, where("ANGLE")[0], "radians (the coefficients are per radian)",
                                line=where("ANGLE")[1], value=text("ANGLE", "")))
    side = text("TYRESIDE", "symmetric")
    if side not in SIDES:
        problems.append(Problem(label, where("TYRESIDE")[0], "LEFT, RIGHT or SYMMETRIC", line=where("TYRESIDE")[1],
                                value=side))
    numbers: dict[str, float] = {}
    for key in ("FNOMIN", "INFLPRES", "NOMPRES", *_NAMES):
        if key in by_key:
            section, value, line = by_key[key]
            if not isinstance(value, float):
                problems.append(Problem(label, f"{section}.{key}", "a number", line=line, value=value))
            else:
                numbers[key] = value
    if "FNOMIN" not in by_key:
        problems.append(Problem(label, "VERTICAL.FNOMIN", "the nominal load of the coefficients (FNOMIN)"))
    elif numbers.get("FNOMIN", 1.0) <= 0:
        problems.append(Problem(label, where("FNOMIN")[0], "a positive nominal load", line=where("FNOMIN")[1],
                                value=numbers["FNOMIN"]))
    if problems:
        raise InputError(problems)
    nominal = numbers.get("NOMPRES", 0.0)
    pressure = inflation_pressure if inflation_pressure is not None else numbers.get("INFLPRES", nominal)
    if nominal > 0 and pressure <= 0:
        raise InputError([Problem(label, where("INFLPRES")[0], "a positive inflation pressure",
                                  line=where("INFLPRES")[1], value=pressure)])
    coefficients = {_NAMES[k]: v for k, v in numbers.items() if k in _NAMES}
    # a pressure given in the car file is in Pa; the file's two pressures share the file's unit
    if inflation_pressure is not None and nominal > 0:
        nominal *= scales["FORCE"] / scales["LENGTH"] ** 2
    mf = MagicFormula(Fz0=numbers["FNOMIN"] * scales["FORCE"], version=version, p=pressure if nominal > 0 else 0.0,
                      p0=nominal, side=SIDES[side], **coefficients)
    return _with_angle_convention(mf, label, by_key)


def _with_angle_convention(mf: MagicFormula, label: str, by_key: dict) -> MagicFormula:
    """The file's angle convention read from its cornering stiffness at the nominal load: negative
    means ISO 8855 slip and inclination angles (`MagicFormula.iso_angles`). InputError where the
    file's tyre has no cornering or slip stiffness there."""
    fz0 = mf.Fz0 * mf.LFZO
    k_y = float(tyre.cornering_stiffness(mf, fz0, 0.0))
    k_x = float(tyre.slip_stiffness(mf, fz0))
    problems = []
    if not k_y:
        problems.append(Problem(label, _located("PKY1", by_key), "a nonzero cornering stiffness at FNOMIN (PKY1, PKY2, "
                                "PKY4)", line=by_key.get("PKY1", (None, None, None))[2], value=mf.pKy1))
    if not k_x > 0:
        problems.append(Problem(label, _located("PKX1", by_key), "a positive slip stiffness at FNOMIN (PKX1)",
                                line=by_key.get("PKX1", (None, None, None))[2], value=mf.pKx1))
    if problems:
        raise InputError(problems)
    return replace(mf, iso_angles=k_y < 0)


def _located(key: str, by_key: dict) -> str:
    return f"{by_key[key][0]}.{key}" if key in by_key else key
