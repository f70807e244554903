"""Vehicle parameters as frozen dataclasses (SI units throughout).

Physics code reads these; it never sees pydantic. `mltp.config.build` turns a validated car YAML
into a `CarParams`. Parameters that sweeps vary (brake balance, aero balance, downforce
coefficient, mass) are listed in `SETUP_PARAMETERS` and enter the NLP as parameters `p`.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from mltp.vehicle.tyre_params import MagicFormula


@dataclass(frozen=True)
class CarParams:
    """Everything the double-track model needs. Lengths [m], masses [kg], angles [rad]."""

    name: str
    mass: float  # total, driver included [kg]
    inertia_xx: float  # chassis principal inertias about the CoM [kg m^2]
    inertia_yy: float
    inertia_zz: float
    cog_height: float  # CoM height above the ground [m]
    wheelbase: float  # l = a + b [m]
    a: float  # CoM to front axle [m]
    track_front: float  # t_f [m]
    track_rear: float  # t_r [m]
    roll_stiffness_front: float  # front share of the total roll stiffness [-]
    half_width: float  # half the car's overall width, the margin to the track edge [m]
    wheel_radius: float  # loaded rolling radius R [m]
    wheel_inertia: float  # spin inertia of one wheel about its axle [kg m^2]
    wheel_mass: float  # rim + tyre [kg]
    steering_ratio: float  # steering-wheel angle / front-wheel angle [-]
    max_steer: float  # steering-wheel angle limit [rad]
    camber_front: float  # static camber (negative leans the top inwards) [rad]
    camber_rear: float
    rho_air: float  # [kg/m^3]
    frontal_area: float  # [m^2]
    cd: float  # drag coefficient [-]
    cl: float  # downforce coefficient (positive pushes the car down) [-]
    aero_balance: float  # k_a: front share of the downforce [-]
    brake_balance: float  # k_b: front share of the brake torque [-]
    max_brake_torque: float  # total brake torque at the wheels [N m]
    max_drive_torque: float  # total drive torque at the rear wheels [N m]
    max_power: float  # [W]
    tyre: MagicFormula
    slip_control: bool = True  # traction control and ABS: slip ratios within the tyre's peak slip

    @property
    def b(self) -> float:
        """CoM to rear axle [m]."""
        return self.wheelbase - self.a


# Setup values that can enter the NLP as parameters p (dotted car-YAML path -> CarParams field).
SETUP_PARAMETERS: dict[str, str] = {
    "car.brakes.balance": "brake_balance",
    "car.aero.balance": "aero_balance",
    "car.aero.cl": "cl",
    "car.aero.cd": "cd",
    "car.chassis.mass_kg": "mass",
    "car.powertrain.max_power_W": "max_power",
}

PARAMETER_FIELDS: tuple[str, ...] = tuple(dict.fromkeys(SETUP_PARAMETERS.values()))


def setup_parameters(p) -> dict:
    """The setup-parameter vector p (`PARAMETER_FIELDS` order) as a mapping name -> entry."""
    return {name: p[i] for i, name in enumerate(PARAMETER_FIELDS)}


def car_field_names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(CarParams))
