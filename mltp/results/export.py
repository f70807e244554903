"""Channel export of a result file: one row per node, for spreadsheets and data-logger tools.

Columns: distance first, then time, speed, the racing line's x/y/z, the lateral offset, the
accelerations in g, throttle and brake as shares of the car's torque limits, the steering angle,
then every other node channel of the model group (states, tyre loads, the model's extra outputs:
slips, tyre forces, and for the multibody camber, tyre deflections and loaded radii). Each header
cell is `name [unit]`. Controls hold over an interval; the last node repeats the last interval's.
"""
from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import yaml

from mltp.results.h5io import text

G = 9.81


def _torque_limits(config_yaml: str) -> tuple[float, float]:
    """(drive, brake) torque limits [N m] of the car in a result's resolved config."""
    car = yaml.safe_load(config_yaml)["car"]
    powertrain, brakes = car["powertrain"], car["brakes"]
    return float(powertrain["max_torque_Nm"]), float(brakes["max_torque_Nm"])


def channel_table(path: str | Path, model: str) -> tuple[list[str], np.ndarray]:
    """(header, rows (N+1, columns)) of the `model` group ("dt" or "aba") of a result file."""
    with h5py.File(path, "r") as f:
        if model not in f:
            present = ", ".join(m for m in ("dt", "aba") if m in f) or "none"
            raise KeyError(f"a result with a /{model} group (this one has: {present})")
        g = f[model]
        n_nodes = len(g["s"])
        drive_max, brake_max = _torque_limits(text(f.attrs["config_yaml"]))

        def node_rows(data: np.ndarray) -> np.ndarray:
            data = np.asarray(data, float)
            return np.concatenate([data, data[-1:]]) if len(data) == n_nodes - 1 else data

        torque = node_rows(g["controls/torque"][()])
        columns: list[tuple[str, str, np.ndarray]] = [
            ("s", "m", g["s"][()]), ("t", "s", g["t"][()]), ("speed", "m/s", g["speed"][()]),
        ]
        if "line" in g:
            columns += [(f"line_{c}", "m", g["line"][:, i]) for i, c in enumerate("xyz")]
        columns += [("n", "m", g["n"][()])]
        if "extra/ax" in g:
            columns += [("ax", "g", g["extra/ax"][()] / G), ("ay", "g", g["extra/ay"][()] / G)]
        columns += [
            ("throttle", "%", 100.0 * np.clip(torque, 0.0, None) / drive_max),
            ("brake", "%", 100.0 * np.clip(-torque, 0.0, None) / brake_max),
            ("torque", "N m", torque), ("steer", "rad", node_rows(g["controls/steer"][()])),
            ("vx", "m/s", g["vx"][()]), ("vy", "m/s", g["vy"][()]), ("yaw_rate", "rad/s", g["yaw_rate"][()]),
        ]
        fz = g["tyres/Fz"]
        columns += [(f"Fz_{c.lower()}", text(fz.attrs["units"]), fz[:, i])
                    for i, c in enumerate(text(n) for n in fz.attrs["names"])]
        states = g["states"]
        columns += [(text(name), text(unit), states[:, i])
                    for i, (name, unit) in enumerate(zip(states.attrs["names"], states.attrs["column_units"]))]
        if "extra" in g:
            columns += [(name, text(ds.attrs["units"]), ds[()]) for name, ds in g["extra"].items()]
    seen: set[str] = set()
    unique = [c for c in columns if not (c[0] in seen or seen.add(c[0]))]
    header = [f"{name} [{unit}]" for name, unit, _ in unique]
    return header, np.column_stack([np.asarray(data, float) for _, _, data in unique])
