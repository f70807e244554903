"""Double-wishbone kinematics: hardpoints -> closure F(q_bh; z, delta) = 0 -> cubic fits (eq. 2).

Paper sec. 2.2. The knuckle carries the upper and lower ball joints, the outer tie-rod joint and
the wheel centre; at the design position {H} sits at the wheel centre with the axes of {B}, so a
knuckle point P has coordinates P - WC in {H} and lies at d_bh + R_bh (P - WC) in {B}, with
q_bh = (d_bh; Theta_bh), R_bh = rot_zxy(Theta_bh). The six closure equations are

- two constant distances from the upper ball joint to the upper inner pivots (front, rear),
- the same for the lower wishbone,
- the tie-rod length between its outer joint and the inner joint on the rack, which moves
  laterally by rack_gain * delta (delta = steering-wheel angle),
- the travel: d_bh,3 = WC_3 + z, i.e. z is the vertical displacement of the wheel centre from the
  design position (the paper's z = d_bh,3 up to that constant).

The spring runs from a chassis mount to a mount on the lower wishbone, which turns about its
inner pivot axis with the lower ball joint. Each coordinate and the spring length are solved on an
N x M grid and fitted by least squares with the complete cubic of eq. 2 (only the z monomials
where delta does not steer the corner). Coordinates are in {B}; hardpoints of the left side.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from mltp.spatial import rot_zxy
from mltp.vehicle.joints import CUBIC_MONOMIALS, CubicPolynomial2D, PolynomialSuspension

Point = tuple[float, float, float]

#: Sign of each q_bh coordinate and of the spring length under the mirror y -> -y (Euler ZXY:
#: S Rz(a) Rx(b) Ry(c) S = Rz(-a) Rx(-b) Ry(c), S = diag(1, -1, 1)).
MIRROR_SIGNS: tuple[float, ...] = (1.0, -1.0, 1.0, -1.0, -1.0, 1.0)


@dataclass(frozen=True)
class DoubleWishboneHardpoints:
    """Hardpoints of one corner in {B} at the design position [m]; rack_gain [m/rad]."""

    upper_front: Point  # upper wishbone inner pivot, front
    upper_rear: Point
    upper_ball: Point  # upper ball joint (on the knuckle)
    lower_front: Point
    lower_rear: Point
    lower_ball: Point
    tie_rod_inner: Point  # on the rack (or the chassis, for a toe link)
    tie_rod_outer: Point  # on the knuckle
    wheel_centre: Point
    spring_chassis: Point  # spring-damper mount on the chassis
    spring_lower: Point  # spring-damper mount on the lower wishbone
    rack_gain: float = 0.0  # lateral rack travel per steering-wheel angle (0: not steered)

    def mirrored(self) -> DoubleWishboneHardpoints:
        """The opposite side: every point with y -> -y; the rack still moves +y per delta."""
        def flip(p):
            return (p[0], -p[1], p[2])

        values = {
            name: flip(getattr(self, name))
            for name in self.__dataclass_fields__
            if name != "rack_gain"
        }
        return DoubleWishboneHardpoints(rack_gain=self.rack_gain, **values)


@dataclass(frozen=True)
class SuspensionFit:
    """Fitted joint and fit quality on the grid: coordinates q_bh,1..6, then the spring length."""

    joint: PolynomialSuspension
    z: np.ndarray  # (N,) grid of travels [m]
    delta: np.ndarray  # (M,) grid of steering-wheel angles [rad]
    samples: np.ndarray  # (N, M, 7) solved q_bh and spring length
    max_residual: np.ndarray  # (7,) max |fit - sample| over the grid
    rms_residual: np.ndarray  # (7,)
    max_closure_error: float  # max |F| at the solved samples


def _point_in_b(q, p_h):
    return q[0:3] + rot_zxy(q[3:6]) @ ca.DM(p_h)


def closure(hp: DoubleWishboneHardpoints):
    """casadi.Function F(q_bh, [z, delta]) -> 6 residuals of the closure equations (SX)."""
    q, zd = ca.SX.sym("q_bh", 6), ca.SX.sym("z_delta", 2)
    wc = np.array(hp.wheel_centre)
    P = {k: np.array(getattr(hp, k)) for k in hp.__dataclass_fields__ if k != "rack_gain"}

    def dist2_residual(knuckle_point, fixed_b, fixed_b0):
        p_b = _point_in_b(q, P[knuckle_point] - wc)
        design = float(np.sum((P[knuckle_point] - fixed_b0) ** 2))
        return ca.sumsqr(p_b - fixed_b) - design

    rack = ca.vertcat(0.0, hp.rack_gain * zd[1], 0.0)
    F = ca.vertcat(
        dist2_residual("upper_ball", ca.DM(P["upper_front"]), P["upper_front"]),
        dist2_residual("upper_ball", ca.DM(P["upper_rear"]), P["upper_rear"]),
        dist2_residual("lower_ball", ca.DM(P["lower_front"]), P["lower_front"]),
        dist2_residual("lower_ball", ca.DM(P["lower_rear"]), P["lower_rear"]),
        dist2_residual("tie_rod_outer", ca.DM(P["tie_rod_inner"]) + rack, P["tie_rod_inner"]),
        q[2] - (wc[2] + zd[0]),
    )
    return ca.Function("closure", [q, zd], [F], ["q_bh", "z_delta"], ["F"])


def spring_length(hp: DoubleWishboneHardpoints):
    """casadi.Function l(q_bh): spring length, the lower mount turning with the lower wishbone."""
    q = ca.SX.sym("q_bh", 6)
    wc, lf, lr = (np.array(p) for p in (hp.wheel_centre, hp.lower_front, hp.lower_rear))
    u = (lr - lf) / np.linalg.norm(lr - lf)
    a = np.array(hp.lower_ball) - lf
    a_perp = a - (a @ u) * u
    b = _point_in_b(q, np.array(hp.lower_ball) - wc) - ca.DM(lf)
    b_perp = b - (ca.DM(u).T @ b) * ca.DM(u)
    phi = ca.atan2(ca.DM(u).T @ ca.cross(ca.DM(a_perp), b_perp), ca.DM(a_perp).T @ b_perp)
    r = np.array(hp.spring_lower) - lf
    U = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    R = ca.DM.eye(3) + ca.sin(phi) * ca.DM(U) + (1 - ca.cos(phi)) * ca.DM(U @ U)  # Rodrigues
    mount = ca.DM(lf) + R @ ca.DM(r)
    return ca.Function("spring_length", [q], [ca.norm_2(mount - ca.DM(hp.spring_chassis))])


def solve_grid(hp: DoubleWishboneHardpoints, z, delta) -> tuple[np.ndarray, float]:
    """q_bh and spring length on the grid (N, M, 7), Newton with continuation from the design.

    Marches along z at delta = 0 from the design point, then along delta from each z. Returns the
    samples and the largest closure residual.
    """
    z, delta = np.asarray(z, dtype=float), np.asarray(delta, dtype=float)
    F = closure(hp)
    q, p = ca.SX.sym("q", 6), ca.SX.sym("p", 2)
    newton = ca.rootfinder(
        "dw", "newton", {"x": q, "p": p, "g": F(q, p)}, {"abstol": 1e-14, "max_iter": 50}
    )
    length = spring_length(hp)
    q0 = np.r_[np.array(hp.wheel_centre), 0.0, 0.0, 0.0]
    out = np.empty((len(z), len(delta), 7))
    worst = 0.0

    def solve(zi, dj, guess):
        nonlocal worst
        sol = np.asarray(newton(guess, [z[zi], delta[dj]])).ravel()
        worst = max(worst, float(np.max(np.abs(np.asarray(F(sol, [z[zi], delta[dj]]))))))
        out[zi, dj, :6] = sol
        out[zi, dj, 6] = float(length(sol))
        return sol

    def outward(values):
        i0 = int(np.argmin(np.abs(values)))
        return list(range(i0, len(values))), list(range(i0, -1, -1))

    j0 = int(np.argmin(np.abs(delta)))
    z_up, z_down = outward(z)
    column = {}
    for order in (z_up, z_down):
        guess = q0
        for i in order:
            guess = solve(i, j0, guess)
            column[i] = guess
    d_up, d_down = outward(delta)
    for i in range(len(z)):
        for order in (d_up, d_down):
            guess = column[i]
            for j in order[1:]:
                guess = solve(i, j, guess)
    return out, worst


def _basis(z, delta, steered: bool) -> tuple[np.ndarray, list[int]]:
    cols = [k for k, (r, s) in enumerate(CUBIC_MONOMIALS) if steered or s == 0]
    Z, D = np.meshgrid(z, delta, indexing="ij")
    powers = [CUBIC_MONOMIALS[k] for k in cols]
    A = np.stack([Z.ravel() ** r * D.ravel() ** s for r, s in powers], axis=1)
    return A, cols


def fit_double_wishbone(hp: DoubleWishboneHardpoints, z, delta=(0.0,)) -> SuspensionFit:
    """Solve the closure on the grid z x delta and fit the cubics of eq. 2 by least squares.

    A corner with rack_gain = 0 is fitted in z alone (delta terms zero) from the delta = 0 samples.
    """
    steered = hp.rack_gain != 0.0
    z = np.asarray(z, dtype=float)
    delta = np.asarray(delta if steered else (0.0,), dtype=float)
    samples, worst = solve_grid(hp, z, delta)
    A, cols = _basis(z, delta, steered)
    polys, max_res, rms_res = [], [], []
    for i in range(7):
        y = samples[:, :, i].ravel()
        c, *_ = np.linalg.lstsq(A, y, rcond=None)
        res = A @ c - y
        coeffs = np.zeros(len(CUBIC_MONOMIALS))
        coeffs[cols] = c
        polys.append(CubicPolynomial2D(tuple(coeffs)))
        max_res.append(np.max(np.abs(res)))
        rms_res.append(np.sqrt(np.mean(res**2)))
    return SuspensionFit(
        joint=PolynomialSuspension(tuple(polys[:6]), polys[6]),
        z=z,
        delta=delta,
        samples=samples,
        max_residual=np.array(max_res),
        rms_residual=np.array(rms_res),
        max_closure_error=worst,
    )


def mirror_joint(joint: PolynomialSuspension) -> PolynomialSuspension:
    """Opposite corner's joint: q_R(z, delta) = S q_L(z, -delta), l_R(z, delta) = l_L(z, -delta).

    The steering-wheel angle delta turns both sides the same way, so the mirror also flips it;
    S is `MIRROR_SIGNS`.
    """
    def flip(p: CubicPolynomial2D, sign: float) -> CubicPolynomial2D:
        pairs = zip(p.coeffs, CUBIC_MONOMIALS, strict=True)
        return CubicPolynomial2D(tuple(sign * (-1.0) ** s * a for a, (_, s) in pairs))

    return PolynomialSuspension(
        tuple(flip(p, s) for p, s in zip(joint.q_bh, MIRROR_SIGNS, strict=True)),
        flip(joint.spring_length, 1.0),
    )


@dataclass(frozen=True)
class SuspensionSetup:
    """Double-wishbone corners, springs and tyre radial compliance of the multibody model (SI).

    Hardpoints are in the design frame {D}: origin on the ground below the car's CoM, x forward,
    y left, z up, car at its design ride height (`mltp.vehicle.multibody.MultibodyParams`
    moves them to the chassis frame {B}). Spring rates act along the spring (N/m), dampers on the
    rate of change of its length (N s/m); the spring preload is chosen so that the car sits at its
    design position under its static load (`mltp.vehicle.multibody_model`). Corners FL, FR, RL, RR.
    """

    hardpoints: tuple[DoubleWishboneHardpoints, ...]
    spring_rate: tuple[float, ...]  # [N/m] along the spring
    damping: tuple[float, ...]  # [N s/m] on the spring's length rate
    travel: tuple[float, float] = (-0.03, 0.03)  # fitted (and allowed) range of z [m]
    tyre_radial_stiffness: float = 1.0e5  # k_t [N/m]
    tyre_radial_damping: float = 100.0  # c_t [N s/m]
    knuckle_mass: float = 0.0  # [kg], the paper's choice is 0
    camber_toe_from_travel: bool = True  # False: the upright's angles do not change with z (`joints`)

    def __post_init__(self):
        for name in ("hardpoints", "spring_rate", "damping"):
            value = tuple(getattr(self, name))
            if len(value) != 4:
                raise ValueError(f"{name}: one entry per corner (FL, FR, RL, RR), got {len(value)}")
            object.__setattr__(self, name, value)
        if not self.travel[0] < 0.0 < self.travel[1]:
            raise ValueError(f"travel must bracket 0, got {self.travel}")
        if min(self.spring_rate) <= 0.0 or min(self.damping) < 0.0:
            raise ValueError("spring rates must be positive and damping non-negative")
        if self.tyre_radial_stiffness <= 0.0 or self.tyre_radial_damping < 0.0:
            raise ValueError("tyre radial stiffness must be positive and its damping non-negative")

    @classmethod
    def mirrored(cls, front_left: DoubleWishboneHardpoints, rear_left: DoubleWishboneHardpoints,
                 spring_rate: tuple[float, float], damping: tuple[float, float],
                 **kwargs) -> SuspensionSetup:
        """Right corners as mirror images of the left; rates and damping given per axle."""
        return cls(
            hardpoints=(front_left, front_left.mirrored(), rear_left, rear_left.mirrored()),
            spring_rate=(spring_rate[0],) * 2 + (spring_rate[1],) * 2,
            damping=(damping[0],) * 2 + (damping[1],) * 2,
            **kwargs,
        )

    def fit(self, steer_range: float, n_z: int = 13, n_delta: int = 11) -> tuple[SuspensionFit, ...]:
        """Cubic fits of the four corners on the grid travel x (-steer_range, steer_range) [rad]."""
        z = np.linspace(self.travel[0], self.travel[1], n_z)
        delta = np.linspace(-steer_range, steer_range, n_delta)
        return tuple(fit_double_wishbone(hp, z, delta) for hp in self.hardpoints)

    def joints(self, steer_range: float) -> tuple[PolynomialSuspension, ...]:
        """The four corners' joints of the multibody: the fits of `fit`, without
        `camber_toe_from_travel` with their angles' travel terms removed (`without_travel_rotation`)."""
        joints = tuple(f.joint for f in self.fit(steer_range))
        return joints if self.camber_toe_from_travel else tuple(without_travel_rotation(j) for j in joints)


def without_travel_rotation(joint: PolynomialSuspension) -> PolynomialSuspension:
    """`joint` with the monomials in z (z^r delta^s, r > 0) of its three angles Theta_bh removed:
    the upright keeps its design-position camber, toe and caster at every travel and still turns
    with the steering; the wheel centre's path and the spring length are the fitted ones. A
    decomposition variant: the multibody without the kinematic camber and toe change."""
    def steering_only(p: CubicPolynomial2D) -> CubicPolynomial2D:
        pairs = zip(p.coeffs, CUBIC_MONOMIALS, strict=True)
        return CubicPolynomial2D(tuple(a if r == 0 else 0.0 for a, (r, _) in pairs))

    return PolynomialSuspension(joint.q_bh[:3] + tuple(steering_only(p) for p in joint.q_bh[3:]),
                                joint.spring_length)
