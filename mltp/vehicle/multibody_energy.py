"""The multibody's energy and the power of every force on it: the terms of the energy audit.

Energy E = T + V_g + V_s + V_t: the kinetic energy of the chassis, knuckles and wheels
(1/2 V^T M V, body twists and spatial inertias of `mltp.vehicle.multibody`), their potential in
gravity, the springs' 1/2 k_s (l - l_0)^2 and the tyres' elastic potential V_t(d), the integral of
the smoothed elastic load smooth_positive(k_t d, eps) over the deflection,

    V_t(d) = (f^2 + f sqrt(f^2 + eps^2) + eps^2 asinh(f / eps)) / (4 k_t),   f = k_t d.

Power of each force (a wrench W on a body of twist V gives W . V): drive (on the wheels, its
reaction on the chassis), brakes (wheel against knuckle: T_b omega), aerodynamic drag and
downforce (the downforce's moment about the CoM pitches the car), tyre friction (F_x, F_y at the
contact point against the wheel's material velocity there; its slip-dependent part, the force less
the Magic Formula's force at zero slip, is <= 0, the rest the camber thrust's and shifts' power),
tyre damping (the normal load less its elastic part, against d_dot) and suspension damping
(-c_d l_dot^2). The road's power is sm(k_t d) (d_dot_true - d_dot), d_dot_true the rate of the
deflection along the trajectory (`deflection_rates`) and d_dot the contact's -n . v_P: zero on a
fixed road, whatever moves the plane otherwise (the paper's frame planes).
"""
from __future__ import annotations

import casadi as ca

from mltp.spatial import Ad_star, rotation, translation
from mltp.vehicle import tyre as tyre_model
from mltp.vehicle.contact import road_patch, tyre_contact
from mltp.vehicle.model import ROAD_SIZE
from mltp.vehicle.multibody import N_STATES, tree_kinematics
from mltp.vehicle.multibody_model import E_Y, I_OMEGA, I_Z, I_ZDOT, MultibodyVehicle
from mltp.vehicle.params import PARAMETER_FIELDS, setup_parameters

ENERGIES = ("kinetic", "potential", "spring", "tyre")
POWERS = ("drive", "brake", "drag", "downforce", "friction", "tyre_damping", "suspension_damping")


def tyre_potential(d, k_t: float, eps: float):
    """V_t(d), the elastic potential of the smoothed tyre load (its derivative is sm(k_t d))."""
    f = k_t * d
    return (f * f + f * ca.sqrt(f * f + eps * eps) + eps * eps * ca.asinh(f / eps)) / (4.0 * k_t)


def energy_function(mv: MultibodyVehicle, l0) -> ca.Function:
    """(x, u, road, p) -> (energies (4, `ENERGIES`), powers (7, `POWERS`), friction power per wheel
    (4), deflections d (4), elastic loads sm(k_t d) (4), contact deflection rates d_dot (4), the
    friction power's slip-dependent part per wheel (4, `mltp.vehicle.tyre.slip_power`))."""
    x, u = ca.SX.sym("x", N_STATES), ca.SX.sym("u", 2)
    road, p = ca.SX.sym("road", ROAD_SIZE), ca.SX.sym("p", len(PARAMETER_FIELDS))
    sp, tree, t = setup_parameters(p), mv.tree, mv.tyre
    delta = u[1]
    kin = tree_kinematics(tree, x, delta, 0.0, 0.0)
    g = ca.DM(tree.gravity)
    M_b, M_h, M_w = tree.M_b, tree.M_h, tree.M_w
    V_b = kin.V_b
    kinetic = 0.5 * ca.dot(V_b, M_b @ V_b)
    potential = -tree.chassis_mass * ca.dot(g, translation(kin.g_gb))
    spring = 0.0
    tyre_energy = 0.0
    drive, brake, _ = mv.wheel_torques(u[0], sp)
    v_air = x[6:9] + ca.cross(x[9:12], ca.DM(mv.cog))
    W_drag, W_down = mv.aero_wrenches(sp, v_air)
    p_drive = p_brake = p_friction_total = p_tyre_damping = p_susp_damping = 0.0
    friction, slip_friction, deflection, elastic, rate = [], [], [], [], []
    patch = road_patch(road)
    for k, c in enumerate(kin.corners):
        kinetic += 0.5 * ca.dot(c.V_h, M_h @ c.V_h) + 0.5 * ca.dot(c.V_w, M_w @ c.V_w)
        potential -= (tree.knuckle_mass + tree.wheel_mass) * ca.dot(g, translation(c.g_gh))
        joint = tree.joints[k]
        z, zdot = x[I_Z + k], x[I_ZDOT + k]
        length = joint.spring_length(z, delta)
        l_dot = joint.spring_length.derivative(1, 0, z, delta) * zdot
        spring += 0.5 * mv.spring_rate[k] * (length - l0[k]) ** 2
        p_susp_damping -= mv.damping[k] * l_dot * l_dot
        p_drive += drive[k] * ca.dot(E_Y, c.V_w) - ca.dot(Ad_star(c.joint.g_bh) @ (E_Y * drive[k]), V_b)
        p_brake += brake[k] * x[I_OMEGA + k]
        contact = tyre_contact(t, c.g_gh, c.V_h, x[I_OMEGA + k], patch, left=k % 2 == 0)
        R, hub = rotation(c.g_gh), translation(c.g_gh)
        r_h = R.T @ (contact.point - hub)
        v_wheel = R @ (c.V_w[0:3] + ca.cross(c.V_w[3:6], r_h))  # the wheel's material point at O_n
        slip_x, slip_y = ca.dot(contact.x_n, v_wheel), ca.dot(contact.y_n, v_wheel)
        p_fric = contact.fx * slip_x + contact.fy * slip_y
        slip_friction.append(tyre_model.slip_power(t.mf, contact.fz, contact.camber, k % 2 == 0, contact.fx,
                                                   contact.fy, slip_x, slip_y))
        sm_elastic = tyre_model.smooth_positive(t.radial_stiffness * contact.deflection, t.load_eps)
        p_tyre_damping += -(contact.fz - sm_elastic) * contact.deflection_rate
        tyre_energy += tyre_potential(contact.deflection, t.radial_stiffness, t.load_eps)
        friction.append(p_fric)
        deflection.append(contact.deflection)
        elastic.append(sm_elastic)
        rate.append(contact.deflection_rate)
        p_friction_total += p_fric
    p_drag, p_down = ca.dot(W_drag, V_b), ca.dot(W_down, V_b)
    energies = ca.vertcat(kinetic, potential, spring, tyre_energy)
    powers = ca.vertcat(p_drive, p_brake, p_drag, p_down, p_friction_total, p_tyre_damping, p_susp_damping)
    return ca.Function("energy", [x, u, road, p],
                       [energies, powers, ca.vertcat(*friction), ca.vertcat(*deflection),
                        ca.vertcat(*elastic), ca.vertcat(*rate), ca.vertcat(*slip_friction)],
                       ["x", "u", "road", "p"], ["E", "P", "friction", "d", "elastic", "d_dot", "slip_friction"])


def deflection_rates(energy: ca.Function) -> ca.Function:
    """(x, u, road, p, x_dot, road_dot) -> d_dot_true (4): the time derivative of the deflections
    along a trajectory whose state moves at x_dot over road data moving at road_dot."""
    x, u = ca.SX.sym("x", N_STATES), ca.SX.sym("u", 2)
    road, p = ca.SX.sym("road", ROAD_SIZE), ca.SX.sym("p", len(PARAMETER_FIELDS))
    xd, rd = ca.SX.sym("x_dot", N_STATES), ca.SX.sym("road_dot", ROAD_SIZE)
    d = energy(x, u, road, p)[3]
    return ca.Function("deflection_rates", [x, u, road, p, xd, rd],
                       [ca.jtimes(d, ca.vertcat(x, road), ca.vertcat(xd, rd))])
