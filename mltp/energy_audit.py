"""Energy audit of a solved lap: the energy at the start and the end against the work of every force,
interval by interval (`mltp.vehicle.multibody_energy` and `mltp.vehicle.double_track_energy` give
the terms).

Over interval k (duration h_k, control u_k, road data r(tau)) the change of the energy
E(x_{k+1}, u_k, r(1)) - E(x_k, u_k, r(0)) is the integral of the forces' power, here by the
collocation quadrature h_k sum_j b_j P(x_kj) (the collocation equations hold at those points);
what is left is the audit's residual. At node k the steer u_{k-1} -> u_k (piecewise constant)
moves the knuckles, the springs and the tyres: the driver's work on the steering, E(x_k, u_k) -
E(x_k, u_{k-1}) on the road of the interval before. The road's work is its power
sm(k_t d) (d_dot_true - d_dot) integrated over the intervals, d_dot_true from the deflections'
derivatives along the collocation polynomial and the road data's rate, plus the jump of the tyre
energy where the road data jump at a node (the paper's interval frames). Zero on a fixed road.

The double-track's energy depends on its states alone and no road or steering does work on it; its
audit adds what its planar kinematics miss of the climb (`potential_gap`, see
`mltp.vehicle.double_track_energy`).
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from mltp.ocp.collocation import Collocation
from mltp.ocp.transcription import Trajectory, collocation_roads
from mltp.track.frames import TrackFrames
from mltp.vehicle import double_track_energy
from mltp.vehicle.model import VehicleModel
from mltp.vehicle.multibody_energy import ENERGIES, POWERS, deflection_rates, energy_function
from mltp.vehicle.multibody_model import MultibodyVehicle, contact_reach
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams

#: the road data's rate by central differences over this share of an interval
RATE_STEP = 1e-4
WORKS = POWERS + ("steering", "road")


@dataclass(frozen=True)
class EnergyAudit:
    energy_start: dict[str, float]  # [J] by `ENERGIES`
    energy_end: dict[str, float]
    work: dict[str, float]  # [J] by `WORKS`
    road_work_at_nodes: float  # [J] the part of the road's work in jumps of its data at the nodes
    max_friction_power: float  # [W] the largest friction power of any tyre at any collocation point
    max_slip_power: float  # [W] the largest of its slip-dependent part (`mltp.vehicle.tyre.slip_power`), <= 0
    model: str = "aba"
    #: [J] double-track: the gravity's work plus the change of m g z of the CoM over the ribbon (None: aba)
    potential_gap: float | None = None

    @property
    def energy_change(self) -> float:
        return sum(self.energy_end.values()) - sum(self.energy_start.values())

    @property
    def residual(self) -> float:
        """Energy change less the work of every force [J]."""
        return self.energy_change - sum(self.work.values())

    def relative(self, value: float) -> float:
        """`value` as a share of the drive work."""
        return value / self.work["drive"]


def audit_trajectory(mv: MultibodyVehicle, l0: np.ndarray, frames: TrackFrames, col: Collocation,
                     traj: Trajectory, p: np.ndarray, road_mode: str) -> EnergyAudit:
    """The audit of a multibody trajectory on `frames` solved with road data `road_mode`."""
    reach = contact_reach(mv.car)
    energy = energy_function(mv, l0)
    rates = deflection_rates(energy)
    N, d = frames.n_intervals, col.degree
    taus = col.tau[1:]
    b = col.quadrature_weights

    def roads(at):
        return collocation_roads(frames, col, road_mode, reach, taus=np.asarray(at, float))

    def evaluate(x, u, r):  # columns
        out = energy.map(x.shape[1])(x, u, r, np.tile(p[:, None], (1, x.shape[1])))
        return [np.asarray(o) for o in out]

    pts = np.concatenate([traj.x[:-1, None, :], traj.xc], axis=1)  # (N, d+1, nx): tau_0..tau_d
    xdot = np.einsum("rj,krn->kjn", col.C[:, 1:], pts) / traj.h[:, None, None]  # at tau_1..tau_d
    x_pts = traj.xc.reshape(N * d, -1).T
    u_pts = np.repeat(traj.u, d, axis=0).T
    r_pts = roads(taus)
    r_dot = (roads(taus + RATE_STEP) - roads(taus - RATE_STEP)) / (2 * RATE_STEP)
    r_dot = r_dot / np.repeat(traj.h, d)[None, :]
    E_pts, P_pts, friction, _, elastic, d_dot, slip = evaluate(x_pts, u_pts, r_pts)
    d_true = np.asarray(rates.map(N * d)(x_pts, u_pts, r_pts, np.tile(p[:, None], (1, N * d)),
                                         xdot.reshape(N * d, -1).T, r_dot))
    weights = (traj.h[:, None] * b[None, :]).ravel()
    work = {name: float(P_pts[i] @ weights) for i, name in enumerate(POWERS)}
    road_in = float((elastic * (d_true - d_dot)).sum(axis=0) @ weights)

    u_cols = traj.u.T
    E_start = evaluate(traj.x[:-1].T, u_cols, roads([0.0]))[0]  # interval k at tau = 0
    r_end = roads([1.0])
    E_end = evaluate(traj.x[1:].T, u_cols, r_end)[0]
    # node k (1..N-1): the steer jump on the road before it, then the road data's jump
    E_steered = evaluate(traj.x[1:-1].T, u_cols[:, 1:], r_end[:, :-1])[0]
    steering = float((E_steered - E_end[:, :-1]).sum())
    road_nodes = float((E_start[:, 1:] - E_steered).sum())
    work["steering"] = steering
    work["road"] = road_in + road_nodes
    names = ENERGIES
    return EnergyAudit(
        energy_start={n: float(E_start[i, 0]) for i, n in enumerate(names)},
        energy_end={n: float(E_end[i, -1]) for i, n in enumerate(names)},
        work=work, road_work_at_nodes=road_nodes,
        max_friction_power=float(friction.max()), max_slip_power=float(slip.max()),
    )


def audit_double_track(car: CarParams, model: VehicleModel, frames: TrackFrames, col: Collocation,
                       traj: Trajectory, p: np.ndarray, road_mode: str) -> EnergyAudit:
    """The audit of a double-track trajectory on `frames` solved with road data `road_mode`."""
    energy = double_track_energy.energy_function(car, model)
    N, d = frames.n_intervals, col.degree
    n_pts = N * d
    x_pts, z_pts = traj.xc.reshape(n_pts, -1).T, traj.zc.reshape(n_pts, -1).T
    u_pts = np.repeat(traj.u, d, axis=0).T
    r_pts = collocation_roads(frames, col, road_mode, 0.0)
    E_pts, P_pts, friction, slip = (np.asarray(o) for o in energy.map(n_pts)(x_pts, z_pts, u_pts, r_pts,
                                                                              np.tile(p[:, None], (1, n_pts))))
    weights = (traj.h[:, None] * col.quadrature_weights[None, :]).ravel()
    work = {name: float(P_pts[i] @ weights) for i, name in enumerate(double_track_energy.POWERS)}
    ends = [0, N]
    E_nodes = np.asarray(energy.map(2)(traj.x[ends].T, traj.zn[ends].T, traj.u[[0, -1]].T,
                                       collocation_roads(frames, col, road_mode, 0.0, taus=[0.0])[:, [0, -1]],
                                       np.tile(p[:, None], (1, 2)))[0])
    # the CoM over the ribbon: the road point o + n y_s under it, h_cg along the road normal
    n = traj.x[ends, 1]
    height = (frames.origin[ends, 2] + n * frames.rotation[ends, 2, 1]
              + car.cog_height * frames.rotation[ends, 2, 2])
    mass = p[PARAMETER_FIELDS.index("mass")]
    climb = mass * 9.81 * float(height[1] - height[0])
    return EnergyAudit(
        energy_start={k: float(E_nodes[i, 0]) for i, k in enumerate(double_track_energy.ENERGIES)},
        energy_end={k: float(E_nodes[i, 1]) for i, k in enumerate(double_track_energy.ENERGIES)},
        work=work, road_work_at_nodes=0.0, max_friction_power=float(friction.max()),
        max_slip_power=float(slip.max()), model="dt",
        potential_gap=work["gravity"] + climb,
    )


def audit_file(path: str | Path, model: str = "aba") -> EnergyAudit:
    """The audit of the /`model` solution ("aba" or "dt") in a result file, its car, track and
    mesh rebuilt from the file's resolved config."""
    from mltp.config import load_run
    from mltp.config.build import build_suspension
    from mltp.pipeline import setup_vector
    from mltp.results.h5io import read_trajectory
    from mltp.vehicle import double_track

    if model not in ("aba", "dt"):
        raise ValueError(f"the energy audit covers the models 'aba' and 'dt', not {model!r}")
    with h5py.File(path, "r") as f:
        if model not in f:
            raise ValueError(f"{path}: no /{model} group" + (" (solved with --model aba?)" if model == "aba" else ""))
        text = f.attrs["config_yaml"]
        text = text.decode() if isinstance(text, bytes) else str(text)
        s_nodes = np.asarray(f[model]["s"])
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "run.yaml"
        config.write_text(text)
        run = load_run(config)
    frames = run.ribbon.frames(s_nodes)
    traj, _, col = read_trajectory(path, model)
    p = setup_vector(run.car)
    if model == "dt":
        return audit_double_track(run.car, double_track.build(run.car), frames, col, traj, p, run.settings.mesh.road)
    mv = MultibodyVehicle.from_setup(run.car, build_suspension(run.car_file))
    l0, _ = mv.design_preload()
    return audit_trajectory(mv, l0, frames, col, traj, p, run.settings.mesh.road)
