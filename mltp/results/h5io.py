"""HDF5 result files (DESIGN.md sec. 1.2), written atomically.

The file is written to a temporary name in the destination folder and renamed over the final name
only once it is complete and closed, so a crash or Ctrl-C never leaves a truncated result under
the final name. Readers need only h5py.
"""
from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

import casadi as ca
import h5py
import numpy as np

import mltp
from mltp.atomic import replacing
from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.transcription import Trajectory
from mltp.results.result import ModelResult, SolveResult


def ipopt_version() -> str:
    """IPOPT's version, read from the shared library shipped in casadi's wheel (e.g. 3.14.19)."""
    folder = Path(ca.__file__).parent
    versions = sorted(p.name[len("libipopt.so."):] for p in folder.glob("libipopt.so.*.*"))
    return versions[-1] if versions else ""


def _write_model(group: h5py.Group, res: ModelResult) -> None:
    attrs = {
        "status": res.status, "lap_time_s": res.lap_time, "iterations": res.iterations,
        "solve_wall_s": res.solve_wall_s, "n_variables": res.n_variables, "n_constraints": res.n_constraints,
        "nodes": res.nodes, "linear_solver": res.linear_solver, "warm_started_from": res.warm_started_from,
    }
    attrs.update(res.attrs)
    for key, value in attrs.items():
        group.attrs[key] = value
    for path, ch in res.channels.items():
        ds = group.create_dataset(path, data=np.asarray(ch.data))
        ds.attrs["units"] = ch.units
        if ch.names:
            ds.attrs["names"] = list(ch.names)
        if ch.column_units:
            ds.attrs["column_units"] = list(ch.column_units)
    if res.sensitivities:
        sens = group.create_group("sensitivities")
        for key, value in res.sensitivities.items():
            sens.attrs[key] = value


def write_result(path: str | Path, result: SolveResult) -> Path:
    """Write `result` to `path` atomically; returns the final path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing(path, suffix=".tmp.h5") as tmp, h5py.File(tmp, "w") as f:
        f.attrs["mltp_version"] = mltp.__version__
        f.attrs["created_utc"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        f.attrs["config_yaml"] = result.config_yaml
        f.attrs["config_sha256"] = result.config_sha256
        f.attrs["casadi_version"] = ca.__version__
        f.attrs["ipopt_version"] = ipopt_version()
        tr = result.track
        g = f.create_group("track")
        for name, data, unit in (("s", tr.s, "m"), ("origin", tr.origin, "m"), ("euler_zyx", tr.euler_zyx, "rad"),
                                 ("width_left", tr.width_left, "m"), ("width_right", tr.width_right, "m"),
                                 ("omega", tr.omega, "rad/m")):
            g.create_dataset(name, data=data).attrs["units"] = unit
        g.attrs.update({"name": tr.name, "closed": bool(tr.closed), "length_m": float(tr.length)})
        for name, res in result.models.items():
            _write_model(f.create_group(name), res)
    return path


def read_summary(path: str | Path) -> list[dict]:
    """One row per model group: the attributes the summary table shows."""
    rows = []
    with h5py.File(path, "r") as f:
        for name in ("dt", "aba"):
            if name not in f:
                continue
            a = f[name].attrs
            rows.append({"file": str(path), "model": name, "status": text(a["status"]),
                         "lap_time_s": float(a["lap_time_s"]), "nodes": int(a["nodes"]),
                         "variables": int(a["n_variables"]), "constraints": int(a["n_constraints"]),
                         "iterations": int(a["iterations"]), "wall_s": float(a["solve_wall_s"]),
                         "track": text(f["track"].attrs["name"])})
    return rows


def read_trajectory(path: str | Path, model: str) -> tuple[Trajectory, np.ndarray, Collocation]:
    """The full NLP trajectory of `model` stored in a result file (for warm starts)."""
    with h5py.File(path, "r") as f:
        if model not in f:
            raise KeyError(f"{path} has no /{model} group")
        g = f[model]
        scheme, degree = text(g.attrs["collocation"]).split("-")
        traj = Trajectory(x=g["states"][()], xc=g["nlp/xc"][()], zc=g["nlp/zc"][()], zn=g["nlp/zn"][()],
                          u=g["controls/all"][()], h=g["nlp/h"][()])
        return traj, g["s"][()], collocation(scheme, int(degree))


def text(value) -> str:
    """An HDF5 string attribute (bytes or str) as str."""
    return value.decode() if isinstance(value, bytes) else str(value)
