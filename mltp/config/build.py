"""Validated files -> physics objects (`CarParams`, `RunSettings`, `Ribbon`), in SI units.

This is the only place where the YAML layout meets the physics: degrees become radians, unit
suffixes are dropped, and the physics packages never see pydantic.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mltp.config.errors import InputError, Problem
from mltp.config.schemas import CarFile, Hardpoints, RunBody, Suspension, TrackFile, Tyre
from mltp.ocp.settings import MeshSettings, ObjectiveSettings, RunSettings, SolverSettings, StartSettings
from mltp.track import plausibility
from mltp.track.ribbon import Ribbon, TrackError
from mltp.config.tir import read_tir
from mltp.vehicle.params import CarParams, MagicFormula
from mltp.vehicle.suspension import DoubleWishboneHardpoints, SuspensionSetup


def build_car(car: CarFile) -> CarParams:
    chassis, wheels, aero, tyre = car.chassis, car.wheels, car.aero, car.tyre
    return CarParams(
        name=car.name,
        mass=chassis.mass_kg,
        inertia_xx=chassis.inertia_kgm2.xx,
        inertia_yy=chassis.inertia_kgm2.yy,
        inertia_zz=chassis.inertia_kgm2.zz,
        cog_height=chassis.cog_height_m,
        wheelbase=chassis.wheelbase_m,
        a=chassis.cog_to_front_axle_m,
        track_front=chassis.track_front_m,
        track_rear=chassis.track_rear_m,
        roll_stiffness_front=chassis.roll_stiffness_front_share,
        half_width=chassis.half_width_m,
        wheel_radius=wheels.radius_m,
        wheel_inertia=wheels.spin_inertia_kgm2,
        wheel_mass=wheels.mass_kg,
        steering_ratio=car.steering.ratio,
        max_steer=math.radians(car.steering.max_steering_wheel_deg),
        camber_front=math.radians(wheels.camber_front_deg),
        camber_rear=math.radians(wheels.camber_rear_deg),
        rho_air=aero.air_density_kgm3,
        frontal_area=aero.frontal_area_m2,
        cd=aero.cd,
        cl=aero.cl,
        aero_balance=aero.balance,
        brake_balance=car.brakes.balance,
        max_brake_torque=car.brakes.max_torque_Nm,
        max_drive_torque=car.powertrain.max_torque_Nm,
        max_power=car.powertrain.max_power_W,
        slip_control=car.powertrain.slip_control,
        tyre=build_tyre(tyre),
    )


def build_tyre(tyre: Tyre) -> MagicFormula:
    """The Magic Formula of a car file's tyre: its .tir file (a path made absolute by the loader,
    `mltp.config.loader.resolve_tyre_file`), or its coefficient blocks as MF 5.2 at the slip angle itself."""
    if tyre.tir is not None:
        return read_tir(tyre.tir, tyre.inflation_pressure_Pa)
    return MagicFormula(Fz0=tyre.Fz0_N, version="52", slip_tangent=False, **tyre.longitudinal.model_dump(),
                        **tyre.lateral.model_dump(), **tyre.combined.model_dump())


def build_suspension(car: CarFile) -> SuspensionSetup | None:
    """The car's multibody suspension, None when its file has no `suspension:` section."""
    sus: Suspension | None = car.suspension
    if sus is None:
        return None

    def corner(hp: Hardpoints) -> DoubleWishboneHardpoints:
        values = hp.model_dump()
        gain = values.pop("rack_gain_m_per_rad")
        return DoubleWishboneHardpoints(
            rack_gain=gain, **{name[:-2]: tuple(point) for name, point in values.items()}
        )

    hardpoints = []
    for axle in (sus.front, sus.rear):
        left = corner(axle.left)
        hardpoints += [left, left.mirrored() if axle.right is None else corner(axle.right)]
    return SuspensionSetup(
        hardpoints=tuple(hardpoints),
        spring_rate=(sus.front.spring_rate_Npm,) * 2 + (sus.rear.spring_rate_Npm,) * 2,
        damping=(sus.front.damping_Nspm,) * 2 + (sus.rear.damping_Nspm,) * 2,
        travel=(sus.travel_m[0], sus.travel_m[1]),
        tyre_radial_stiffness=sus.tyre_radial_stiffness_Npm,
        tyre_radial_damping=sus.tyre_radial_damping_Nspm,
        knuckle_mass=sus.knuckle_mass_kg,
        camber_toe_from_travel=sus.camber_toe_from_travel,
    )


def build_settings(run: RunBody) -> RunSettings:
    """Solve settings of a run config (a `RunFile`, or any `RunBody`)."""
    mesh, start, objective, solver = run.mesh, run.start, run.objective, run.solver
    return RunSettings(
        model=run.model,
        mesh=MeshSettings(
            nodes=mesh.nodes,
            spacing=mesh.spacing_m,
            placement=mesh.placement,
            curvature_weight=mesh.curvature_weight,
            degree=mesh.degree,
            scheme=mesh.scheme,
            road=mesh.road,
        ),
        start=StartSettings(speed=start.speed_mps, n=start.n_m),
        objective=ObjectiveSettings(
            steer_rate_weight=objective.steer_rate_weight,
            torque_rate_weight=objective.torque_rate_weight,
        ),
        solver=SolverSettings(
            linear_solver=solver.linear_solver,
            max_iter=solver.max_iter,
            tol=solver.tol,
            acceptable_tol=solver.acceptable_tol,
            max_wall_time=solver.max_wall_time_s,
            continuation=solver.continuation,
            multibody_coarse_spacing=solver.multibody_coarse_spacing_m,
            project_start=solver.project_multibody_start,
            threads=solver.threads,
            compile=solver.compile,
            extra_options=dict(solver.ipopt_options),
        ),
    )


def build_ribbon(track: TrackFile, source: str | Path, *, line: int | None = None) -> Ribbon:
    """The track's ribbon; a degenerate centre line is an InputError naming `source` (the track
    file) and, where given, the line of its `centerline:` key."""
    samples = track.centerline
    count = len(samples.x_m)
    try:
        ribbon = Ribbon.from_samples(
            np.asarray(samples.x_m, dtype=float),
            np.asarray(samples.y_m, dtype=float),
            np.zeros(count) if samples.z_m is None else np.asarray(samples.z_m, dtype=float),
            np.zeros(count) if samples.bank_rad is None else np.asarray(samples.bank_rad, dtype=float),
            np.asarray(samples.width_left_m, dtype=float),
            np.asarray(samples.width_right_m, dtype=float),
            closed=track.closed,
            name=track.name,
            smoothing=track.smoothing.strength,
            resample_spacing=track.smoothing.spacing_m,
        )
    except TrackError as exc:
        raise InputError([Problem(str(source), "centerline", f"a usable track centre line ({exc})", line=line)]) from exc
    found = plausibility.problems(ribbon)
    if found:
        raise InputError([Problem(str(source), "centerline", what, line=line) for what in found])
    return ribbon
