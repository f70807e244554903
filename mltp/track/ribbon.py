"""The 3D track ribbon: a smoothed centre line with banking and widths, parametrised by arc length.

Model (DESIGN.md sec. 3 and 4). The samples p_i = (x, y, z)_i, the banking phi_i and the widths
w_l,i, w_r,i are fitted jointly as one vector-valued quintic B-spline q(u) of the cumulative chord
length u of the samples (periodic for a closed lap, with the closing chord included). The fit is
a penalised least-squares (smoothing) spline,

    min_q  int |y(u) - q(u)|^2 du  +  ell^6 int |q'''(u)|^2 du,                     (1)

with the data integral approximated by the trapezoid rule over the samples. In the continuous
limit (1) is the linear filter with transfer function 1 / (1 + (ell * k)^6) at wavenumber k
[rad/m]: a third-order Butterworth low-pass with cut-off wavelength 2 pi ell. Straight lines and
parabolas pass unchanged; a circle of radius R shrinks by the relative amount (ell / R)^6. The
smoothing length is ell = smoothing * resample_spacing, where resample_spacing is the uniform knot
spacing (the resolution of the fitted ribbon). The quintic spline is C4, so curvature and its
first two derivatives are continuous (no kinks in the frames or in omega).

Arc length. s(u) = int_0^u |c'(v)| dv is integrated by Gauss-Legendre quadrature span by span,
and a query s is mapped to u by Newton's method on s(u) - s = 0. Derivatives with respect to s
follow from the chain rule with du/ds = 1 / |c'(u)|, so the curve c(u(s)) is parametrised by arc
length to the accuracy of the quadrature (|dc/ds| = 1 exactly in the derivative formulas):

    t = dc/ds = c' / |c'|,        dt/ds = (c'' - (t . c'') t) / |c'|^2.                (2)

Frames. R_gs = Rz(psi) Ry(theta) Rx(phi) with the heading psi = atan2(t_y, t_x) (unwrapped
along s), pitch theta = -asin(t_z) (a climb has negative pitch) and roll phi = banking (positive
raises the left edge). The angular velocity per unit arc length in {S}, dR/ds = R hat(omega),
follows from the ZYX Euler rates: omega = phi' e_x + theta' Rx(phi)^T e_y
+ psi' (Ry(theta) Rx(phi))^T e_z, i.e.

    omega_x = phi' - psi' sin(theta)
    omega_y = theta' cos(phi) + psi' cos(theta) sin(phi)                                (3)
    omega_z = psi' cos(theta) cos(phi) - theta' sin(phi)

with psi' = (t_x t_y' - t_y t_x') / (t_x^2 + t_y^2), theta' = -t_z' / cos(theta) and
phi' = bank'(u) / |c'(u)|. Since dx_s/ds = R (omega x e_x), d2c/ds2 = omega_z y_s - omega_y z_s:
omega_z is the geodesic curvature (positive turning left) and omega_y the normal curvature
(positive on a crest).

Edges. The left edge e_l = c + w_l y_s has de_l/ds = (1 - w_l omega_z) x_s + w_l' y_s
+ w_l omega_x z_s, so its tangent reverses (the offset line folds over itself) where
w_l omega_z >= 1; likewise the right edge e_r = c - w_r y_s folds where -w_r omega_z >= 1.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline
from scipy.sparse.linalg import splu

from mltp.track.frames import TrackFrames

DEGREE = 5  # quintic B-splines: C4 curve, so omega is C2
PENALTY_ORDER = 3  # penalise the third derivative, eq. (1)
CLOSURE_GAP_FACTOR = 4.0  # a closed lap's last sample lies within this many median spacings of the first
MAX_PITCH_RAD = math.radians(60.0)  # Euler ZYX heading is singular at |pitch| = 90 deg
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(10)
_NEWTON_TOL = 1e-10  # [m] on s(u) - s
_NEWTON_MAX_ITER = 30

# channels of the fitted vector spline q(u)
_X, _Y, _Z, _BANK, _WL, _WR = range(6)


class TrackError(ValueError):
    """Invalid track data or geometry; the message names the quantity, the arc length and the value."""


def _penalised_spline(u, values, weights, period, n_spans, closed, ell):
    """Solve the smoothing problem (1) on uniform knots; returns a BSpline of q(u) on [0, period].

    Basis: B-splines of degree k = DEGREE on the uniform knots t_j = (j - k) h, j = 0..n+2k,
    h = period / n (n = n_spans); the n + k functions cover [0, period]. For a closed lap the
    coefficients wrap, c_{j+n} = c_j (matrix W), which makes q periodic with all derivatives.
    Penalty: with uniform knots the m-th derivative of sum_j c_j B_{j,k} is
    h^-m sum_j (Delta^m c)_j B_{j,k-m} on the knots t[m:-m] (the B-spline derivative formula,
    de Boor, A Practical Guide to Splines, ch. X, applied m times with t_{j+k} - t_j = k h), so
    int (q^(m))^2 = h^-2m (D c)^T G (D c) with D the m-th difference matrix and
    G the Gram matrix of the degree k-m B-splines, integrated exactly by Gauss-Legendre.
    The normal equations W^T (A^T diag(w) A + ell^2m P) W c = W^T A^T diag(w) y are sparse.
    """
    k, m = DEGREE, PENALTY_ORDER
    h = period / n_spans
    knots = h * np.arange(-k, n_spans + k + 1)
    n_ext = n_spans + k
    if closed:
        wrap = sp.csr_matrix((np.ones(n_ext), (np.arange(n_ext), np.arange(n_ext) % n_spans)),
                             shape=(n_ext, n_spans))
    else:
        wrap = sp.identity(n_ext, format="csr")
    design = BSpline.design_matrix(u, knots, k)
    diff = sp.identity(n_ext, format="csr")
    for _ in range(m):
        diff = (diff[1:] - diff[:-1]).tocsr()
    gl_x, gl_w = np.polynomial.legendre.leggauss(k - m + 1)  # exact for degree 2(k - m)
    left = h * np.arange(n_spans)
    xq = (left[:, None] + 0.5 * h * (gl_x[None, :] + 1.0)).ravel()
    wq = np.tile(0.5 * h * gl_w, n_spans)
    basis_low = BSpline.design_matrix(xq, knots[m:-m], k - m)
    gram = basis_low.T @ sp.diags(wq) @ basis_low
    penalty = diff.T @ gram @ diff / h ** (2 * m)
    data = design.T @ sp.diags(weights) @ design
    lhs = (wrap.T @ (data + ell ** (2 * m) * penalty) @ wrap).tocsc()
    rhs = wrap.T @ (design.T @ (weights[:, None] * values))
    coef = splu(lhs).solve(np.asarray(rhs))
    return BSpline(knots, wrap @ coef, k)


class Ribbon:
    """Smoothed 3D ribbon; build it with `Ribbon.from_samples` (see the module docstring)."""

    def __init__(self, spline: BSpline, *, name: str, closed: bool, period: float, n_spans: int):
        self._q = spline
        self._dq = spline.derivative(1)
        self._ddq = spline.derivative(2)
        self.name = name
        self.closed = closed
        self._period = period  # chord-parameter range [0, period] of u
        self._h = period / n_spans
        self._u_knots = self._h * np.arange(n_spans + 1)
        span_lengths = self._arc_integral(self._u_knots[:-1], self._u_knots[1:])
        self._s_knots = np.concatenate(([0.0], np.cumsum(span_lengths)))
        self.length = float(self._s_knots[-1])
        # reference heading on a fine grid, unwrapped once, to pick the branch of atan2 anywhere
        n_grid = max(int(math.ceil(self.length / min(0.5, 0.25 * self._h))), 8)
        self._s_grid = np.linspace(0.0, self.length, n_grid + 1)
        t_grid = self._tangent(self._u_of_s(self._s_grid))[0]
        self._yaw_grid = np.unwrap(np.arctan2(t_grid[:, 1], t_grid[:, 0]))

    # ----------------------------------------------------------------------------- construction
    @classmethod
    def from_samples(cls, x, y, z, bank, width_left, width_right, *, closed: bool, name: str,
                     smoothing: float = 1.0, resample_spacing: float = 2.0) -> Ribbon:
        """Fit a ribbon to centre-line samples (all arrays of equal length, in metres / radians).

        `smoothing` is the dimensionless strength: the smoothing length of eq. (1) is
        ell = smoothing * resample_spacing, and resample_spacing [m] is the knot spacing.
        A closed lap's samples must come round to the first one: the last sample either repeats the
        first (it is dropped) or lies within CLOSURE_GAP_FACTOR median sample spacings of it.
        Raises TrackError for invalid samples and, via `check()`, for invalid fitted geometry.
        """
        names = ("x", "y", "z", "bank", "width_left", "width_right")
        arrays = [np.asarray(a, dtype=float).ravel() for a in (x, y, z, bank, width_left, width_right)]
        sizes = {n: a.size for n, a in zip(names, arrays)}
        if len(set(sizes.values())) != 1:
            raise TrackError(f"track '{name}': sample arrays differ in length: {sizes}")
        if not (smoothing > 0.0 and resample_spacing > 0.0):
            raise TrackError(f"track '{name}': smoothing ({smoothing}) and resample_spacing "
                             f"({resample_spacing} m) must be positive")
        for n, a in zip(names, arrays):
            bad = np.flatnonzero(~np.isfinite(a))
            if bad.size:
                raise TrackError(f"track '{name}': {n} is not finite at sample {bad[0]} (value {a[bad[0]]})")
        if arrays[0].size < 4:
            raise TrackError(f"track '{name}': {arrays[0].size} samples; at least 4 are needed")
        points = np.column_stack(arrays[:3])
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        s_chord = np.concatenate(([0.0], np.cumsum(chords)))
        if s_chord[-1] <= 0.0:
            raise TrackError(f"track '{name}': zero length (all {points.shape[0]} samples coincide)")
        spacing = float(np.median(chords))
        if closed:
            gap = float(np.linalg.norm(points[-1] - points[0]))
            if gap <= 1e-6 * spacing:  # the last sample repeats the first: drop it
                arrays = [a[:-1] for a in arrays]
                points, chords, s_chord = points[:-1], chords[:-1], s_chord[:-1]
            elif gap > CLOSURE_GAP_FACTOR * spacing:
                raise TrackError(
                    f"track '{name}' is closed but does not close: the last sample (s = {s_chord[-1]:.1f} m) "
                    f"is {gap:.2f} m from the first, more than {CLOSURE_GAP_FACTOR:g} x the median sample "
                    f"spacing {spacing:.2f} m; pass closed=False for an open sector")
        dup = np.flatnonzero(chords <= 1e-6 * spacing)
        if dup.size:
            i = dup[0]
            raise TrackError(f"track '{name}': duplicated consecutive points at samples {i} and {i + 1} "
                             f"(s = {s_chord[i]:.3f} m, distance {chords[i]:.3g} m)")
        for n, a in (("width_left", arrays[_WL]), ("width_right", arrays[_WR])):
            bad = np.flatnonzero(a <= 0.0)
            if bad.size:
                i = bad[0]
                raise TrackError(f"track '{name}': {n} must be positive; {n} = {a[i]:.4g} m at sample {i} "
                                 f"(s = {s_chord[i]:.1f} m)")
        if closed:
            closing = float(np.linalg.norm(points[0] - points[-1]))
            period = float(s_chord[-1] + closing)
            u = s_chord
            weights = 0.5 * (np.diff(u, append=period) + np.diff(u, prepend=u[-1] - period))
            n_spans = max(int(math.ceil(period / resample_spacing)), 2 * DEGREE)
        else:
            period = float(s_chord[-1])
            u = s_chord
            steps = np.diff(u)
            weights = 0.5 * (np.concatenate((steps, [0.0])) + np.concatenate(([0.0], steps)))
            n_spans = max(int(math.ceil(period / resample_spacing)), 1)
        spline = _penalised_spline(u, np.column_stack(arrays), weights, period, n_spans, closed,
                                   smoothing * resample_spacing)
        ribbon = cls(spline, name=name, closed=closed, period=period, n_spans=n_spans)
        ribbon.check()
        return ribbon

    # ------------------------------------------------------------------------ arc length <-> u
    def _speed(self, u):
        d = self._dq(u)
        return np.linalg.norm(d[..., :3], axis=-1)

    def _arc_integral(self, a, b):
        """int_a^b |c'(u)| du by 10-point Gauss-Legendre (a, b arrays of equal shape)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        uq = mid[..., None] + half[..., None] * _GL_NODES
        return half * (self._speed(uq) @ _GL_WEIGHTS)

    def _u_of_s(self, s):
        """Invert s(u) = s by Newton's method, starting from linear interpolation within the span."""
        s = np.asarray(s, float)
        j = np.clip(np.searchsorted(self._s_knots, s, side="right") - 1, 0, len(self._u_knots) - 2)
        s0, s1 = self._s_knots[j], self._s_knots[j + 1]
        u0 = self._u_knots[j]
        u = u0 + (s - s0) / (s1 - s0) * self._h
        for _ in range(_NEWTON_MAX_ITER):
            residual = s0 + self._arc_integral(u0, u) - s
            u = u - residual / self._speed(u)
            if np.all(np.abs(residual) < _NEWTON_TOL):
                break
        return np.clip(u, 0.0, self._period)

    def _as_s(self, s):
        s = np.asarray(s, float)
        tol = 1e-9 * max(self.length, 1.0)
        if s.size and (s.min() < -tol or s.max() > self.length + tol):
            raise ValueError(f"track '{self.name}': arc length outside [0, {self.length:.3f}] m: "
                             f"[{s.min():.3f}, {s.max():.3f}]")
        return np.clip(s, 0.0, self.length)

    # ------------------------------------------------------------------------------- geometry
    def _tangent(self, u):
        """Unit tangent t, dt/ds (eq. 2), |c'(u)| and q(u), q'(u) at parameter values u."""
        q, dq, ddq = self._q(u), self._dq(u), self._ddq(u)
        speed = np.linalg.norm(dq[..., :3], axis=-1)
        t = dq[..., :3] / speed[..., None]
        normal_part = ddq[..., :3] - np.sum(t * ddq[..., :3], axis=-1)[..., None] * t
        dt = normal_part / speed[..., None] ** 2
        return t, dt, speed, q, dq

    def point(self, s):
        """Centre-line point c(s) in {G}: shape (3,) for a scalar s, (n, 3) for n values."""
        return self._q(self._u_of_s(self._as_s(s)))[..., :3]

    def _euler_and_omega(self, s):
        u = self._u_of_s(s)
        t, dt, speed, q, dq = self._tangent(u)
        yaw_atan = np.arctan2(t[..., 1], t[..., 0])
        yaw_ref = np.interp(s, self._s_grid, self._yaw_grid)
        yaw = yaw_atan + 2.0 * np.pi * np.round((yaw_ref - yaw_atan) / (2.0 * np.pi))
        pitch = -np.arcsin(np.clip(t[..., 2], -1.0, 1.0))
        roll = q[..., _BANK]
        horizontal = t[..., 0] ** 2 + t[..., 1] ** 2
        d_yaw = (t[..., 0] * dt[..., 1] - t[..., 1] * dt[..., 0]) / horizontal
        d_pitch = -dt[..., 2] / np.sqrt(horizontal)
        d_roll = dq[..., _BANK] / speed
        sp_, cp = np.sin(pitch), np.cos(pitch)
        sr, cr = np.sin(roll), np.cos(roll)
        omega = np.stack((d_roll - d_yaw * sp_,
                          d_pitch * cr + d_yaw * cp * sr,
                          d_yaw * cp * cr - d_pitch * sr), axis=-1)
        return q, np.stack((yaw, pitch, roll), axis=-1), omega

    def curvature(self, s):
        """Geodesic curvature omega_z(s) of the centre line on the ribbon [1/m], positive turning left.

        On a flat, unbanked track it is the planar curvature d(heading)/ds.
        """
        return self._euler_and_omega(self._as_s(s))[2][..., 2]

    def surface_points(self, s):
        """Centre-line points c(s) (n, 3) and left unit vectors y_s(s) (n, 3) of the ribbon surface
        p(s, n) = c(s) + n y_s(s) at any s: wrapped on a closed lap; an open sector's surface goes on
        as the plane of its end frame beyond either end (the wheels reach past the first and last node)."""
        s = np.asarray(s, float).ravel()
        inside = np.mod(s, self.length) if self.closed else np.clip(s, 0.0, self.length)
        q, euler, _ = self._euler_and_omega(inside)
        rotation = euler_zyx_to_rotation(euler)
        beyond = np.zeros_like(s) if self.closed else s - inside  # how far past an open end
        return q[:, :3] + beyond[:, None] * rotation[:, :, 0], rotation[:, :, 1]

    def frames(self, s_nodes) -> TrackFrames:
        """Track frames {S_k} at the arc lengths s_nodes (strictly increasing, within [0, length])."""
        s = self._as_s(np.asarray(s_nodes, float).ravel())
        if s.size < 2 or np.any(np.diff(s) <= 0.0):
            raise ValueError(f"track '{self.name}': s_nodes must hold at least 2 strictly increasing values")
        q, euler, omega = self._euler_and_omega(s)
        rotation = euler_zyx_to_rotation(euler)
        return TrackFrames(name=self.name, closed=self.closed, length=self.length, s=s,
                           origin=q[:, :3].copy(), rotation=rotation, euler_zyx=euler, omega=omega,
                           width_left=q[:, _WL].copy(), width_right=q[:, _WR].copy(),
                           surface=self.surface_points)

    # ----------------------------------------------------------------------------- validation
    def check(self) -> None:
        """Verify the fitted ribbon; raise TrackError naming the quantity, s and the value.

        Checked on a grid finer than the knot spacing: smoothed widths positive, |pitch| below
        MAX_PITCH_RAD (Euler ZYX is singular at 90 deg), and neither edge folding over, i.e.
        w_l omega_z < 1 and -w_r omega_z < 1 (module docstring, "Edges"). Sample-level problems
        (too few samples, zero length, duplicates, non-positive sample widths, a closed lap that
        does not close) are rejected by `from_samples` before a ribbon can exist.
        """
        s = self._s_grid
        q, euler, omega = self._euler_and_omega(s)
        for label, values in (("width_left", q[:, _WL]), ("width_right", q[:, _WR])):
            i = int(np.argmin(values))
            if values[i] <= 0.0:
                raise TrackError(f"track '{self.name}': smoothed {label} must be positive; "
                                 f"{label} = {values[i]:.4g} m at s = {s[i]:.1f} m")
        i = int(np.argmax(np.abs(euler[:, 1])))
        if abs(euler[i, 1]) >= MAX_PITCH_RAD:
            raise TrackError(f"track '{self.name}': pitch = {math.degrees(euler[i, 1]):.1f} deg at "
                             f"s = {s[i]:.1f} m exceeds {math.degrees(MAX_PITCH_RAD):.0f} deg")
        for label, width, sign in (("left", q[:, _WL], 1.0), ("right", q[:, _WR], -1.0)):
            fold = sign * width * omega[:, 2]
            i = int(np.argmax(fold))
            if fold[i] >= 1.0:
                raise TrackError(
                    f"track '{self.name}': the {label} edge folds over itself: width_{label} * geodesic "
                    f"curvature = {fold[i]:.3f} >= 1 at s = {s[i]:.1f} m (width_{label} = {width[i]:.2f} m, "
                    f"radius of curvature = {1.0 / abs(omega[i, 2]):.2f} m)")


def euler_zyx_to_rotation(euler: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) for euler[..., :] = (yaw, pitch, roll); shape (..., 3, 3)."""
    yaw, pitch, roll = np.moveaxis(np.asarray(euler, float), -1, 0)
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp_ = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    rows = [
        [cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
        [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
        [-sp_, cp * sr, cp * cr],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)
