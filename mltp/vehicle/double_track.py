"""Double-track vehicle model on the local road plane of a 3D ribbon.

Guiggiani, The Science of Vehicle Dynamics (3rd ed.), sec. 7.3 (the double-track model), with the
road plane of the track frame {S}: the car moves on the plane of {S}, rotated by the relative
heading xi about z_s (car frame {C}). Position on the ribbon is curvilinear (s, n, xi):

    s_dot  = (v_x cos xi - v_y sin xi) / (1 - n omega_z)
    n_dot  =  v_x sin xi + v_y cos xi
    xi_dot =  r - omega_z s_dot

with omega the ribbon's angular velocity per metre (`mltp.track.frames`). Chassis equations in
{C} (quasi-static pitch and roll):

    m (v_x_dot - r v_y) = X - D + m g_x^C,   m (v_y_dot + r v_x) = Y + m g_y^C,   I_zz r_dot = M_z

where X, Y are the sums of the tyre forces in {C}. The normal acceleration of the CoM,
a_z = w_x v_y - w_y v_x with w = s_dot omega (in {C}) the ribbon's rotation, enters the total
normal load sum Fz = m (a_z - g_z^C) + L (crests unload the car, dips load it). Load transfers follow
from the quasi-static pitch and roll balance about the CoM with the tyre forces acting at the ground:
longitudinal dFz = h X / l per axle, lateral dFz_f = e_f h Y / t_f, dFz_r = (1 - e_f) h Y / t_r,
with e_f the front share of roll stiffness (roll-centre geometry is neglected). Because X, Y depend
on the loads through the tyres, (X, Y) are algebraic variables z with residual
(X - sum Fx_i, Y - sum Fy_i): the model is a semi-explicit DAE of index 1.

Torque split (paper eq. 18): T = T+ + T-, T+ = smooth max(T, 0) drives the rear wheels through an
open differential (T+/2 each); T- brakes, a share k_b at the front. Aero drag D and downforce L
grow with v_x^2; the downforce is split by k_a (front share). Power limit T+ (w_RL + w_RR)/2 <= P.
Neglected: rolling resistance, the gyroscopic moments of the ribbon's pitch and roll rates, the
self-aligning moment, roll-centre jacking.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mltp.vehicle import tyre
from mltp.vehicle.model import FRAME_SIZE, ROAD_SIZE, VehicleModel, unpack_frame
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams

STATES = ("s", "n", "xi", "vx", "vy", "r", "omega_fl", "omega_fr", "omega_rl", "omega_rr")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s")
CONTROLS = ("T", "delta")
CONTROL_UNITS = ("N m", "rad")
ALGEBRAIC = ("X", "Y")
EXTRA = ("ax", "ay", "Fx_fl", "Fx_fr", "Fx_rl", "Fx_rr", "Fy_fl", "Fy_fr", "Fy_rl", "Fy_rr",
         "slip_ratio_fl", "slip_ratio_fr", "slip_ratio_rl", "slip_ratio_rr",
         "slip_angle_fl", "slip_angle_fr", "slip_angle_rl", "slip_angle_rr", "power")
EXTRA_UNITS = ("m/s^2", "m/s^2") + ("N",) * 8 + ("-",) * 4 + ("rad",) * 4 + ("W",)

# [N m] smoothing of T+ = max(T, 0) (`wheel_torques`): smooth_positive's error, at most eps/2 at T = 0
# (the rear axle driven with 12.5 N m against 12.5 N m of brake torque split by k_b), decays like
# eps^2/(4 T) (0.4 N m of brake torque at full power at 46 m/s, 400 N m). At 5 N m the bend was
# 0.004 wide in the scaled control (scale 1,200 N m on the FSAE car): at a coasting point of
# Panorama's 2 m multibody level (s = 1781 m) Newton's full steps jumped across it, T going +20, -12,
# +22, -12 N m, and the level cycled for up to 140 iterations. At 25 N m, no cycle
# (`benchmarks/bench_aba.py`, MUMPS on scipy's OpenBLAS, two runs per track with the same iteration
# counts): Panorama's 2 m level 45 iterations against 187, its double-track's coarse mesh 49 against
# 100; sector times 0.025-0.028 % (13 ms) longer than at 5 N m. A split exact outside +-40 N m (a C2
# quartic inside, about the same peak curvature) kept the 5 N m optima but was slower, one run per
# track: Panorama's 2 m level 103 iterations against 45, the hill-climb's double-track 112 against 79
# and its 2 m level 94 against 66.
TORQUE_SPLIT_EPS = 25.0
FZ_EPS = 20.0  # [N] smoothing of the load fed to the tyre (error < 0.3 N above 400 N)


def _setup(p) -> dict:
    return {name: p[i] for i, name in enumerate(PARAMETER_FIELDS)}


def wheel_torques(T, brake_balance):
    """Paper eq. 18: drive T+ to the rear through an open differential, brake T- split by k_b."""
    t_drive = tyre.smooth_positive(T, TORQUE_SPLIT_EPS)
    t_brake = T - t_drive
    front = 0.5 * brake_balance * t_brake
    rear = 0.5 * t_drive + 0.5 * (1 - brake_balance) * t_brake
    return ca.vertcat(front, front, rear, rear), t_drive


def vertical_loads(car: CarParams, sp: dict, X, Y, normal_accel, g_z, v_x):
    """Quasi-static tyre loads (FL, FR, RL, RR) from the force balances described above."""
    l, a, b, h = car.wheelbase, car.a, car.b, car.cog_height
    lift = 0.5 * car.rho_air * car.frontal_area * sp["cl"] * v_x**2
    w0 = sp["mass"] * (normal_accel - g_z)
    front = (w0 * b - h * X) / l + sp["aero_balance"] * lift
    rear = (w0 * a + h * X) / l + (1 - sp["aero_balance"]) * lift
    dz_f = car.roll_stiffness_front * h * Y / car.track_front
    dz_r = (1 - car.roll_stiffness_front) * h * Y / car.track_rear
    return ca.vertcat(0.5 * front - dz_f, 0.5 * front + dz_f, 0.5 * rear - dz_r, 0.5 * rear + dz_r)


def wheel_positions(car: CarParams) -> np.ndarray:
    """(4, 2) contact-point positions (x, y) in {C}, FL, FR, RL, RR."""
    tf, tr = car.track_front / 2, car.track_rear / 2
    return np.array([[car.a, tf], [car.a, -tf], [-car.b, tr], [-car.b, -tr]])


def build(car: CarParams) -> VehicleModel:
    x = ca.SX.sym("x", len(STATES))
    z = ca.SX.sym("z", len(ALGEBRAIC))
    u = ca.SX.sym("u", len(CONTROLS))
    road = ca.SX.sym("road", ROAD_SIZE)
    p = ca.SX.sym("p", len(PARAMETER_FIELDS))
    sp = _setup(p)
    s, n, xi, vx, vy, r = (x[i] for i in range(6))
    omega = x[6:10]
    X, Y = z[0], z[1]
    T, delta = u[0], u[1]
    om_s, g_s = road[0:3], road[3:6]
    c, sn = ca.cos(xi), ca.sin(xi)

    # kinematics on the ribbon
    s_dot = (vx * c - vy * sn) / (1 - n * om_s[2])
    n_dot = vx * sn + vy * c
    xi_dot = r - om_s[2] * s_dot
    # ribbon rotation and gravity in {C}
    w_cx = s_dot * (c * om_s[0] + sn * om_s[1])
    w_cy = s_dot * (-sn * om_s[0] + c * om_s[1])
    g_cx = c * g_s[0] + sn * g_s[1]
    g_cy = -sn * g_s[0] + c * g_s[1]
    g_cz = g_s[2]
    normal_accel = w_cx * vy - w_cy * vx

    fz = vertical_loads(car, sp, X, Y, normal_accel, g_cz, vx)
    fz_tyre = tyre.smooth_positive(fz, FZ_EPS)
    torques, t_drive = wheel_torques(T, sp["brake_balance"])
    delta_w = delta / car.steering_ratio
    steer = [delta_w, delta_w, 0.0, 0.0]
    camber = [car.camber_front, -car.camber_front, car.camber_rear, -car.camber_rear]
    pos = wheel_positions(car)

    fx_c, fy_c, fx_w, fy_w, kap, alp = [], [], [], [], [], []
    yaw_moment = 0
    for i in range(4):
        vix = vx - r * pos[i, 1]
        viy = vy + r * pos[i, 0]
        cd_, sd_ = ca.cos(steer[i]), ca.sin(steer[i])
        vxw = cd_ * vix + sd_ * viy
        vyw = -sd_ * vix + cd_ * viy
        k_i, a_i = tyre.slips(vxw, vyw, omega[i], car.wheel_radius)
        fxw, fyw = tyre.magic_formula(car.tyre, fz_tyre[i], k_i, a_i, camber[i])
        fxc = cd_ * fxw - sd_ * fyw
        fyc = sd_ * fxw + cd_ * fyw
        yaw_moment += pos[i, 0] * fyc - pos[i, 1] * fxc
        fx_c.append(fxc), fy_c.append(fyc), fx_w.append(fxw), fy_w.append(fyw)
        kap.append(k_i), alp.append(a_i)

    drag = 0.5 * car.rho_air * car.frontal_area * sp["cd"] * vx**2
    ax = (X - drag) / sp["mass"] + g_cx  # acceleration of the CoM in {C}, tyres + aero + gravity
    ay = Y / sp["mass"] + g_cy
    vx_dot = r * vy + ax
    vy_dot = -r * vx + ay
    r_dot = yaw_moment / car.inertia_zz
    omega_dot = (torques - car.wheel_radius * ca.vertcat(*fx_w)) / car.wheel_inertia
    xdot = ca.vertcat(s_dot, n_dot, xi_dot, vx_dot, vy_dot, r_dot, omega_dot)
    alg = ca.vertcat(X - sum(fx_c), Y - sum(fy_c))
    dynamics = ca.Function("dynamics", [x, z, u, road, p], [xdot, alg],
                           ["x", "z", "u", "road", "p"], ["xdot", "alg"])

    power = t_drive * 0.5 * (omega[2] + omega[3])
    path = ca.Function("path", [x, z, u, road, p], [ca.vertcat(power / sp["max_power"], fz / 1000.0)],
                       ["x", "z", "u", "road", "p"], ["g"])
    path_lb = np.array([-np.inf, 0, 0, 0, 0])
    path_ub = np.array([1.0, np.inf, np.inf, np.inf, np.inf])

    frame = ca.SX.sym("frame", FRAME_SIZE)
    s_k, _, _ = unpack_frame(frame)
    track_position = ca.Function("track_position", [x, frame], [s - s_k, n], ["x", "frame"], ["ds", "n"])
    reference = ca.Function("reference", [frame], [ca.vertcat(s_k, ca.DM.zeros(len(STATES) - 1))],
                            ["frame"], ["x_ref"])
    extra = ca.vertcat(ax, ay, *fx_w, *fy_w, *kap, *alp, power)
    outputs = ca.Function("outputs", [x, z, u, road, p],
                          [ca.sqrt(vx**2 + vy**2), vx, vy, r, fz, extra],
                          ["x", "z", "u", "road", "p"], ["speed", "vx", "vy", "yaw_rate", "Fz", "extra"])

    v_nom = 20.0
    state_scale = np.array([1.0, 2.0, 0.2, v_nom, 1.0, 1.0] + [v_nom / car.wheel_radius] * 4)
    control_scale = np.array([max(car.max_drive_torque, car.max_brake_torque) / 2, car.max_steer / 2])
    weight = car.mass * 9.81

    def initial_guess(frames, v, kappa, ax_guess):
        """States, algebraic variables and controls along the centre line for speed profile v."""
        m = len(frames.s)
        xg = np.zeros((m, len(STATES)))
        xg[:, 0] = frames.s
        xg[:, 3] = v
        xg[:, 5] = v * kappa
        xg[:, 6:10] = (v / car.wheel_radius)[:, None]
        zg = np.column_stack([car.mass * ax_guess, car.mass * v**2 * kappa])
        ug = np.column_stack([car.mass * ax_guess * car.wheel_radius,
                              car.steering_ratio * car.wheelbase * kappa])
        return xg, zg, ug

    return VehicleModel(
        name="dt",
        state_names=STATES, state_units=STATE_UNITS, state_scale=state_scale,
        state_lb=np.array([-np.inf, -np.inf, -np.pi / 2, 1.0, -np.inf, -np.inf] + [0.0] * 4),
        state_ub=np.full(len(STATES), np.inf),
        control_names=CONTROLS, control_units=CONTROL_UNITS, control_scale=control_scale,
        control_lb=np.array([-car.max_brake_torque, -car.max_steer]),
        control_ub=np.array([car.max_drive_torque, car.max_steer]),
        alg_names=ALGEBRAIC, alg_scale=np.array([weight, weight]),
        param_names=PARAMETER_FIELDS,
        param_values=np.array([getattr(car, f) for f in PARAMETER_FIELDS], dtype=float),
        dynamics=dynamics, path=path, path_lb=path_lb, path_ub=path_ub,
        track_position=track_position, reference=reference, outputs=outputs,
        output_extra_names=EXTRA, output_extra_units=EXTRA_UNITS,
        periodic=np.array([name != "s" for name in STATES]),
        # straight-line running at v0: no sideslip or yaw rate, wheels rolling (omega = v0 / R); left free,
        # the wheels' spin energy is free energy the optimiser dumps into the car at the start
        start_state=lambda v0, x_ref0: {STATES.index("vx"): v0, STATES.index("vy"): 0.0, STATES.index("r"): 0.0,
                                **{STATES.index(f"omega_{c}"): v0 / car.wheel_radius for c in ("fl", "fr", "rl", "rr")}},
        initial_guess=initial_guess,
    )
