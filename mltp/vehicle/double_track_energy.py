"""Energy terms of the double-track model (`mltp.vehicle.double_track`), for an energy audit.

The model's energy is E = m (v_x^2 + v_y^2) / 2 + I_zz r^2 / 2 + I_w sum omega_i^2 / 2 (chassis in
the road plane, yaw, wheel spin). From its equations of motion,

    dE/dt = P_drive + P_brake + P_friction + P_drag + P_gravity

exactly: v_x X + v_y Y + r M_z is the power of the tyre forces at the contact points, sum of
F_w . v_w over the wheels (the same in every frame), and the wheels' I_w omega omega_dot =
omega (T_i - R F_x,w); so P_friction = sum F_x,w (v_x,w - R omega) + F_y,w v_y,w, whose
slip-dependent part (the forces less the Magic Formula's at zero slip) is <= 0, P_drive and
P_brake = sum omega_i T_i of each part of the split (paper eq. 18), P_drag = -D v_x,
P_gravity = m (g_x^C v_x + g_y^C v_y). The model's gravity acts in the road plane of the frame it
is given; the potential m g z of the road point under the CoM changes by what the car climbs,
including what the ribbon's banking lifts it by, n omega_x s_dot, which the planar model does not
see: their difference is what the double-track's kinematics miss.
"""
from __future__ import annotations

import casadi as ca

from mltp.vehicle import tyre
from mltp.vehicle.double_track import EXTRA, wheel_cambers, wheel_torques, wheel_velocities
from mltp.vehicle.model import ROAD_SIZE, VehicleModel
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams, setup_parameters
from mltp.vehicle.scales import car_scales

ENERGIES = ("kinetic", "wheel_spin")
POWERS = ("drive", "brake", "drag", "friction", "gravity")


def energy_function(car: CarParams, model: VehicleModel) -> ca.Function:
    """(x, z, u, road, p) -> (E (ENERGIES), P (POWERS), friction power of each wheel (4), its
    slip-dependent part (4, `mltp.vehicle.tyre.slip_power`))."""
    x, z = ca.SX.sym("x", model.nx), ca.SX.sym("z", model.nz)
    u, road, p = ca.SX.sym("u", model.nu), ca.SX.sym("road", ROAD_SIZE), ca.SX.sym("p", len(PARAMETER_FIELDS))
    sp = setup_parameters(p)
    xi, vx, vy, r = x[2], x[3], x[4], x[5]
    omega = x[6:10]
    outputs = model.outputs(x, z, u, road, p)
    extra = outputs[5]
    fx_w = [extra[EXTRA.index(f"Fx_{w}")] for w in ("fl", "fr", "rl", "rr")]
    fy_w = [extra[EXTRA.index(f"Fy_{w}")] for w in ("fl", "fr", "rl", "rr")]
    torques, t_drive = wheel_torques(u[0], sp["brake_balance"], car_scales(car).torque_split_eps)
    drive = ca.vertcat(0.0, 0.0, 0.5 * t_drive, 0.5 * t_drive)
    brake = torques - drive
    slip = [(vxw - car.wheel_radius * omega[i], vyw)
            for i, (vxw, vyw) in enumerate(wheel_velocities(car, vx, vy, r, u[1]))]
    friction = ca.vertcat(*[fx_w[i] * sx + fy_w[i] * sy for i, (sx, sy) in enumerate(slip)])
    fz = tyre.smooth_positive(outputs[4], car_scales(car).load_eps)  # the load the tyre forces take
    camber = wheel_cambers(car)
    slip_friction = ca.vertcat(*[tyre.slip_power(car.tyre, fz[i], camber[i], i % 2 == 0, fx_w[i], fy_w[i], sx, sy)
                                 for i, (sx, sy) in enumerate(slip)])
    g_s = road[3:6]
    g_cx = ca.cos(xi) * g_s[0] + ca.sin(xi) * g_s[1]
    g_cy = -ca.sin(xi) * g_s[0] + ca.cos(xi) * g_s[1]
    drag = 0.5 * car.rho_air * car.frontal_area * sp["cd"] * vx**2
    energy = ca.vertcat(0.5 * sp["mass"] * (vx**2 + vy**2) + 0.5 * car.inertia_zz * r**2,
                        0.5 * car.wheel_inertia * ca.sumsqr(omega))
    power = ca.vertcat(ca.dot(drive, omega), ca.dot(brake, omega), -drag * vx, ca.sum1(friction),
                       sp["mass"] * (g_cx * vx + g_cy * vy))
    return ca.Function("dt_energy", [x, z, u, road, p], [energy, power, friction, slip_friction],
                       ["x", "z", "u", "road", "p"], ["E", "P", "friction", "slip_friction"])
