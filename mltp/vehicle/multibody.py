"""Multibody vehicle: Featherstone's articulated-body algorithm, chassis -> knuckles -> wheels.

Paper sec. 3 (Algorithms 1-3, eq. 22); Featherstone, Rigid Body Dynamics Algorithms, sec. 7.3
(ABA) and sec. 9.4 (floating base); conventions of `mltp.spatial` (twists linear first).

Bodies and frames: chassis {B} (free-floating, CoM at the origin of {B}), for each corner
k = 1..4 (FL, FR, RL, RR) a knuckle {H_k} (one-DoF suspension joint, travel z_k; CoM at the origin
of {H_k}; its mass may be zero as in the paper) and a wheel (revolute about y_h, speed omega_k;
axisymmetric, CoM at the origin of {H_k}). Wheel quantities are expressed in {H}: its twist is
V_w = V_h + J_hw omega (the hybrid components V_gw^h of the paper) and its inertia in {H} is
constant.

State x in R^24 (`STATE_NAMES`): d_gb (3, origin of {B} in {G}), Phi_gb (3, Euler ZYX
yaw, pitch, roll), V_gb (6, body twist (v; w) of {B} in {B}), z (4), zdot (4), omega (4).

Generalised forces: tau_k acts on z_k (J_bh_z^T of the wrench the chassis applies to the knuckle,
see `mltp.vehicle.joints`); the hub bearings carry no torque (drive and brake torques enter as
external wrenches with their reactions, paper sec. 2.4). Gravity (`MultibodyParams.gravity`, in
{G}) is added here as the weight of every body; the caller's wrenches are everything else:
W_be on the chassis in {B}, W_he on knuckle k in {H_k}, W_we on wheel k in {H_k}.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from mltp.spatial import (
    SE3,
    Ad_inv,
    Ad_star,
    E_zyx_inv,
    ad,
    ad_star,
    rot_zyx,
    rotation,
    spatial_inertia,
)
from mltp.spatial._types import as_casadi
from mltp.vehicle.joints import (
    CubicPolynomial2D,
    PolynomialSuspension,
    SuspensionJoint,
    SuspensionKinematics,
)

CORNERS: tuple[str, ...] = ("FL", "FR", "RL", "RR")

STATE_NAMES: tuple[str, ...] = (
    ("x_gb", "y_gb", "z_gb", "yaw_gb", "pitch_gb", "roll_gb")
    + ("vx_gb", "vy_gb", "vz_gb", "wx_gb", "wy_gb", "wz_gb")
    + tuple(f"z_{c}" for c in CORNERS)
    + tuple(f"zdot_{c}" for c in CORNERS)
    + tuple(f"omega_{c}" for c in CORNERS)
)
N_STATES = len(STATE_NAMES)

#: Screw of the hub bearing in {H}: rotation about y_h (paper, Algorithm 1).
J_HW = ca.DM([0.0, 0.0, 0.0, 0.0, 1.0, 0.0])


def _matrix3(value) -> tuple[tuple[float, ...], ...]:
    a = np.asarray(value, dtype=float)
    if a.shape != (3, 3):
        raise ValueError(f"inertia must be 3 x 3, got shape {a.shape}")
    if not np.allclose(a, a.T):
        raise ValueError("inertia must be symmetric")
    return tuple(tuple(row) for row in a)


def _linear(a0: float, a_z: float = 0.0, a_delta: float = 0.0) -> CubicPolynomial2D:
    """The cubic a0 + a_z z + a_delta delta."""
    return CubicPolynomial2D((a0, a_z, a_delta) + (0.0,) * 7)


@dataclass(frozen=True)
class MultibodyParams:
    """Mass distribution, joints and gravity of the chassis-knuckle-wheel tree (SI units).

    Inertias are about each body's CoM, in its own frame ({B}, {H}); the wheel's spin axis is y_h.
    """

    chassis_mass: float
    chassis_inertia: tuple[tuple[float, ...], ...]
    wheel_mass: float
    wheel_spin_inertia: float
    wheel_transverse_inertia: float
    joints: tuple[SuspensionJoint, ...]  # FL, FR, RL, RR
    knuckle_mass: float = 0.0
    knuckle_inertia: tuple[tuple[float, ...], ...] = field(
        default=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    )
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)  # in {G} [m/s^2]

    def __post_init__(self):
        object.__setattr__(self, "chassis_inertia", _matrix3(self.chassis_inertia))
        object.__setattr__(self, "knuckle_inertia", _matrix3(self.knuckle_inertia))
        object.__setattr__(self, "gravity", tuple(float(g) for g in self.gravity))
        if len(self.joints) != 4:
            raise ValueError(f"one joint per corner (FL, FR, RL, RR), got {len(self.joints)}")
        if self.chassis_mass <= 0.0 or self.wheel_mass <= 0.0 or self.wheel_spin_inertia <= 0.0:
            raise ValueError("chassis mass, wheel mass and wheel spin inertia must be positive")
        if self.knuckle_mass < 0.0 or self.wheel_transverse_inertia < 0.0:
            raise ValueError("knuckle mass and wheel transverse inertia must be non-negative")

    @property
    def M_b(self):
        """Chassis inertia at its CoM in {B} (6 x 6 DM)."""
        return spatial_inertia(self.chassis_mass, self.chassis_inertia)

    @property
    def M_h(self):
        """Knuckle inertia at its CoM in {H}."""
        return spatial_inertia(self.knuckle_mass, self.knuckle_inertia)

    @property
    def M_w(self):
        """Wheel inertia in {H}: diag(m, m, m, I_t, I_s, I_t), invariant under its spin."""
        I_t, I_s = self.wheel_transverse_inertia, self.wheel_spin_inertia
        return spatial_inertia(self.wheel_mass, np.diag([I_t, I_s, I_t]))

    def hub_positions(self, z=(0.0, 0.0, 0.0, 0.0), delta: float = 0.0) -> np.ndarray:
        """(4, 3) origins of {H_k} in {B} at travels z and steer delta (static: z = 0)."""
        return np.array(
            [
                np.asarray(ca.DM(j.kinematics(zk, 0.0, delta, 0.0, 0.0).g_bh[:3, 3])).ravel()
                for j, zk in zip(self.joints, z, strict=True)
            ]
        )

    @classmethod
    def from_car(
        cls,
        car,
        *,
        joints: tuple[PolynomialSuspension, ...] | None = None,
        knuckle_mass: float = 0.0,
        wheel_transverse_inertia: float | None = None,
        gravity: float = 9.81,
    ) -> MultibodyParams:
        """Tree of a `CarParams` with the given suspension joints, or ideal ones.

        `joints` (FL, FR, RL, RR) are in the design frame {D} (origin on the ground below the
        car's CoM, x forward, y left, z up) with upright, unsteered wheels at z = 0, e.g. the
        fits of `mltp.vehicle.suspension.SuspensionSetup`; None gives ideal suspensions: vertical
        travel d_bh = centre + z e_z at the wheel centres (a, +-t_f/2, R), (-b, +-t_r/2, R),
        vertical kingpin, Theta_1 = delta / steering_ratio at the front (0 at the rear), spring
        length l = -z. Unsprung mass per corner = wheel_mass + knuckle_mass; the chassis carries
        the rest and its CoM (the origin of {B}) follows from the car's CoM (cog_height above the
        ground of {D}) and the design wheel centres. Each joint is moved to {B} and gets the
        car's static camber as a constant added to Theta_2 (negative camber tilts the top of
        the wheel inboard). The chassis inertia is the car's. The wheel transverse inertia
        defaults to half the spin inertia (thin disc).
        """
        if joints is None:
            joints = _ideal_joints(car)
        if len(joints) != 4:
            raise ValueError(f"one joint per corner (FL, FR, RL, RR), got {len(joints)}")
        m_u = car.wheel_mass + knuckle_mass
        m_s = car.mass - 4.0 * m_u
        centres = np.array([[float(p(0.0, 0.0)) for p in j.q_bh[:3]] for j in joints])
        p_cog = np.array([0.0, 0.0, car.cog_height])
        p_s = (car.mass * p_cog - m_u * centres.sum(axis=0)) / m_s
        cambers = (car.camber_front, car.camber_front, car.camber_rear, car.camber_rear)
        mounted = tuple(
            _mounted(j, -p_s, -camber if centre[1] > 0.0 else camber)
            for j, centre, camber in zip(joints, centres, cambers, strict=True)
        )
        return cls(
            chassis_mass=m_s,
            chassis_inertia=np.diag([car.inertia_xx, car.inertia_yy, car.inertia_zz]),
            wheel_mass=car.wheel_mass,
            wheel_spin_inertia=car.wheel_inertia,
            wheel_transverse_inertia=(
                0.5 * car.wheel_inertia
                if wheel_transverse_inertia is None
                else wheel_transverse_inertia
            ),
            joints=mounted,
            knuckle_mass=knuckle_mass,
            gravity=(0.0, 0.0, -gravity),
        )


def _ideal_joints(car) -> tuple[PolynomialSuspension, ...]:
    """Vertical sliders at the wheel centres in {D}, steered at the front (see `from_car`)."""
    centres = (
        (car.a, 0.5 * car.track_front, car.wheel_radius),
        (car.a, -0.5 * car.track_front, car.wheel_radius),
        (-car.b, 0.5 * car.track_rear, car.wheel_radius),
        (-car.b, -0.5 * car.track_rear, car.wheel_radius),
    )
    return tuple(
        PolynomialSuspension(
            q_bh=(
                _linear(c[0]),
                _linear(c[1]),
                _linear(c[2], a_z=1.0),
                _linear(0.0, a_delta=1.0 / car.steering_ratio if k < 2 else 0.0),
                _linear(0.0),
                _linear(0.0),
            ),
            spring_length=_linear(0.0, a_z=-1.0),
        )
        for k, c in enumerate(centres)
    )


def _mounted(joint: PolynomialSuspension, shift, theta_2: float) -> PolynomialSuspension:
    """The joint with d_bh moved by `shift` and the constant theta_2 added to Theta_bh,2."""
    offsets = tuple(shift) + (0.0, theta_2, 0.0)
    q_bh = tuple(
        CubicPolynomial2D((p.coeffs[0] + float(o),) + p.coeffs[1:])
        for p, o in zip(joint.q_bh, offsets, strict=True)
    )
    return PolynomialSuspension(q_bh, joint.spring_length)


@dataclass(frozen=True)
class CornerKinematics:
    """Step 1 at one corner (paper Algorithm 1): joint data and twists, components in {H}."""

    joint: SuspensionKinematics
    V_bh: object  # twist of {H} relative to {B}
    V_h: object  # twist of the knuckle w.r.t. {G}
    V_hw: object  # twist of the wheel relative to the knuckle, J_hw omega
    V_w: object  # twist of the wheel w.r.t. {G} (hybrid components V_gw^h)
    g_gh: object  # pose of {H} in {G}


@dataclass(frozen=True)
class TreeKinematics:
    """Poses and twists of all bodies: what external-wrench models (tyres, aero) read."""

    g_gb: object
    V_b: object
    corners: tuple[CornerKinematics, ...]


def q_gb_dot(q_gb, V_gb):
    """Paper eq. 22, q_gb_dot = J_gb^-1 V_gb: d_gb_dot = R_gb v_gb, Phi_gb_dot = E_zyx^-1 w_gb.

    J_gb = blockdiag(R_gb^T, E_zyx(Phi_gb)) is the body Jacobian of the PoE with the screws Y_GB.
    """
    q_gb, V_gb = as_casadi(q_gb), as_casadi(V_gb)
    Phi = q_gb[3:6]
    return ca.vertcat(rot_zyx(Phi) @ V_gb[0:3], E_zyx_inv(Phi) @ V_gb[3:6])


def tree_kinematics(params: MultibodyParams, x, delta, deltadot, deltaddot) -> TreeKinematics:
    """Step 1, forward propagation of velocity (paper Algorithm 1)."""
    x = as_casadi(x)
    g_gb = SE3(rot_zyx(x[3:6]), x[0:3])
    V_b = x[6:12]
    corners = []
    for k, joint in enumerate(params.joints):
        z, zdot, omega = x[12 + k], x[16 + k], x[20 + k]
        jk = joint.kinematics(z, zdot, delta, deltadot, deltaddot)
        V_bh = jk.J_bh_z * zdot + jk.J_bh_delta * deltadot  # eq. 6
        V_h = Ad_inv(jk.g_bh) @ V_b + V_bh
        V_hw = J_HW * omega
        corners.append(
            CornerKinematics(
                joint=jk, V_bh=V_bh, V_h=V_h, V_hw=V_hw, V_w=V_h + V_hw, g_gh=g_gb @ jk.g_bh
            )
        )
    return TreeKinematics(g_gb=g_gb, V_b=V_b, corners=tuple(corners))


def _weight(m: float, R_g, gravity):
    """Weight wrench (R^T m g; 0) at the CoM of a body whose frame has orientation R_g in {G}."""
    return ca.vertcat(R_g.T @ (m * ca.DM(gravity)), ca.DM.zeros(3))


def aba(
    params: MultibodyParams,
    x,
    delta,
    deltadot,
    deltaddot,
    tau,
    W_be,
    W_he,
    W_we,
):
    """State derivative x_dot (24 x 1) by the articulated-body algorithm (paper sec. 3).

    x: state (`STATE_NAMES`); delta, deltadot, deltaddot: steering-wheel angle and its rates;
    tau (4): suspension generalised forces; W_be (6): wrench on the chassis in {B}; W_he, W_we
    (6 x 4, column k = corner k): wrenches on knuckle k and wheel k, both in {H_k}. Each wrench
    argument may instead be a callable taking the `TreeKinematics` of step 1 and returning it.
    Gravity is added from `params.gravity`.

    Step 2 (Algorithm 2, W = M_hat V_dot + B_hat for each articulated body, eq. 24) with a knuckle
    inertia M_h; step 3 (Algorithm 3); kinematics of eq. 22.
    """
    x = as_casadi(x)
    tau = as_casadi(tau)
    kin = tree_kinematics(params, x, delta, deltadot, deltaddot)
    W_be, W_he, W_we = (as_casadi(w(kin) if callable(w) else w) for w in (W_be, W_he, W_we))
    M_b, M_h, M_w = params.M_b, params.M_h, params.M_w
    R_gb = rotation(kin.g_gb)
    V_b = kin.V_b

    # Step 2: backward propagation of articulated inertia and bias (Algorithm 2).
    d_w = J_HW.T @ M_w @ J_HW  # spin inertia, J_hw^T M_w J_hw
    U_w = M_w @ J_HW
    Mbar_w = M_w - (U_w @ U_w.T) / d_w  # line 4, independent of the state
    M_hat_b = M_b
    W_b = W_be + _weight(params.chassis_mass, R_gb, params.gravity)
    B_hat_b = -W_b + ad_star(V_b) @ M_b @ V_b
    saved = []
    for k, c in enumerate(kin.corners):
        R_gh = rotation(c.g_gh)
        B_w = -(W_we[:, k] + _weight(params.wheel_mass, R_gh, params.gravity))
        B_w = B_w + ad_star(c.V_w) @ M_w @ c.V_w  # line 3, eq. 25
        Bbar_w = B_w - U_w @ (J_HW.T @ B_w) / d_w - Mbar_w @ ad(c.V_hw) @ c.V_w  # line 5
        M_hat_h = M_h + Mbar_w  # line 6, with the knuckle's own inertia
        B_hat_h = (
            -(W_he[:, k] + _weight(params.knuckle_mass, R_gh, params.gravity))
            + ad_star(c.V_h) @ M_h @ c.V_h
            + Bbar_w
        )  # line 7
        J_z = c.joint.J_bh_z
        U_h = M_hat_h @ J_z
        d_h = J_z.T @ U_h
        c_h = -ad(c.V_bh) @ c.V_h + c.joint.Vdot_bh_bias  # velocity-product acceleration
        Mbar_h = M_hat_h - (U_h @ U_h.T) / d_h  # line 8
        Bbar_h = B_hat_h - U_h @ (J_z.T @ B_hat_h - tau[k]) / d_h + Mbar_h @ c_h  # line 9
        g_bh = c.joint.g_bh
        M_hat_b = M_hat_b + Ad_star(g_bh) @ Mbar_h @ Ad_inv(g_bh)  # line 11
        B_hat_b = B_hat_b + Ad_star(g_bh) @ Bbar_h  # line 12
        saved.append((B_w, M_hat_h, B_hat_h, U_h, d_h, c_h))

    # Step 3: forward propagation of acceleration (Algorithm 3).
    Vdot_b = -ca.solve(M_hat_b, B_hat_b)  # line 1: no wrench through the virtual 6-DoF joint
    zddot, omegadot = [], []
    for k, c in enumerate(kin.corners):
        B_w, M_hat_h, B_hat_h, U_h, d_h, c_h = saved[k]
        a_h = Ad_inv(c.joint.g_bh) @ Vdot_b + c_h  # knuckle acceleration with zddot = 0
        zddot_k = (tau[k] - c.joint.J_bh_z.T @ B_hat_h - U_h.T @ a_h) / d_h  # line 3
        Vdot_h = a_h + c.joint.J_bh_z * zddot_k  # lines 4-5
        omegadot_k = -(J_HW.T @ (B_w + M_w @ (Vdot_h - ad(c.V_hw) @ c.V_w))) / d_w  # line 6
        zddot.append(zddot_k)
        omegadot.append(omegadot_k)

    return ca.vertcat(q_gb_dot(x[0:6], V_b), Vdot_b, x[16:20], *zddot, *omegadot)


def aba_function(params: MultibodyParams, name: str = "aba") -> ca.Function:
    """casadi.Function (x, delta, deltadot, deltaddot, tau, W_be, W_he, W_we) -> x_dot, on SX.

    Shapes: x 24, delta/deltadot/deltaddot scalars, tau 4, W_be 6, W_he 6 x 4, W_we 6 x 4.
    """
    x = ca.SX.sym("x", N_STATES)
    delta, deltadot, deltaddot = (ca.SX.sym(s) for s in ("delta", "deltadot", "deltaddot"))
    tau = ca.SX.sym("tau", 4)
    W_be = ca.SX.sym("W_be", 6)
    W_he = ca.SX.sym("W_he", 6, 4)
    W_we = ca.SX.sym("W_we", 6, 4)
    x_dot = aba(params, x, delta, deltadot, deltaddot, tau, W_be, W_he, W_we)
    return ca.Function(
        name,
        [x, delta, deltadot, deltaddot, tau, W_be, W_he, W_we],
        [x_dot],
        ["x", "delta", "deltadot", "deltaddot", "tau", "W_be", "W_he", "W_we"],
        ["x_dot"],
    )
