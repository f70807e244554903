"""Quasi-steady trim of the double-track along a speed profile: the states, forces and controls
that hold the car on a path of curvature kappa at speed v and acceleration a_x.

For the NLP's start (`double_track.build(...).initial_guess`): tyre forces that balance the
chassis (Guiggiani sec. 7.3 with the yaw and wheel-spin accelerations neglected), wheel loads
from the same quasi-static transfers as the model, and the slips that make the Magic Formula
give those forces, so that the start satisfies the wheel-spin and algebraic equations closely
instead of starting every wheel at zero slip under full torque.

    X = m a_x + D - m g_x,   Y = m v^2 kappa - m g_y,   Fy_front = Y b / l,   Fy_rear = Y a / l
    kappa_i = Fx0_i^-1(T_i / R),   alpha_axle = (Fy0_left + Fy0_right)^-1(Fy_axle)   (pure slip, rising branch)
    r = v kappa,   v_y = r b - alpha_r v,   delta_w = alpha_f + (v_y + r a) / v    (small angles)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mltp.vehicle import tyre
from mltp.vehicle.params import CarParams

G = 9.81
#: the slips searched for the rising branch of the Magic Formula: |kappa| and |alpha| [rad] up to this
SLIP_RANGE = 0.5
#: target forces are held within this share of the tyre's peak (a guess stays on the rising branch)
PEAK_SHARE = 0.95


@dataclass(frozen=True)
class Trim:
    X: np.ndarray  # (m,) total longitudinal tyre force in {C} [N]
    Y: np.ndarray  # (m,) total lateral tyre force [N]
    T: np.ndarray  # (m,) drive (+) / brake (-) command [N m]
    delta: np.ndarray  # (m,) steering-wheel angle [rad]
    r: np.ndarray  # (m,) yaw rate [rad/s]
    v_y: np.ndarray  # (m,) lateral velocity in {C} [m/s]
    omega: np.ndarray  # (m, 4) wheel spin rates FL, FR, RL, RR [rad/s]


GRID = np.linspace(-SLIP_RANGE, SLIP_RANGE, 401)


def invert_rising(curves: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Per row of `curves` (m, len(GRID)), the force on the slips GRID, the slip at which it equals
    target: on the branch through slip 0 that rises to the positive peak and falls to the negative
    one (targets beyond PEAK_SHARE of the peaks are held there)."""
    zero = len(GRID) // 2
    out = np.empty(len(target))
    for i, row in enumerate(curves):
        hi = zero + int(np.argmax(row[zero:]))
        lo = int(np.argmin(row[:zero + 1]))
        branch = row[lo:hi + 1]
        goal = np.clip(target[i], PEAK_SHARE * branch[0], PEAK_SHARE * branch[-1])
        out[i] = np.interp(goal, np.maximum.accumulate(branch), GRID[lo:hi + 1])
    return out


def _on_grid(force, fz: np.ndarray) -> np.ndarray:
    """force(loads, slips) for each load (rows) against GRID (columns)."""
    loads, slips = np.broadcast_arrays(fz[:, None], GRID[None, :])
    return np.asarray(force(loads.copy(), slips.copy()), dtype=float)


def trim(car: CarParams, v: np.ndarray, kappa: np.ndarray, a_x: np.ndarray, gravity: np.ndarray,
         loads, wheel_torques) -> Trim:
    """The trim along (v, kappa, a_x) at the nodes; `gravity` (m, 3) in each node frame, `loads(X, Y, v,
    g_z)` and `wheel_torques(T)` the double-track's (its quasi-static transfers and torque split)."""
    m, R = car.mass, car.wheel_radius
    drag = 0.5 * car.rho_air * car.frontal_area * car.cd * v**2
    X = m * a_x + drag - m * gravity[:, 0]
    Y = m * v**2 * kappa - m * gravity[:, 1]
    T = np.clip(X * R, -car.max_brake_torque, car.max_drive_torque)
    drive = np.maximum(T, 0.0)
    over = drive * v / R > car.max_power
    T = np.where(over, car.max_power * R / np.maximum(v, 1.0), T)
    X = np.where(T > 0, T / R, X)
    fz = np.maximum(loads(X, Y, v, gravity[:, 2]), 0.05 * m * G / 4)  # (m, 4)
    torques = wheel_torques(T)  # (m, 4)
    camber = np.array([car.camber_front, -car.camber_front, car.camber_rear, -car.camber_rear])

    slip_ratio = np.column_stack([
        invert_rising(_on_grid(lambda f_, k_: tyre.pure_longitudinal(car.tyre, f_, k_, 0.0), fz[:, i]), torques[:, i] / R)
        for i in range(4)])

    def lateral(i):
        return _on_grid(lambda f_, a_: tyre.pure_lateral(car.tyre, f_, a_, camber[i]), fz[:, i])
    alpha_f = invert_rising(lateral(0) + lateral(1), Y * car.b / car.wheelbase)  # one slip angle per axle
    alpha_r = invert_rising(lateral(2) + lateral(3), Y * car.a / car.wheelbase)
    r = v * kappa
    v_y = r * car.b - alpha_r * v
    delta_w = alpha_f + (v_y + r * car.a) / v
    delta = np.clip(car.steering_ratio * delta_w, -car.max_steer, car.max_steer)
    y = np.array([car.track_front, -car.track_front, car.track_rear, -car.track_rear]) / 2
    omega = (v[:, None] - r[:, None] * y[None, :]) * (1 + slip_ratio) / R
    return Trim(X=X, Y=Y, T=T, delta=delta, r=r, v_y=v_y, omega=omega)
