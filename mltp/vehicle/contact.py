"""Tyre-road contact of the multibody model: frame {N}, penalty normal load, Magic Formula.

Paper sec. 2.3 (Fig. 5). The road under a wheel is the tangent plane (origin o, unit normal n) of
the road surface at the foot of the wheel's lowest point (`RoadPatch.contact_plane`): the plane is
a function of where the wheel is on a surface fixed in space, so the road does no work on the car
(`RoadPlane`: one plane, for a flat road and the paper's frame planes). For a wheel with centre c and spin axis y_h (knuckle frame {H}, pose g_gh):

- {N}: x_n = (y_h x n) / |y_h x n| (wheel plane meets road plane, forward), z_n = n,
  y_n = z_n x x_n (to the left, in the road plane);
- r_up = x_n x y_h is the wheel-plane direction closest to n, and the inclination (camber, ISO)
  gamma = atan2(-y_h . n, r_up . n) is positive when the top of the wheel leans to +y_n;
- the lowest point of the undeformed longitudinal section is P = c - R0 r_up; its depth below the
  road, d = -n . (P - o) = R0 cos(gamma) - n . (c - o), is the radial deflection;
- normal load F_z = smooth_positive(k_t d + c_t d_dot, eps) along n (eq. 15 smoothed so that
  the NLP stays twice differentiable; see `mltp.vehicle.tyre.smooth_positive`: at most eps/2
  too high at touchdown, and a force of about eps^2 / (4 k_t |d|) on a wheel in the air; eps is
  `TyreContact.load_eps`, a share of the car's corner load); d_dot = -n . v_P with v_P the
  velocity of the knuckle's material point at P (exact by Danskin's argument, P being the
  minimiser of the height on the section circle). Without damping F_z is conservative: it acts
  along n through P, and -dd is exactly its virtual work per unit load;
- contact point O_n = P + d n on the road plane; slips from the velocity of the knuckle's
  material point at O_n resolved on x_n, y_n (the spin omega being relative to the knuckle) and the
  loaded radius R_l = R0 - d cos(gamma), the arm of F_x about the spin axis: the wheel's material
  point at O_n slides at v_x - omega R_l, so F_x (of the sign of kappa = (omega R_l - v_x) / v_x)
  always dissipates. A fixed rolling radius instead (the static loaded radius) would create energy
  whenever downforce compressed the tyre further: the driven tyres would deliver more power at the
  road than the drive puts in. Then the same Magic Formula as the double-track
  (`mltp.vehicle.tyre`, ISO signs) gives F_x, F_y along x_n, y_n.

The resultant (F_x, F_y, F_z) at O_n is returned as a wrench on the wheel in {H} (eq. 17,
Ad*_{g_hn} W_t written as r x f). The self-aligning and rolling-resistance moments are neglected,
as in the double-track.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from mltp.spatial import rotation, translation
from mltp.track.surface import PATCH_DEGREE, PATCH_SIZE
from mltp.vehicle import tyre
from mltp.vehicle.params import MagicFormula

#: Gauss-Newton steps of a foot on a patch from its reference point (the first lands on its plane)
FOOT_STEPS = 2


@dataclass(frozen=True)
class RoadPlane:
    """One plane through `origin` with normal `normal` (casadi or numbers; normalised here), the
    road under every wheel."""

    origin: object
    normal: object

    def contact_plane(self, hub, lowest_point):
        return self.origin, self.normal / ca.norm_2(self.normal)


@dataclass(frozen=True)
class RoadPatch:
    """The road surface p(u, n) = c(u) + n y(u) of a patch (`mltp.track.surface`, PATCH_SIZE
    entries, u the arc length from the reference over the reach)."""

    data: object

    def _curves(self, u):
        """c, dc/du, y, dy/du at u (Horner on the ascending coefficients)."""
        k = PATCH_DEGREE + 1
        out = []
        for block in (0, 1):
            coef = ca.reshape(self.data[1 + 3 * k * block:1 + 3 * k * (block + 1)], k, 3).T  # (3, k)
            value, slope = coef[:, k - 1], ca.SX.zeros(3)
            for j in range(k - 2, -1, -1):
                slope = slope * u + value
                value = value * u + coef[:, j]
            out += [value, slope]
        return out

    def foot(self, point, start=(0.0, 0.0), steps: int = FOOT_STEPS):
        """(u, n) of the surface point whose normal passes through `point`: Gauss-Newton from
        `start` (from the reference, the first step lands on the reference plane)."""
        u, n = start
        for _ in range(steps):
            c, dc, y, dy = self._curves(u)
            p_u, r = dc + n * dy, point - c - n * y
            a11, a12, a22 = ca.dot(p_u, p_u), ca.dot(p_u, y), ca.dot(y, y)
            b1, b2 = ca.dot(p_u, r), ca.dot(y, r)
            det = a11 * a22 - a12 * a12
            u, n = u + (a22 * b1 - a12 * b2) / det, n + (a11 * b2 - a12 * b1) / det
        return u, n

    def plane_at(self, u, n):
        c, dc, y, dy = self._curves(u)
        normal = ca.cross(dc + n * dy, y)
        return c + n * y, normal / ca.norm_2(normal)

    def contact_plane(self, hub, lowest_point):
        """The tangent plane at the foot of the wheel's lowest point: the foot of the hub first (its
        lowest point over that plane is within a camber offset of the true one), then one more
        step from there to the foot of `lowest_point(normal)`."""
        foot_hub = self.foot(hub)
        _, normal = self.plane_at(*foot_hub)
        return self.plane_at(*self.foot(lowest_point(normal), start=foot_hub, steps=1))


def road_patch(road_tail) -> RoadPatch:
    """The patch in the last PATCH_SIZE entries of a model's `road` vector."""
    return RoadPatch(road_tail[road_tail.numel() - PATCH_SIZE:])

@dataclass(frozen=True)
class TyreContact:
    """Penalty contact of one tyre (SI); `mf` None makes it frictionless (F_z only)."""

    mf: MagicFormula | None
    radial_stiffness: float  # k_t [N/m]
    radial_damping: float  # c_t [N s/m]
    unloaded_radius: float  # R0 [m]
    load_eps: float  # smoothing width of max(F_z, 0) [N] (`mltp.vehicle.scales.CarScales.load_eps`)

    def __post_init__(self):
        if self.radial_stiffness <= 0.0 or self.radial_damping < 0.0:
            raise ValueError("radial stiffness must be positive and radial damping non-negative")
        if self.unloaded_radius <= 0.0 or self.load_eps <= 0.0:
            raise ValueError("the tyre radius and the load smoothing width must be positive")


@dataclass(frozen=True)
class ContactForces:
    """One tyre at one instant (casadi expressions)."""

    W_h: object  # 6 x 1 wrench on the wheel, components in {H}
    fz_penalty: object  # k_t d + c_t d_dot before smoothing [N]
    fz: object  # smoothed normal load [N]
    fx: object  # along x_n [N]
    fy: object  # along y_n [N]
    slip_ratio: object  # kappa [-] (0 when frictionless)
    slip_angle: object  # alpha [rad] (0 when frictionless)
    camber: object  # gamma [rad]
    deflection: object  # d [m]
    loaded_radius: object  # R_l, hub to contact point in the wheel plane [m]
    deflection_rate: object  # d_dot = -n . v_P [m/s]
    point: object  # O_n in {G}
    normal: object  # n in {G}
    x_n: object  # {N}'s forward axis in {G}
    y_n: object  # {N}'s lateral axis in {G}


def _lowest_point(c, y_h, n, radius):
    """(P, r_up, x_n): the lowest point of the wheel's circle over a plane of normal n."""
    x_n = ca.cross(y_h, n)
    x_n = x_n / ca.norm_2(x_n)
    r_up = ca.cross(x_n, y_h)
    return c - radius * r_up, r_up, x_n


def tyre_contact(t: TyreContact, g_gh, V_h, omega, road, left: bool) -> ContactForces:
    """Contact forces of the wheel on knuckle pose g_gh, knuckle twist V_h (in {H}) and spin
    omega (relative to the knuckle), on `road` (a `RoadPatch` or `RoadPlane`); `left`: the wheel's
    side, for a tyre whose coefficients are of one side (`mltp.vehicle.tyre.wheel_forces`)."""
    R, c = rotation(g_gh), translation(g_gh)
    y_h = R[:, 1]
    origin, n = road.contact_plane(c, lambda normal: _lowest_point(c, y_h, normal, t.unloaded_radius)[0])
    P, r_up, x_n = _lowest_point(c, y_h, n, t.unloaded_radius)
    y_n = ca.cross(n, x_n)
    cos_g = ca.dot(n, r_up)
    gamma = ca.atan2(-ca.dot(y_h, n), cos_g)
    d = -ca.dot(n, P - origin)
    O_n = P + d * n
    v_h, w_h = V_h[0:3], V_h[3:6]

    def velocity(point):  # of the knuckle's material point, in {G}
        return R @ (v_h + ca.cross(w_h, R.T @ (point - c)))

    d_dot = -ca.dot(n, velocity(P))
    fz_penalty = t.radial_stiffness * d + t.radial_damping * d_dot
    fz = tyre.smooth_positive(fz_penalty, t.load_eps)
    loaded_radius = t.unloaded_radius - d * cos_g  # -x_n . (y_h x (O_n - c))
    if t.mf is None:
        fx = fy = kappa = alpha = ca.SX(0)
    else:
        v_o = velocity(O_n)
        kappa, alpha = tyre.slips(ca.dot(v_o, x_n), ca.dot(v_o, y_n), omega, loaded_radius)
        fx, fy = tyre.wheel_forces(t.mf, fz, kappa, alpha, gamma, left)
    f_h = R.T @ (fx * x_n + fy * y_n + fz * n)
    r_h = R.T @ (O_n - c)
    return ContactForces(
        W_h=ca.vertcat(f_h, ca.cross(r_h, f_h)),
        fz_penalty=fz_penalty,
        fz=fz,
        fx=fx,
        fy=fy,
        slip_ratio=kappa,
        slip_angle=alpha,
        camber=gamma,
        deflection=d,
        loaded_radius=loaded_radius,
        deflection_rate=d_dot,
        point=O_n,
        normal=n,
        x_n=x_n,
        y_n=y_n,
    )
