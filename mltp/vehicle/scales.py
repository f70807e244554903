"""The car's own magnitudes, from which every scale, smoothing width and nominal value is derived.

A car scaled by k in every mass, inertia, force, torque, power, frontal area and tyre Fz0 has the
same accelerations at every state, so the same lap; each quantity below scales with k or stays
put accordingly, and so do the NLP's scaling and the models' smoothing widths built from them.
"""
from __future__ import annotations

from dataclasses import dataclass

from mltp.vehicle.params import CarParams

G = 9.81

#: smoothing width of the drive/brake split T+ = max(T, 0) (paper eq. 18), as a share of the torque scale
TORQUE_SPLIT_SHARE = 0.02
#: smoothing width of max(F_z, 0) in the tyre loads, as a share of the static corner load
LOAD_SMOOTHING_SHARE = 0.03
#: slip control lets go of a wheel's slip as its load falls through this share of the corner load
LIFT_SHARE = 0.05
#: the speed scale of the NLP, as a share of the drag-limited top speed (about a lap's mean speed)
SPEED_SHARE = 0.5
#: with no drag, the top speed is taken where full power leaves this much acceleration [g]
FREE_ACCELERATION_G = 0.1


@dataclass(frozen=True)
class CarScales:
    weight: float  # m g [N]
    corner_load: float  # m g / 4, the static load of one tyre on a flat road [N]
    torque: float  # half the larger of the drive and brake torque limits [N m]
    top_speed: float  # where full power meets the aerodynamic drag [m/s]
    speed: float  # the NLP's speed scale [m/s]

    @property
    def torque_split_eps(self) -> float:
        return TORQUE_SPLIT_SHARE * self.torque

    @property
    def load_eps(self) -> float:
        return LOAD_SMOOTHING_SHARE * self.corner_load

    @property
    def lift_load(self) -> float:
        return LIFT_SHARE * self.corner_load


def top_speed(car: CarParams) -> float:
    """Drag-limited top speed on the level, (P / (rho A cd / 2))^(1/3); without drag, the speed at
    which full power accelerates the car by FREE_ACCELERATION_G."""
    q_drag = 0.5 * car.rho_air * car.frontal_area * car.cd
    if q_drag > 0:
        return (car.max_power / q_drag) ** (1.0 / 3.0)
    return car.max_power / (FREE_ACCELERATION_G * car.mass * G)


def car_scales(car: CarParams) -> CarScales:
    weight = car.mass * G
    v_top = top_speed(car)
    return CarScales(weight=weight, corner_load=weight / 4.0,
                     torque=max(car.max_drive_torque, car.max_brake_torque) / 2.0,
                     top_speed=v_top, speed=SPEED_SHARE * v_top)
