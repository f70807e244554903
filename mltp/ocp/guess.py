"""Initial guess: a quasi-steady speed profile along the centre line.

The classic forward-backward integration: the cornering limit v_max(s) from
m v^2 |kappa| = mu (m g_n + L(v)) with L = 0.5 rho A cl v^2, then a forward pass with the drive
limit (tyre grip and power, minus drag and the slope) and a backward pass with the braking limit
(grip plus drag). `mu` is taken 15 % below the tyre's nominal peak to leave the optimiser room.
"""
from __future__ import annotations

import numpy as np

from mltp.track.frames import TrackFrames
from mltp.vehicle.params import CarParams
from mltp.vehicle.tyre import peak_friction

G = 9.81


def speed_profile(car: CarParams, frames: TrackFrames, v_start: float | None) -> tuple[np.ndarray, np.ndarray]:
    """(v, ax) at the nodes: speed [m/s] and longitudinal acceleration [m/s^2]."""
    s = frames.s
    kappa = np.abs(frames.omega[:, 2])
    g_s = frames.gravity_in_frame(G)
    g_n = np.maximum(-g_s[:, 2], 0.2 * G)  # gravity pressing the car onto the road
    mu = 0.85 * float(np.mean(peak_friction(car.tyre, car.mass * G / 4)))
    q_lift = 0.5 * car.rho_air * car.frontal_area * car.cl
    q_drag = 0.5 * car.rho_air * car.frontal_area * car.cd
    v_top = (car.max_power / q_drag) ** (1 / 3) if q_drag > 0 else np.inf  # no drag (cd = 0): no power limit on v
    denom = car.mass * kappa - mu * q_lift
    with np.errstate(divide="ignore", invalid="ignore"):
        v_corner = np.where(denom > 0, np.sqrt(mu * car.mass * g_n / np.maximum(denom, 1e-12)), v_top)
    v = np.minimum(v_corner, v_top)
    if v_start is not None and not frames.closed:
        v[0] = min(v[0], v_start)

    def grip(vi, i):
        lat = car.mass * vi**2 * kappa[i]
        total = mu * (car.mass * g_n[i] + q_lift * vi**2)
        return np.sqrt(max(total**2 - lat**2, 0.0))

    passes = 2 if frames.closed else 1
    for _ in range(passes):
        for i in range(len(s) - 1):  # forward: acceleration
            ds = s[i + 1] - s[i]
            vi = max(v[i], 1.0)
            f_drive = min(grip(vi, i) * (1 - car.a / car.wheelbase) * 1.2, car.max_power / vi,
                          car.max_drive_torque / car.wheel_radius)
            acc = (f_drive - q_drag * vi**2) / car.mass + g_s[i, 0]
            v[i + 1] = min(v[i + 1], np.sqrt(max(vi**2 + 2 * acc * ds, 1.0)))
        if frames.closed:
            v[0] = min(v[0], v[-1])
        for i in range(len(s) - 1, 0, -1):  # backward: braking
            ds = s[i] - s[i - 1]
            vi = max(v[i], 1.0)
            dec = (grip(vi, i) + q_drag * vi**2) / car.mass - g_s[i, 0]
            v[i - 1] = min(v[i - 1], np.sqrt(max(vi**2 + 2 * max(dec, 0.5) * ds, 1.0)))
        if frames.closed:
            v[-1] = min(v[-1], v[0])
    if v_start is not None and not frames.closed:
        v[0] = v_start
    ax = np.gradient(v**2, s) / 2
    return v, ax
