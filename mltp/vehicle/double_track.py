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
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams, setup_parameters
from mltp.vehicle.quasi_steady import trim
from mltp.vehicle.scales import car_scales

STATES = ("s", "n", "xi", "vx", "vy", "r", "omega_fl", "omega_fr", "omega_rl", "omega_rr")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s")
CONTROLS = ("T", "delta")
CONTROL_UNITS = ("N m", "rad")
ALGEBRAIC = ("X", "Y")
EXTRA = ("ax", "ay", "Fx_fl", "Fx_fr", "Fx_rl", "Fx_rr", "Fy_fl", "Fy_fr", "Fy_rl", "Fy_rr",
         "slip_ratio_fl", "slip_ratio_fr", "slip_ratio_rl", "slip_ratio_rr",
         "slip_angle_fl", "slip_angle_fr", "slip_angle_rl", "slip_angle_rr", "power")
EXTRA_UNITS = ("m/s^2", "m/s^2") + ("N",) * 8 + ("-",) * 4 + ("rad",) * 4 + ("W",)

def wheel_torques(T, brake_balance, eps: float):
    """Paper eq. 18: drive T+ to the rear through an open differential, brake T- split by k_b; T+ is
    max(T, 0) smoothed over eps (`CarScales.torque_split_eps`)."""
    t_drive = tyre.smooth_positive(T, eps)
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


def slip_control_rows(car: CarParams, slip_ratios, fz=None):
    """Path rows (and their bounds) of `car.slip_control`: each slip ratio over the tyre's peak slip,
    within [-1, 1], so that every loaded wheel stays on the stable branch of F_x(kappa), where its
    fast spin mode (time constant I v / (R^2 K_x), far shorter than a mesh interval) decays; none
    without. Given the loads `fz` of a model whose wheels can leave the road (the multibody), each
    row is weighted by F_z / (F_z + F_lift) (`CarScales.lift_load`): a lifting wheel, whose spin
    moves the car no more, is let go. The double-track's quasi-static loads never lift a wheel off
    the road (its F_z >= 0 row), so it keeps the plain rows."""
    if not car.slip_control:
        return ca.SX(0, 1), np.zeros(0), np.zeros(0)
    weight = 1.0 if fz is None else fz / (fz + car_scales(car).lift_load)
    return weight * slip_ratios / tyre.peak_slip_ratio(car.tyre), -np.ones(4), np.ones(4)


def wheel_steer(car: CarParams, delta) -> list:
    """Steer angle of each wheel (FL, FR, RL, RR): the steering-wheel angle over the ratio at the front."""
    delta_w = delta / car.steering_ratio
    return [delta_w, delta_w, 0.0, 0.0]


def wheel_velocities(car: CarParams, vx, vy, r, delta) -> list[tuple]:
    """(v_x, v_y) of each wheel's contact point in its own (steered) wheel frame, from the CoM's
    velocity (vx, vy) and the yaw rate r in {C} (Guiggiani sec. 3.2.7)."""
    out = []
    for (x_i, y_i), steer in zip(wheel_positions(car), wheel_steer(car, delta)):
        vix, viy = vx - r * y_i, vy + r * x_i
        c, s = ca.cos(steer), ca.sin(steer)
        out.append((c * vix + s * viy, -s * vix + c * viy))
    return out


def wheel_positions(car: CarParams) -> np.ndarray:
    """(4, 2) contact-point positions (x, y) in {C}, FL, FR, RL, RR."""
    tf, tr = car.track_front / 2, car.track_rear / 2
    return np.array([[car.a, tf], [car.a, -tf], [-car.b, tr], [-car.b, -tr]])


def wheel_cambers(car: CarParams) -> tuple:
    """The static camber of each wheel, FL, FR, RL, RR [rad]: the axle's, mirrored on the right."""
    return (car.camber_front, -car.camber_front, car.camber_rear, -car.camber_rear)


def build(car: CarParams) -> VehicleModel:
    x = ca.SX.sym("x", len(STATES))
    z = ca.SX.sym("z", len(ALGEBRAIC))
    u = ca.SX.sym("u", len(CONTROLS))
    road = ca.SX.sym("road", ROAD_SIZE)
    p = ca.SX.sym("p", len(PARAMETER_FIELDS))
    sp = setup_parameters(p)
    scales = car_scales(car)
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
    fz_tyre = tyre.smooth_positive(fz, scales.load_eps)
    torques, t_drive = wheel_torques(T, sp["brake_balance"], scales.torque_split_eps)
    steer = wheel_steer(car, delta)
    camber = wheel_cambers(car)
    pos = wheel_positions(car)

    fx_c, fy_c, fx_w, fy_w, kap, alp = [], [], [], [], [], []
    yaw_moment = 0
    for i, (vxw, vyw) in enumerate(wheel_velocities(car, vx, vy, r, delta)):
        cd_, sd_ = ca.cos(steer[i]), ca.sin(steer[i])
        k_i, a_i = tyre.slips(vxw, vyw, omega[i], car.wheel_radius)
        fxw, fyw = tyre.wheel_forces(car.tyre, fz_tyre[i], k_i, a_i, camber[i], left=i % 2 == 0)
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
    rows, path_lb, path_ub = slip_control_rows(car, ca.vertcat(*kap))
    path = ca.Function("path", [x, z, u, road, p], [ca.vertcat(power / sp["max_power"], fz / scales.corner_load, rows)],
                       ["x", "z", "u", "road", "p"], ["g"])
    path_lb = np.r_[-np.inf, 0, 0, 0, 0, path_lb]
    path_ub = np.r_[1.0, np.inf, np.inf, np.inf, np.inf, path_ub]

    frame = ca.SX.sym("frame", FRAME_SIZE)
    s_k, _, _ = unpack_frame(frame)
    track_position = ca.Function("track_position", [x, frame], [s - s_k, n], ["x", "frame"], ["ds", "n"])
    reference = ca.Function("reference", [frame], [ca.vertcat(s_k, ca.DM.zeros(len(STATES) - 1))],
                            ["frame"], ["x_ref"])
    extra = ca.vertcat(ax, ay, *fx_w, *fy_w, *kap, *alp, power)
    outputs = ca.Function("outputs", [x, z, u, road, p],
                          [ca.sqrt(vx**2 + vy**2), vx, vy, r, fz, extra],
                          ["x", "z", "u", "road", "p"], ["speed", "vx", "vy", "yaw_rate", "Fz", "extra"])

    v_ref = scales.speed
    # n on the car's overall width, xi, v_y and r on the order of their values in a corner
    state_scale = np.array([1.0, 2 * car.half_width, 0.2, v_ref, 1.0, 1.0] + [v_ref / car.wheel_radius] * 4)
    control_scale = np.array([scales.torque, car.max_steer / 2])
    setup = {name: getattr(car, name) for name in PARAMETER_FIELDS}
    Xs, Ys, vs, gzs, Ts = (ca.SX.sym(name) for name in ("X", "Y", "v", "g_z", "T"))
    loads = ca.Function("loads", [Xs, Ys, vs, gzs], [vertical_loads(car, setup, Xs, Ys, 0.0, gzs, vs)])
    split = ca.Function("split", [Ts], [wheel_torques(Ts, car.brake_balance, scales.torque_split_eps)[0]])

    def initial_guess(frames, v, kappa, ax_guess, n=None):
        """States, algebraic variables and controls of the quasi-steady trim (`quasi_steady.trim`)
        along speed profile v at lateral offsets n (default the centre line)."""
        m = len(frames.s)
        gravity = frames.gravity_in_frame(9.81)
        st = trim(car, v, kappa, ax_guess, gravity,
                  lambda X, Y, v_, gz: np.asarray(loads.map(m)(X, Y, v_, gz)).T,
                  lambda T_: np.asarray(split.map(m)(T_)).T)
        xg = np.zeros((m, len(STATES)))
        xg[:, 0] = frames.s
        xg[:, 1] = 0.0 if n is None else n
        xg[:, 3] = v
        xg[:, 4] = st.v_y
        xg[:, 5] = st.r
        xg[:, 6:10] = st.omega
        zg = np.column_stack([st.X, st.Y])
        ug = np.column_stack([st.T, st.delta])
        return xg, zg, ug

    return VehicleModel(
        name="dt",
        state_names=STATES, state_units=STATE_UNITS, state_scale=state_scale,
        state_lb=np.array([-np.inf, -np.inf, -np.pi / 2, 1.0, -np.inf, -np.inf] + [0.0] * 4),
        state_ub=np.full(len(STATES), np.inf),
        control_names=CONTROLS, control_units=CONTROL_UNITS, control_scale=control_scale,
        control_lb=np.array([-car.max_brake_torque, -car.max_steer]),
        control_ub=np.array([car.max_drive_torque, car.max_steer]),
        alg_names=ALGEBRAIC, alg_scale=np.array([scales.weight, scales.weight]),
        param_names=PARAMETER_FIELDS,
        param_values=np.array([getattr(car, f) for f in PARAMETER_FIELDS], dtype=float),
        dynamics=dynamics, path=path, path_lb=path_lb, path_ub=path_ub,
        track_position=track_position, reference=reference, outputs=outputs,
        output_extra_names=EXTRA, output_extra_units=EXTRA_UNITS,
        periodic=np.array([name != "s" for name in STATES]),
        # the wheel-spin rows in units of the torque scale: I omega_dot against T - R F_x
        row_scale=np.array([1.0] * 6 + [max(1.0, scales.torque / (car.wheel_inertia * state_scale[6]))] * 4),
        # straight-line running at v0: no sideslip or yaw rate, wheels rolling (omega = v0 / R); left free,
        # the wheels' spin energy is free energy the optimiser dumps into the car at the start
        start_state=lambda v0, x_ref0: {STATES.index("vx"): v0, STATES.index("vy"): 0.0, STATES.index("r"): 0.0,
                                **{STATES.index(f"omega_{c}"): v0 / car.wheel_radius for c in ("fl", "fr", "rl", "rr")}},
        initial_guess=initial_guess,
    )
