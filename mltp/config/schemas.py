"""Pydantic schemas of the three YAML files: car, track and run config.

The schemas mirror the files key for key (units in the key names: `_m`, `_deg`, `_kgm2`, ...)
and check physical ranges; `mltp.config.build` turns validated files into the physics objects
(`CarParams`, `RunSettings`, `Ribbon`), converting degrees to radians on the way. Every model
forbids unknown keys, rejects NaN and infinity, and is strict about types (no "1.0" strings for
numbers, no 2.5 for an integer, no "yes" for a boolean beyond what YAML itself parses).
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

from mltp.config.ipopt_whitelist import option_problem
from mltp.vehicle.params import SETUP_PARAMETERS


class _Schema(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


def _f(description: str, **constraints: Any) -> Any:
    return Field(description=description, **constraints)


# ----------------------------------------------------------------------------------------- car


class Inertia(_Schema):
    xx: float = _f("roll inertia of the car about its CoM [kg m^2]", gt=0)
    yy: float = _f("pitch inertia of the car about its CoM [kg m^2]", gt=0)
    zz: float = _f("yaw inertia of the car about its CoM [kg m^2]", gt=0)


class Chassis(_Schema):
    mass_kg: float = _f("total mass, driver included [kg]", gt=0)
    inertia_kgm2: Inertia = _f("principal inertias of the whole car about its CoM [kg m^2]")
    cog_height_m: float = _f("height of the CoM above the ground [m]", gt=0)
    wheelbase_m: float = _f("distance between the front and rear axles [m]", gt=0)
    cog_to_front_axle_m: float = _f(
        "horizontal distance from the CoM to the front axle, less than the wheelbase [m]", gt=0
    )
    track_front_m: float = _f("front track width, between the tyre contact centres [m]", gt=0)
    track_rear_m: float = _f("rear track width, between the tyre contact centres [m]", gt=0)
    roll_stiffness_front_share: float = _f(
        "front share of the total roll stiffness [-]", ge=0, le=1
    )
    half_width_m: float = _f(
        "half the car's overall width: the margin kept to the track edges [m]", gt=0
    )

    @model_validator(mode="after")
    def _stable_against_rollover(self) -> "Chassis":
        """A CoM higher than half the narrower track tips the car over before its tyres slide at
        any friction above 1 (static stability factor t / (2 h) < 1)."""
        limit = 0.5 * min(self.track_front_m, self.track_rear_m)
        if self.cog_height_m >= limit:
            raise ValueError(f"cog_height_m below half the narrower track ({limit:g} m): "
                             f"{self.cog_height_m:g} m would roll the car over in any corner")
        return self

    @field_validator("cog_to_front_axle_m")
    @classmethod
    def _within_wheelbase(cls, value: float, info: ValidationInfo) -> float:
        wheelbase = info.data.get("wheelbase_m")
        if wheelbase is not None and value >= wheelbase:
            raise ValueError(f"a distance < wheelbase_m = {wheelbase:g} (the CoM lies between the axles)")
        return value


class Wheels(_Schema):
    radius_m: float = _f("loaded rolling radius of the tyres [m]", gt=0)
    spin_inertia_kgm2: float = _f("spin inertia of one wheel about its axle [kg m^2]", gt=0)
    mass_kg: float = _f("mass of one wheel, rim + tyre [kg]", gt=0)
    camber_front_deg: float = _f(
        "static camber of the front wheels, negative leans the top inwards [deg]", ge=-10, le=10
    )
    camber_rear_deg: float = _f(
        "static camber of the rear wheels, negative leans the top inwards [deg]", ge=-10, le=10
    )


class Steering(_Schema):
    ratio: float = _f("steering-wheel angle / front-wheel angle [-]", gt=0)
    max_steering_wheel_deg: float = _f("steering-wheel angle limit, either way [deg]", gt=0, le=720)


class Aero(_Schema):
    air_density_kgm3: float = _f("air density [kg/m^3]", gt=0)
    frontal_area_m2: float = _f("reference (frontal) area of the aero coefficients [m^2]", gt=0)
    cd: float = _f("drag coefficient [-]", ge=0)
    cl: float = _f("downforce coefficient, positive pushes the car down [-]")
    balance: float = _f("front share of the downforce [-]", ge=0, le=1)


class Brakes(_Schema):
    balance: float = _f("front share of the brake torque [-]", ge=0, le=1)
    max_torque_Nm: float = _f("total brake torque at the wheels [N m]", gt=0)


class Powertrain(_Schema):
    max_power_W: float = _f("power limit at the wheels [W]", gt=0)
    max_torque_Nm: float = _f("total drive torque limit at the driven wheels [N m]", gt=0)
    drive: Literal["rear_open_differential"] = _f(
        "driveline layout: rear_open_differential (rear-wheel drive, equal torque left and right)"
    )
    slip_control: bool = _f(
        "traction control and ABS: every wheel's slip ratio stays within the slip at which its tyre's "
        "longitudinal force peaks (the stable branch of F_x); false lets a wheel spin up or lock past it",
        default=True,
    )


class TyreLongitudinal(_Schema):
    pCx1: float = _f("shape factor C_x, at most 2 (one peak) [-]", gt=0, le=2)
    pDx1: float = _f("peak longitudinal friction mu_x at the nominal load [-]", gt=0)
    pDx2: float = _f("variation of mu_x with load (per unit of dfz) [-]")
    pDx3: float = _f("variation of mu_x with camber squared [1/rad^2]")
    pEx1: float = _f("curvature factor E_x at the nominal load, at most 1 [-]", le=1)
    pKx1: float = _f("longitudinal slip stiffness K_x / F_z at the nominal load [-]", gt=0)
    pKx3: float = _f("exponential variation of K_x with load [-]")


class TyreLateral(_Schema):
    pCy1: float = _f("shape factor C_y, at most 2 (one peak) [-]", gt=0, le=2)
    pDy1: float = _f("peak lateral friction mu_y at the nominal load [-]", gt=0)
    pDy2: float = _f("variation of mu_y with load (per unit of dfz) [-]")
    pDy3: float = _f("variation of mu_y with camber squared [1/rad^2]")
    pEy1: float = _f("curvature factor E_y at the nominal load, at most 1 [-]", le=1)
    pKy1: float = _f("maximum cornering stiffness K_y / F_z0 [1/rad]", gt=0)
    pKy2: float = _f("load at which K_y peaks, as a multiple of F_z0 [-]", gt=0)
    pVy3: float = _f("camber thrust: vertical shift of F_y / F_z per radian of camber [1/rad]")


class TyreCombined(_Schema):
    rBx1: float = _f("slope factor of the combined-slip weighting G_x(alpha) [-]")
    rBx2: float = _f("variation of that slope with kappa [-]")
    rCx1: float = _f("shape factor of G_x [-]", gt=0)
    rBy1: float = _f("slope factor of the combined-slip weighting G_y(kappa) [-]")
    rBy2: float = _f("variation of that slope with alpha [-]")
    rCy1: float = _f("shape factor of G_y [-]", gt=0)


#: friction must stay positive up to this multiple of the nominal load (dfz = 3)
TYRE_LOAD_RANGE = 4.0


#: the coefficient blocks of a tyre given in the car file itself
TYRE_BLOCKS = ("Fz0_N", "longitudinal", "lateral", "combined")


class Tyre(_Schema):
    """Either a TYDEX property file (`tir`) or the coefficient blocks, which are MF 5.2 with every
    other coefficient zero."""

    tir: Optional[str] = _f("a TYDEX .tir tyre property file, MF 6.1 (FITTYP 61) or MF 5.2 (FITTYP 6, 52), "
                            "relative to the car file; instead of the coefficient blocks", default=None)
    inflation_pressure_Pa: Optional[float] = _f(
        "with tir: the inflation pressure the tyre runs at, instead of the file's INFLPRES [Pa]", default=None, gt=0)
    Fz0_N: Optional[float] = _f("nominal vertical load of the Magic Formula coefficients [N]", default=None, gt=0)
    longitudinal: Optional[TyreLongitudinal] = _f("pure longitudinal slip coefficients (Pacejka 4.E9-4.E18)",
                                                  default=None)
    lateral: Optional[TyreLateral] = _f("pure lateral slip coefficients (Pacejka 4.E19-4.E30)", default=None)
    combined: Optional[TyreCombined] = _f("combined slip weighting coefficients (Pacejka 4.E50-4.E57)",
                                          default=None)

    @model_validator(mode="after")
    def _file_or_blocks(self) -> "Tyre":
        given = [k for k in TYRE_BLOCKS if getattr(self, k) is not None]
        if self.tir is not None and given:
            raise ValueError(f"either tir: or the coefficient blocks, not both (also given: {', '.join(given)})")
        if self.tir is None and len(given) < len(TYRE_BLOCKS):
            missing = [k for k in TYRE_BLOCKS if k not in given]
            raise ValueError(f"tir: PATH (a .tir property file) or all of {', '.join(TYRE_BLOCKS)} "
                             f"(missing: {', '.join(missing)})")
        if self.tir is None and self.inflation_pressure_Pa is not None:
            raise ValueError("inflation_pressure_Pa applies to a tir: file only")
        return self

    @model_validator(mode="after")
    def _friction_positive_over_the_loads(self) -> "Tyre":
        if self.tir is not None:
            return self
        dfz = TYRE_LOAD_RANGE - 1.0
        for name, mu0, slope in (("longitudinal.pDx2", self.longitudinal.pDx1, self.longitudinal.pDx2),
                                 ("lateral.pDy2", self.lateral.pDy1, self.lateral.pDy2)):
            if mu0 + slope * dfz <= 0.0:
                raise ValueError(f"friction that stays positive up to {TYRE_LOAD_RANGE:g} x Fz0_N: {name} = "
                                 f"{slope:g} makes it {mu0 + slope * dfz:.3g} there")
        return self


_Point = Annotated[list[float], Field(min_length=3, max_length=3)]


class Hardpoints(_Schema):
    """Double-wishbone hardpoints of one corner at the design ride height, in the design frame:
    origin on the ground below the car's CoM, x forward, y left, z up [m]."""

    upper_front_m: _Point = _f("upper wishbone inner pivot, front [m]")
    upper_rear_m: _Point = _f("upper wishbone inner pivot, rear [m]")
    upper_ball_m: _Point = _f("upper ball joint on the upright [m]")
    lower_front_m: _Point = _f("lower wishbone inner pivot, front [m]")
    lower_rear_m: _Point = _f("lower wishbone inner pivot, rear [m]")
    lower_ball_m: _Point = _f("lower ball joint on the upright [m]")
    tie_rod_inner_m: _Point = _f("inner tie-rod joint, on the rack (or the chassis for a toe link) [m]")
    tie_rod_outer_m: _Point = _f("outer tie-rod joint on the upright [m]")
    wheel_centre_m: _Point = _f("wheel centre [m]")
    spring_chassis_m: _Point = _f("spring-damper mount on the chassis [m]")
    spring_lower_m: _Point = _f("spring-damper mount on the lower wishbone [m]")
    rack_gain_m_per_rad: float = _f(
        "lateral rack travel per radian of steering-wheel angle; 0 for a corner that does not steer [m/rad]",
        default=0.0,
    )


class Axle(_Schema):
    left: Hardpoints = _f("hardpoints of the left corner")
    right: Hardpoints | None = _f("hardpoints of the right corner; null = the left mirrored (y -> -y)", default=None)
    spring_rate_Npm: float = _f("spring rate along the spring-damper axis [N/m]", gt=0)
    damping_Nspm: float = _f("damping coefficient on the spring-damper's length rate [N s/m]", ge=0)


class Suspension(_Schema):
    """Multibody (aba) model only: the double-track ignores this section."""

    front: Axle = _f("front corners (steered: rack_gain_m_per_rad > 0)")
    rear: Axle = _f("rear corners")
    travel_m: Annotated[list[float], Field(min_length=2, max_length=2)] = _f(
        "[min, max] wheel travel from the design position, fitted and allowed; min < 0 < max [m]",
        default_factory=lambda: [-0.03, 0.03],
    )
    tyre_radial_stiffness_Npm: float = _f("tyre radial (vertical) stiffness [N/m]", default=1.0e5, gt=0)
    tyre_radial_damping_Nspm: float = _f("tyre radial damping [N s/m]", default=100.0, ge=0)
    knuckle_mass_kg: float = _f("mass of one upright (knuckle), part of the unsprung mass [kg]", default=0.0, ge=0)
    camber_toe_from_travel: bool = _f(
        "true: the upright turns with the travel as the wishbones make it (camber, toe and caster change); "
        "false: it keeps its design-position angles at every travel and turns with the steering only",
        default=True,
    )

    @field_validator("travel_m")
    @classmethod
    def _brackets_zero(cls, value: list[float]) -> list[float]:
        if not value[0] < 0.0 < value[1]:
            raise ValueError(f"[min, max] with min < 0 < max (got {value})")
        return value


class CarFile(_Schema):
    """A car YAML file (e.g. `cars/fsae.yaml`)."""

    name: str = _f("name of the car, free text", min_length=1)
    chassis: Chassis = _f("mass, inertia and geometry of the whole car")
    wheels: Wheels = _f("wheels and tyres as rigid bodies")
    steering: Steering = _f("steering system")
    aero: Aero = _f("aerodynamic coefficients")
    brakes: Brakes = _f("brake system")
    powertrain: Powertrain = _f("drive limits")
    tyre: Tyre = _f("Magic Formula tyre model, the same on all four corners")
    suspension: Suspension | None = _f(
        "double-wishbone suspension of the multibody model; null = none (the aba model needs it)",
        default=None,
    )

    @model_validator(mode="after")
    def _wheels_fit_the_wheelbase(self) -> "CarFile":
        """Front and rear wheels of diameter 2 R must not overlap: 2 R < the wheelbase."""
        if 2.0 * self.wheels.radius_m >= self.chassis.wheelbase_m:
            raise ValueError(f"wheels.radius_m below half the wheelbase ({self.chassis.wheelbase_m / 2:g} m): "
                             f"{self.wheels.radius_m:g} m wheels would overlap front and rear")
        return self

    @model_validator(mode="after")
    def _hardpoints_match_chassis(self) -> "CarFile":
        """Each wheel centre sits at (a, t_f/2, R) or (-b, t_r/2, R) of the chassis figures, within
        HARDPOINT_TOLERANCE of the wheelbase, and each corner's inner pivots lie inboard of it."""
        if self.suspension is None:
            return self
        ch, radius = self.chassis, self.wheels.radius_m
        b = ch.wheelbase_m - ch.cog_to_front_axle_m
        tol = HARDPOINT_TOLERANCE * ch.wheelbase_m
        for axle_name, axle, x, half_track in (("front", self.suspension.front, ch.cog_to_front_axle_m,
                                                ch.track_front_m / 2),
                                               ("rear", self.suspension.rear, -b, ch.track_rear_m / 2)):
            for side, sign in (("left", 1.0), ("right", -1.0)):
                points = getattr(axle, side)
                if points is None:
                    continue
                expected = (x, sign * half_track, radius)
                centre = points.wheel_centre_m
                if max(abs(c - e) for c, e in zip(centre, expected)) > tol:
                    raise ValueError(
                        f"wheel centres where the chassis figures put them: suspension.{axle_name}.{side}."
                        f"wheel_centre_m is {centre}, the chassis gives [{expected[0]:g}, {expected[1]:g}, "
                        f"{expected[2]:g}] (cog_to_front_axle_m or minus the rest of the wheelbase, half the "
                        f"{axle_name} track, the wheel radius) within {tol:.3g} m")
                for name in ("upper_front_m", "upper_rear_m", "lower_front_m", "lower_rear_m"):
                    if sign * getattr(points, name)[1] >= sign * centre[1]:
                        raise ValueError(f"suspension.{axle_name}.{side}.{name}: an inner pivot inboard of the "
                                         f"wheel centre (|y| < {abs(centre[1]):g} m)")
        return self


#: how far a wheel centre may lie from where the chassis figures put it, as a share of the wheelbase
HARDPOINT_TOLERANCE = 0.01


# --------------------------------------------------------------------------------------- track


class Smoothing(_Schema):
    spacing_m: float = _f("knot spacing of the fitted centre-line splines [m]", default=2.0, gt=0)
    strength: float = _f(
        "smoothing strength: the fit's smoothing length (cut-off wavelength / 2 pi) is strength * spacing_m [-]",
        default=1.0,
        gt=0,
    )


_Samples = Annotated[list[float], Field(min_length=4)]
_PositiveSamples = Annotated[list[Annotated[float, Field(gt=0)]], Field(min_length=4)]
_BankSamples = Annotated[list[Annotated[float, Field(gt=-math.pi / 2, lt=math.pi / 2)]], Field(min_length=4)]


class Centerline(_Schema):
    x_m: _Samples = _f("x of the centre-line samples in the ground frame {G} [m]")
    y_m: _Samples = _f("y of the centre-line samples in {G} [m]")
    z_m: _Samples | None = _f("height of the centre-line samples; null = flat (0) [m]", default=None)
    bank_rad: _BankSamples | None = _f(
        "banking angle, positive raises the left edge; null = no banking [rad]", default=None
    )
    width_left_m: _PositiveSamples = _f("distance from the centre line to the left edge [m]")
    width_right_m: _PositiveSamples = _f("distance from the centre line to the right edge [m]")

    @field_validator("y_m", "z_m", "bank_rad", "width_left_m", "width_right_m")
    @classmethod
    def _same_length_as_x(cls, value: list[float] | None, info: ValidationInfo) -> list[float] | None:
        x = info.data.get("x_m")
        if value is not None and x is not None and len(value) != len(x):
            raise ValueError(f"a list of {len(x)} values, as many as x_m (got {len(value)})")
        return value


class TrackFile(_Schema):
    """A track YAML file (e.g. `tracks/hillclimb.yaml`)."""

    name: str = _f("name of the track, free text", min_length=1)
    closed: bool = _f("true for a closed lap (periodic), false for an open sector")
    description: str = _f("free text: origin of the data, licence, notes", default="")
    smoothing: Smoothing = _f("resampling and smoothing of the centre line", default_factory=Smoothing)
    centerline: Centerline = _f("samples of the centre line, banking and widths, in driving order")


# ----------------------------------------------------------------------------------------- run


class Mesh(_Schema):
    nodes: int | None = _f(
        "number of mesh intervals N (nodes 0..N); exclusive with spacing_m; 200 when both are null",
        default=None,
        ge=2,
    )
    spacing_m: float | None = _f(
        "mean node spacing along the track, instead of nodes [m]", default=None, gt=0
    )
    placement: Literal["uniform", "curvature"] = _f(
        "node placement: uniform in arc length, or denser where |curvature| is high", default="uniform"
    )
    curvature_weight: float = _f(
        "with placement curvature: 0 = uniform, larger packs more nodes into corners [-]",
        default=0.5,
        ge=0,
    )
    degree: int = _f("degree d of the collocation polynomials [-]", default=3, ge=1, le=9)
    scheme: Literal["radau", "legendre"] = _f(
        "collocation points: radau (L-stable, for the stiff multibody model) or legendre",
        default="radau",
    )
    road: Literal["surface", "interpolated", "interval_frame"] = _f(
        "the road the multibody's tyres contact: surface (the ribbon where each wheel is, a fixed road "
        "that does no work), interpolated (the plane of the frame interpolated across the interval) or "
        "interval_frame (the plane of the interval's frame, the paper)",
        default="surface",
    )

    @field_validator("spacing_m")
    @classmethod
    def _exclusive_with_nodes(cls, value: float | None, info: ValidationInfo) -> float | None:
        if value is not None and info.data.get("nodes") is not None:
            raise ValueError("null when mesh.nodes is set: give exactly one of nodes and spacing_m")
        return value

    @model_validator(mode="before")
    @classmethod
    def _default_nodes(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("nodes") is None and data.get("spacing_m") is None:
            return {**data, "nodes": 200}
        return data


class Start(_Schema):
    speed_mps: float = _f("forward speed at node 0 of an open sector [m/s]", default=15.0, gt=0)
    n_m: float | None = _f(
        "lateral offset of the CoM at node 0 of an open sector, + left; null = free [m]", default=None
    )


class Objective(_Schema):
    steer_rate_weight: float = _f(
        "weight of the penalty on steering changes between intervals [s]", default=1e-2, ge=0
    )
    torque_rate_weight: float = _f(
        "weight of the penalty on torque changes between intervals [s]", default=1e-2, ge=0
    )


class Solver(_Schema):
    linear_solver: Literal["mumps", "spral"] = _f("IPOPT's linear solver", default="mumps")
    max_iter: int = _f("IPOPT iteration limit [-]", default=3000, ge=1)
    tol: float = _f("IPOPT convergence tolerance [-]", default=1e-6, gt=0)
    acceptable_tol: float = _f("IPOPT acceptable tolerance [-]", default=1e-4, gt=0)
    max_wall_time_s: float = _f("wall-time limit of one solve [s]", default=3600.0, gt=0)
    continuation: bool = _f(
        "solve a mesh with a quarter of the intervals first and start the fine one from it (primal warm start), "
        "on meshes of 160 intervals or more [-]", default=True
    )
    multibody_coarse_spacing_m: float | None = _f(
        "the multibody model is solved first on meshes with half, a quarter, ... of the intervals, as long as "
        "their mean node spacing stays within this, each starting the next; null: on the configured mesh "
        "only [m]", default=2.5, gt=0)
    project_multibody_start: bool = _f(
        "before each multibody solve from the mapped double-track or a resampled coarser solution, re-solve the "
        "start's vertical states (chassis height, pitch, roll, their rates, suspension travels and rates) on their "
        "collocation equations (Newton, safeguarded by Levenberg-Marquardt); off by default: it helps on some "
        "tracks and leads to a slower path on others (docs/performance.md) [-]",
        default=False)
    threads: int = _f("threads for the mapped derivative evaluations [-]", default=2, ge=1, le=64)
    compile: bool = _f(
        "compile the per-interval derivatives with the C compiler (cached in ~/.cache/mltp)", default=True
    )
    ipopt_options: dict[str, Any] = _f(
        "further IPOPT options: its numerical options only (tolerances, barrier and line-search "
        "settings, MUMPS pivoting), each with a value of its kind",
        default_factory=dict,
    )

    @field_validator("ipopt_options")
    @classmethod
    def _numerical_options(cls, value: dict[str, Any]) -> dict[str, Any]:
        problems = [f"{name}: {problem}" for name, option in value.items()
                    if (problem := option_problem(name, option)) is not None]
        if problems:
            raise ValueError("; ".join(problems))
        return value


Sensitivity = Literal[tuple(SETUP_PARAMETERS)]  # type: ignore[valid-type]


class RunBody(_Schema):
    """A run config without its `car:` and `track:` keys (what the solve is asked to do)."""

    model: Literal["dt", "aba"] = _f(
        "vehicle model: dt (double track) or aba (multibody, warm-started from dt)", default="dt"
    )
    mesh: Mesh = _f("track-frame mesh and collocation scheme", default_factory=Mesh)
    start: Start = _f("initial conditions of an open sector (ignored on closed laps)", default_factory=Start)
    objective: Objective = _f("penalties added to the lap time", default_factory=Objective)
    solver: Solver = _f("IPOPT settings", default_factory=Solver)
    sensitivities: list[Sensitivity] = _f(  # type: ignore[valid-type]
        "setup parameters whose lap-time sensitivities are reported: " + ", ".join(SETUP_PARAMETERS),
        default_factory=list,
    )


class RunFile(RunBody):
    """A run config YAML file (e.g. `configs/demo.yaml`)."""

    car: str | CarFile = _f("path of the car YAML file, relative to this file (or the car inline)")
    track: str | TrackFile = _f("path of the track YAML file, relative to this file (or the track inline)")
