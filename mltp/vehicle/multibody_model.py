"""The multibody (ABA) vehicle model behind the `VehicleModel` interface (name "aba").

Paper sec. 2-3: the chassis-knuckle-wheel tree of `mltp.vehicle.multibody` with fitted
double-wishbone joints (`mltp.vehicle.suspension`), the tyre contact of `mltp.vehicle.contact` and
the external wrenches of sec. 2.4:

- wheel k (eq. 17): tyre wrench, drive torque T_d (rear) and brake torque T_b about y_h, from
  `double_track.wheel_torques(T, brake_balance, eps)` (eq. 18, the same smoothed split);
- knuckle k (eq. 19): the brake reaction -T_b about y_h;
- chassis (eq. 20): the drive reactions -T_d moved to {B} with Ad*_{g_bh}, and the aero forces
  in wind axes (`aero_forces`): drag D = q cd against the car's velocity through the air at its
  CoM, downforce L = q cl perpendicular to it (in the plane of that velocity and z_b), split
  k_a / (1 - k_a) at the front and rear axles (at the CoM height), q = rho A |v|^2 / 2;
- weights of every body from `MultibodyParams.gravity` ({G}: (0, 0, -9.81));
- suspension k (eqs. 13-14): linear spring-damper along the fitted spring length l(z, delta),
  k_s (l - l0) + c_d l_dot, l0 such that the car rests at its design position (z = 0) under its
  static weight (solved at build time, `design_preload`).

Setup parameters p (`PARAMETER_FIELDS`): brake_balance, aero_balance, cl, cd and max_power enter
symbolically; the mass does not (the tree's inertias are fixed at build time: rebuild the model to
change the mass). The steer is piecewise constant per interval like the double-track's controls,
so deltadot = deltaddot = 0. No algebraic variables (nz = 0).

Road (`mltp.vehicle.model`): the tyres contact the road patch at the end of the road vector
(`mltp.vehicle.contact`: the ribbon surface where each wheel is, or a frame's plane); gravity is
taken from {G} (the road's gravity entries are that vector in {S}, redundant here) and the ribbon's
omega is not needed. `contact_reach`, the wheels' farthest distance from the CoM along the car
plus a wheel radius, sizes the patches. Neglected: anti-roll bars, bump stops, and the chassis'
compliance.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mltp.spatial import Ad_star
from mltp.spatial.so3 import rot_zyx
from mltp.track.ribbon import euler_zyx_to_rotation
from mltp.vehicle.contact import ContactForces, RoadPlane, TyreContact, road_patch, tyre_contact
from mltp.vehicle.double_track import EXTRA as DT_EXTRA
from mltp.vehicle.double_track import EXTRA_UNITS as DT_EXTRA_UNITS
from mltp.vehicle.double_track import slip_control_rows, wheel_torques
from mltp.vehicle.model import FRAME_SIZE, ROAD_SIZE, VehicleModel, unpack_frame
from mltp.vehicle.multibody import CORNERS, N_STATES, STATE_NAMES, MultibodyParams, aba
from mltp.vehicle.params import PARAMETER_FIELDS, CarParams, setup_parameters
from mltp.vehicle.suspension import SuspensionSetup
from mltp.vehicle.scales import car_scales

STATE_UNITS: tuple[str, ...] = (
    ("m",) * 3 + ("rad",) * 3 + ("m/s",) * 3 + ("rad/s",) * 3 + ("m",) * 4 + ("m/s",) * 4
    + ("rad/s",) * 4
)
CONTROLS = ("T", "delta")
CONTROL_UNITS = ("N m", "rad")
#: The double-track's outputs, then the cambers, tyre deflections, vertical acceleration and the
#: tyres' loaded radii (hub to contact point, the radius of their slip ratios).
EXTRA: tuple[str, ...] = DT_EXTRA + tuple(f"camber_{c.lower()}" for c in CORNERS) + tuple(
    f"deflection_{c.lower()}" for c in CORNERS
) + ("az",) + tuple(f"loaded_radius_{c.lower()}" for c in CORNERS)
EXTRA_UNITS: tuple[str, ...] = DT_EXTRA_UNITS + ("rad",) * 4 + ("m",) * 4 + ("m/s^2",) + ("m",) * 4

I_YAW, I_PITCH, I_ROLL = 3, 4, 5
I_VX = STATE_NAMES.index("vx_gb")
I_Z, I_ZDOT, I_OMEGA = 12, 16, 20
#: chassis height, pitch and roll, vz, wx and wy of its twist, the 4 travels and their rates: the
#: vertical dynamics, driven by the planar motion (position, yaw, vx, vy, wz) and the wheel speeds
VERTICAL_STATES = (2, I_PITCH, I_ROLL, I_VX + 2, I_VX + 3, I_VX + 4, *range(I_Z, I_Z + 4), *range(I_ZDOT, I_ZDOT + 4))
#: Accelerations that vanish at a static equilibrium on a flat road: vz, wx, wy, zddot (4).
STATIC_ROWS = (8, 9, 10, 16, 17, 18, 19)
E_Y = ca.DM([0.0, 0.0, 0.0, 0.0, 1.0, 0.0])
_NEWTON = {"abstol": 1e-10, "max_iter": 50}
_AIR_EPS = 1e-6  # [m/s] smooths |v| at rest (aero forces of order rho A eps^2: none)


@dataclass(frozen=True)
class MultibodyVehicle:
    """Everything the multibody model evaluates: tree, tyres, springs, aero points in {B}."""

    car: CarParams
    tree: MultibodyParams
    tyre: TyreContact
    spring_rate: tuple[float, ...]
    damping: tuple[float, ...]
    cog: np.ndarray  # the car's CoM in {B} [m]

    @classmethod
    def from_setup(cls, car: CarParams, suspension: SuspensionSetup) -> MultibodyVehicle:
        joints = suspension.joints(car.max_steer)
        tree = MultibodyParams.from_car(car, joints=joints, knuckle_mass=suspension.knuckle_mass)
        m_u = car.wheel_mass + suspension.knuckle_mass
        cog = m_u * tree.hub_positions().sum(axis=0) / car.mass
        weight = car.mass * -tree.gravity[2]
        k_t = suspension.tyre_radial_stiffness
        contact = TyreContact(
            mf=car.tyre,
            radial_stiffness=k_t,
            radial_damping=suspension.tyre_radial_damping,
            unloaded_radius=car.wheel_radius + 0.25 * weight / k_t,  # loaded radius at rest: R
            load_eps=car_scales(car).load_eps,
        )
        return cls(car, tree, contact, suspension.spring_rate, suspension.damping, cog)

    def wheel_torques(self, T, sp):
        """(drive (4), brake (4), T+): each wheel's drive and brake torque about y_h (eq. 18)."""
        torques, t_drive = wheel_torques(T, sp["brake_balance"], car_scales(self.car).torque_split_eps)
        drive = [0.0, 0.0, 0.5 * t_drive, 0.5 * t_drive]
        return drive, [torques[k] - drive[k] for k in range(4)], t_drive

    def aero_wrenches(self, sp, v_air):
        """(drag, downforce) wrenches on the chassis in {B}: drag at the CoM, the downforce split
        k_a / (1 - k_a) at the axles (their moment pitches the car)."""
        car = self.car
        f_drag, f_lift = aero_forces(car.rho_air * car.frontal_area, sp["cd"], sp["cl"], v_air)
        cog = ca.DM(self.cog)
        down = ((cog + ca.DM([car.a, 0.0, 0.0]), sp["aero_balance"] * f_lift),
                (cog - ca.DM([car.b, 0.0, 0.0]), (1 - sp["aero_balance"]) * f_lift))
        return (ca.vertcat(f_drag, ca.cross(cog, f_drag)),
                sum((ca.vertcat(f, ca.cross(r, f)) for r, f in down), ca.DM.zeros(6)))

    def spring_forces(self, x, delta, l0):
        """tau (4): the suspension springs' and dampers' generalised forces on the travels."""
        return ca.vertcat(*[
            j.spring_generalised_force(x[I_Z + k], x[I_ZDOT + k], delta, 0.0,
                                       self.spring_rate[k], l0[k], self.damping[k])
            for k, j in enumerate(self.tree.joints)
        ])

    def wrenches(self, x, T, delta, road, sp, l0, v_air, tyre: TyreContact):
        """(tau, W_be, W_he, W_we callable, contacts list filled when W_we is evaluated); road: what
        the tyres touch (`RoadPatch` or `RoadPlane`); v_air: the car's CoM velocity through the air
        (at rest) in {B}; T None: no drive or brake torque at all (not even the smoothed split's
        residue at T = 0)."""
        if T is None:
            drive = brake = [0.0] * 4
            t_drive = 0.0
        else:
            drive, brake, t_drive = self.wheel_torques(T, sp)
        tau = self.spring_forces(x, delta, l0)
        W_drag, W_down = self.aero_wrenches(sp, v_air)
        contacts: list[ContactForces] = []

        def W_be(kin):
            W = W_drag + W_down
            for k, c in enumerate(kin.corners):
                W = W - Ad_star(c.joint.g_bh) @ (E_Y * drive[k])
            return W

        def W_we(kin):
            for k, c in enumerate(kin.corners):
                contacts.append(tyre_contact(tyre, c.g_gh, c.V_h, x[I_OMEGA + k], road, left=k % 2 == 0))
            return ca.horzcat(*[contacts[k].W_h + E_Y * (drive[k] + brake[k]) for k in range(4)])

        W_he = ca.horzcat(*[-E_Y * brake[k] for k in range(4)])
        return tau, W_be, W_he, W_we, contacts, t_drive

    def xdot(self, x, u, road, sp, l0, v_air, tyre: TyreContact, torques: bool = True):
        """(x_dot, contacts, t_drive): the ABA with the wrenches above (deltadot = deltaddot = 0);
        without `torques`, u's torque command is ignored."""
        tau, W_be, W_he, W_we, contacts, t_drive = self.wrenches(
            x, u[0] if torques else None, u[1], road, sp, l0, v_air, tyre)
        x_dot = aba(self.tree, x, u[1], 0.0, 0.0, tau, W_be, W_he, W_we)
        return x_dot, contacts, t_drive

    def frictionless(self) -> TyreContact:
        return dataclasses.replace(self.tyre, mf=None)

    def accelerations_function(self, friction: bool, torques: bool = True) -> ca.Function:
        """SX Function (x, u, road_origin, road_normal, p, l0, v_aero) -> (x_dot, Fz (4), R_l (4):
        the tyres' loaded radii), for static solves: the air flows as if the car moved at v_aero
        along x_g (its velocity through the air R_gb^T (v_aero, 0, 0), whatever the state's twist);
        without `torques`, no drive or brake torque acts."""
        x, u = ca.SX.sym("x", N_STATES), ca.SX.sym("u", 2)
        o, n = ca.SX.sym("o", 3), ca.SX.sym("n", 3)
        p, l0, v_aero = ca.SX.sym("p", len(PARAMETER_FIELDS)), ca.SX.sym("l0", 4), ca.SX.sym("v_aero")
        tyre = self.tyre if friction else self.frictionless()
        v_air = rot_zyx(x[3:6]).T @ ca.vertcat(v_aero, 0.0, 0.0)
        x_dot, contacts, _ = self.xdot(x, u, RoadPlane(o, n), setup_parameters(p), l0, v_air, tyre, torques)
        return ca.Function("accelerations", [x, u, o, n, p, l0, v_aero],
                           [x_dot, ca.vertcat(*[c.fz for c in contacts]),
                            ca.vertcat(*[c.loaded_radius for c in contacts])],
                           ["x", "u", "o", "n", "p", "l0", "v_aero"], ["x_dot", "Fz", "R_l"])

    def design_preload(self) -> tuple[np.ndarray, np.ndarray]:
        """Spring free lengths l0 (4) putting the car at rest at z = 0 on a flat road, and that
        static state (24; chassis height, pitch and roll solved, everything else zero).

        Newton on (height, pitch, roll, l0) for zero vz_dot, wx_dot, wy_dot, zddot at rest with
        frictionless tyres (the other accelerations vanish by symmetry of the loads: all forces
        are vertical). No wheel torque acts, so that the design (and the code generated from it)
        is the same for every brake balance.
        """
        F = self.accelerations_function(friction=False, torques=False)
        p0 = self.setup_values()
        unknown = ca.SX.sym("y", 7)
        x = ca.vertcat(0.0, 0.0, unknown[0], 0.0, unknown[1], unknown[2], ca.SX.zeros(18))
        x_dot = F(x, ca.DM.zeros(2), ca.DM.zeros(3), ca.DM([0, 0, 1]), p0, unknown[3:7], 0.0)[0]
        newton = ca.rootfinder("preload", "newton", {"x": unknown, "g": x_dot[list(STATIC_ROWS)]},
                               _NEWTON)
        h0 = self.tyre.unloaded_radius - 0.25 * self.car.mass * 9.81 / self.tyre.radial_stiffness
        guess_l0 = []
        m_u = self.car.wheel_mass + self.tree.knuckle_mass
        corner = np.array([self.car.b, self.car.b, self.car.a, self.car.a]) / self.car.wheelbase
        for k, j in enumerate(self.tree.joints):
            l_k = float(j.spring_length(0.0, 0.0))
            l_z = float(j.spring_length.derivative(1, 0, 0.0, 0.0))
            load = 0.5 * corner[k] * self.car.mass * 9.81 - m_u * 9.81
            guess_l0.append(l_k - load / l_z / self.spring_rate[k])
        y0 = np.r_[h0 - self.tree.hub_positions()[0, 2], 0.0, 0.0, guess_l0]
        y = np.asarray(newton(y0, [])).ravel()
        x_static = np.zeros(N_STATES)
        x_static[[2, I_PITCH, I_ROLL]] = y[:3]
        return y[3:], x_static

    def setup_values(self) -> np.ndarray:
        return np.array([getattr(self.car, f) for f in PARAMETER_FIELDS], dtype=float)

    def static_solver(self, l0: np.ndarray, x_design: np.ndarray):
        """v -> static state (24) on a flat road with the downforce of speed v, the wheels rolling
        at v (omega = v / R_l, R_l the loaded radius of that state). Without drag: unbalanced by a
        drive force (the tyres are frictionless here), it would decelerate the car, and the rows
        held at zero are accelerations in the pitched {B}."""
        F = self.accelerations_function(friction=False)
        p = self.setup_values()
        p[PARAMETER_FIELDS.index("cd")] = 0.0
        unknown, v = ca.SX.sym("y", 7), ca.SX.sym("v")
        x = ca.vertcat(0.0, 0.0, unknown[0], 0.0, unknown[1], unknown[2], ca.SX.zeros(6),
                       unknown[3:7], ca.SX.zeros(8))
        x_dot = F(x, ca.DM.zeros(2), ca.DM.zeros(3), ca.DM([0, 0, 1]), p, l0, v)[0]
        newton = ca.rootfinder("static", "newton",
                               {"x": unknown, "p": v, "g": x_dot[list(STATIC_ROWS)]}, _NEWTON)
        y0 = np.r_[x_design[[2, I_PITCH, I_ROLL]], np.zeros(4)]

        def solve(speed: float) -> np.ndarray:
            y = np.asarray(newton(y0, speed)).ravel()
            out = np.zeros(N_STATES)
            out[[2, I_PITCH, I_ROLL]] = y[:3]
            out[I_Z:I_Z + 4] = y[3:]
            radii = F(out, ca.DM.zeros(2), ca.DM.zeros(3), ca.DM([0, 0, 1]), p, l0, speed)[2]
            out[I_OMEGA:I_OMEGA + 4] = speed / np.asarray(radii).ravel()
            return out

        return solve


def aero_forces(rho_area, cd, cl, v_air):
    """(drag, downforce) force vectors in the frame of v_air (the CoM's velocity through the air),
    in wind axes: drag -q cd e along e = v_air / |v_air|, downforce q cl against the unit vector
    of z - (z . e) e (z: the frame's third axis), q = rho_area |v_air|^2 / 2.

    Lift perpendicular to the relative wind does no work, so the aero power is -D |v_air| <= 0.
    Fixed to the body instead (D against x_b, L against z_b), a chassis pitched nose-up by theta
    under downforce would get L sin(theta) of thrust for free. Written without
    divisions by |v_air| alone, so that v_air = 0 gives zero forces:
    q e = rho_area |v| v / 2, q (z - (z.e) e) / |z - (z.e) e| = rho_area |v| (|v|^2 z - v_z v) / (2 |v_xy|).
    """
    v2 = ca.dot(v_air, v_air)
    speed = ca.sqrt(v2 + _AIR_EPS**2)
    speed_xy = ca.sqrt(v_air[0]**2 + v_air[1]**2 + _AIR_EPS**2)
    drag = -0.5 * rho_area * cd * speed * v_air
    normal = v2 * ca.DM([0.0, 0.0, 1.0]) - v_air[2] * v_air
    lift = -0.5 * rho_area * cl * speed / speed_xy * normal
    return drag, lift


def euler_zyx(R: np.ndarray) -> np.ndarray:
    """(yaw, pitch, roll) of R = Rz Ry Rx (pitch within +-pi/2)."""
    return np.array([np.arctan2(R[1, 0], R[0, 0]), -np.arcsin(np.clip(R[2, 0], -1.0, 1.0)),
                     np.arctan2(R[2, 1], R[2, 2])])


def place_chassis(R_gs, o, yaw_s, omega_s, n, xi, vx, vy, r, static) -> np.ndarray:
    """Chassis states (12: d_gb, Phi_gb, V_gb) of a car at (n, xi) on the road frame (R_gs, o)
    moving with (vx, vy, r) in the car frame {C} = {S} rotated by xi about z_s.

    `static` is a static state of `MultibodyVehicle.static_solver` (height, pitch and roll of {B}
    over a flat road): {B} sits at o + n y_s + height z_s with R_gb = R_gs Rz(xi) R_static. The
    yaw is unwrapped to lie within pi of yaw_s + xi (yaw_s: the frame's unwrapped yaw). The
    angular velocity is the double-track's: in {C}, s_dot (omega_S rotated by xi) in x, y and r
    about z, with s_dot = (vx cos xi - vy sin xi) / (1 - n omega_z); the CoM has no normal speed.
    """
    R_rel = np.asarray(_rot_static(static))
    R_gb = R_gs @ euler_zyx_to_rotation(np.array([xi, 0.0, 0.0])) @ R_rel
    d_gb = o + n * R_gs[:, 1] + static[2] * R_gs[:, 2]
    phi = euler_zyx(R_gb)
    target = yaw_s + xi
    phi[0] += 2 * np.pi * np.round((target - phi[0]) / (2 * np.pi))
    c, s = np.cos(xi), np.sin(xi)
    s_dot = (vx * c - vy * s) / (1 - n * omega_s[2])
    w_c = np.array([s_dot * (c * omega_s[0] + s * omega_s[1]),
                    s_dot * (-s * omega_s[0] + c * omega_s[1]), r])
    return np.concatenate([d_gb, phi, R_rel.T @ np.array([vx, vy, 0.0]), R_rel.T @ w_c])


def _rot_static(static) -> np.ndarray:
    p, r = static[I_PITCH], static[I_ROLL]
    cp, sp_, cr, sr = np.cos(p), np.sin(p), np.cos(r), np.sin(r)
    Ry = np.array([[cp, 0.0, sp_], [0.0, 1.0, 0.0], [-sp_, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Ry @ Rx


def contact_reach(car: CarParams) -> float:
    """How far from the CoM the tyres touch the road [m]: the longer CoM-to-axle distance plus a wheel
    radius (the road patches must cover it, `mltp.track.surface.patch_reach`)."""
    return max(car.a, car.b) + car.wheel_radius


def build(car: CarParams, suspension: SuspensionSetup) -> VehicleModel:
    """The ABA model of `car` with the double-wishbone `suspension` (see the module docstring)."""
    mv = MultibodyVehicle.from_setup(car, suspension)
    l0, x_design = mv.design_preload()
    static = mv.static_solver(l0, x_design)
    scales = car_scales(car)

    x, z = ca.SX.sym("x", N_STATES), ca.SX.sym("z", 0)
    u, road = ca.SX.sym("u", 2), ca.SX.sym("road", ROAD_SIZE)
    p = ca.SX.sym("p", len(PARAMETER_FIELDS))
    sp = setup_parameters(p)
    v_air = x[6:9] + ca.cross(x[9:12], ca.DM(mv.cog))  # the car's CoM, in {B}
    x_dot, contacts, t_drive = mv.xdot(x, u, road_patch(road), sp, ca.DM(l0), v_air, mv.tyre)
    alg = ca.SX(0, 1)
    args, names = [x, z, u, road, p], ["x", "z", "u", "road", "p"]
    dynamics = ca.Function("dynamics", args, [x_dot, alg], names, ["xdot", "alg"])

    omega = x[I_OMEGA:I_OMEGA + 4]
    power = t_drive * 0.5 * (omega[2] + omega[3])
    fz_penalty = ca.vertcat(*[c.fz_penalty for c in contacts])
    slip_rows, slip_lb, slip_ub = slip_control_rows(car, ca.vertcat(*[c.slip_ratio for c in contacts]),
                                                   ca.vertcat(*[c.fz for c in contacts]))
    path = ca.Function("path", args, [ca.vertcat(power / sp["max_power"], fz_penalty / scales.corner_load, slip_rows)],
                       names, ["g"])

    V = x[6:12]
    accel = x_dot[6:9] + ca.cross(V[3:6], V[0:3])  # of the chassis CoM, in {B}
    fz = ca.vertcat(*[c.fz for c in contacts])
    extra = ca.vertcat(
        accel[0], accel[1], *[c.fx for c in contacts], *[c.fy for c in contacts],
        *[c.slip_ratio for c in contacts], *[c.slip_angle for c in contacts], power,
        *[c.camber for c in contacts], *[c.deflection for c in contacts], accel[2],
        *[c.loaded_radius for c in contacts],
    )
    outputs = ca.Function("outputs", args, [ca.sqrt(V[0]**2 + V[1]**2), V[0], V[1], V[5], fz, extra],
                          names, ["speed", "vx", "vy", "yaw_rate", "Fz", "extra"])

    frame = ca.SX.sym("frame", FRAME_SIZE)
    _, o_k, R_k = unpack_frame(frame)
    rel = R_k.T @ (x[0:3] - o_k)
    track_position = ca.Function("track_position", [x, frame], [rel[0], rel[1]], ["x", "frame"],
                                 ["ds", "n"])
    x_static = static(0.0)
    ref = ca.vertcat(
        o_k + x_static[2] * R_k[:, 2],
        ca.atan2(R_k[1, 0], R_k[0, 0]), -ca.asin(R_k[2, 0]), ca.atan2(R_k[2, 1], R_k[2, 2]),
        ca.DM.zeros(6), ca.DM(x_static[I_Z:I_Z + 4]), ca.DM.zeros(8),
    )
    reference = ca.Function("reference", [frame], [ref], ["frame"], ["x_ref"])

    v_ref = scales.speed
    travel = 0.1 * (suspension.travel[1] - suspension.travel[0])  # a tenth of the wheel travel
    state_scale = np.array(
        [2.0, 2.0, 0.05, 0.2, 0.05, 0.05, v_ref, 1.0, 0.1, 0.2, 0.2, 1.0]
        + [travel] * 4 + [10.0 * travel] * 4 + [v_ref / car.wheel_radius] * 4
    )
    state_lb = np.full(N_STATES, -np.inf)
    state_ub = np.full(N_STATES, np.inf)
    state_lb[[I_PITCH, I_ROLL]], state_ub[[I_PITCH, I_ROLL]] = -0.5, 0.5
    state_lb[I_VX] = 1.0
    state_lb[I_Z:I_Z + 4], state_ub[I_Z:I_Z + 4] = suspension.travel
    state_lb[I_OMEGA:I_OMEGA + 4] = 0.0
    # closed laps: every state's offset from the track frame repeats, the yaw's too (the reference
    # heading gains 2 pi), but the horizontal position as n_N = n_0 (`lateral_periodic`): x and y
    # repeating as well would restate the nodes' zero along-track offset, a redundant equality that
    # IPOPT can report as Infeasible_Problem_Detected
    periodic = np.ones(N_STATES, dtype=bool)
    periodic[[0, 1]] = False

    def start_state(v0: float, x_ref0: np.ndarray) -> dict:
        """Node 0 of an open sector, as the double-track's start: straight-line running at v0 (no
        side slip, no yaw, heave, roll or pitch rate), the wheels rolling (omega = v0 / R_l) and the
        car at rest on its suspension under the downforce of v0: static travel, and ride height,
        pitch and roll of the static solve over the road of node 0 (`x_ref0`, its reference).
        Every start state left free is energy the planner spends: free wheel speeds are spun up and
        fed back as thrust, and free travel rates or a free ride height launch the car off its
        suspension at node 0. The height pin is exact on an
        unbanked start (with banking it is off by n sin(bank) for a start off the centre line)."""
        st, st_ref = static(float(v0)), static(0.0)
        fixed = {I_VX: v0, I_VX + 1: 0.0, I_VX + 2: 0.0, I_VX + 3: 0.0, I_VX + 4: 0.0, I_VX + 5: 0.0}
        fixed[2] = float(x_ref0[2] + st[2] - st_ref[2])
        fixed[I_PITCH] = float(x_ref0[I_PITCH] + st[I_PITCH])
        fixed[I_ROLL] = float(x_ref0[I_ROLL] + st[I_ROLL])
        fixed.update({I_Z + k: float(st[I_Z + k]) for k in range(4)})
        fixed.update({I_ZDOT + k: 0.0 for k in range(4)})
        fixed.update({I_OMEGA + k: float(st[I_OMEGA + k]) for k in range(4)})
        return fixed

    def initial_guess(frames, v, kappa, ax_guess, n=None):
        """Guess at lateral offsets n (default the centre line): speed v, yaw rate v kappa, the static
        suspension travel and tyre deflection under the downforce of v (a Newton solve per node),
        wheels rolling (v / R_l)."""
        m = len(frames.s)
        n = np.zeros(m) if n is None else n
        xg = np.zeros((m, N_STATES))
        for k in range(m):
            st = static(float(v[k]))
            xg[k, :12] = place_chassis(frames.rotation[k], frames.origin[k], frames.euler_zyx[k, 0],
                                       frames.omega[k], n[k], 0.0, v[k], 0.0, v[k] * kappa[k], st)
            xg[k, I_Z:I_Z + 4] = st[I_Z:I_Z + 4]
            xg[k, I_OMEGA:I_OMEGA + 4] = st[I_OMEGA:I_OMEGA + 4]
        ug = np.column_stack([car.mass * ax_guess * car.wheel_radius,
                              car.steering_ratio * car.wheelbase * kappa])
        return xg, np.zeros((m, 0)), ug

    return VehicleModel(
        name="aba",
        state_names=STATE_NAMES, state_units=STATE_UNITS, state_scale=state_scale,
        state_lb=state_lb, state_ub=state_ub,
        control_names=CONTROLS, control_units=CONTROL_UNITS,
        control_scale=np.array([scales.torque, car.max_steer / 2]),
        control_lb=np.array([-car.max_brake_torque, -car.max_steer]),
        control_ub=np.array([car.max_drive_torque, car.max_steer]),
        alg_names=(), alg_scale=np.zeros(0),
        param_names=PARAMETER_FIELDS, param_values=mv.setup_values(),
        dynamics=dynamics, path=path,
        path_lb=np.r_[-np.inf, 0.0, 0.0, 0.0, 0.0, slip_lb],
        path_ub=np.r_[1.0, np.inf, np.inf, np.inf, np.inf, slip_ub],
        track_position=track_position, reference=reference, outputs=outputs,
        output_extra_names=EXTRA, output_extra_units=EXTRA_UNITS,
        periodic=periodic, start_state=start_state, initial_guess=initial_guess, angle_states=(I_YAW,),
        lateral_periodic=True, vertical_states=VERTICAL_STATES,
        contact_reach=contact_reach(car),
    )
