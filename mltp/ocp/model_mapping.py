"""Double-track solution -> initial trajectory of the multibody (ABA) model on the same mesh.

Every point of the ABA's mesh (nodes and collocation points) is mapped from the double-track's
state at that point: the node states `x` and, for the collocation points, the double-track's own
collocation states `xc` (its s, n, xi, vx, vy, r, wheel speeds), so the guess follows the
double-track's curved path between nodes instead of the chord (a linear interpolation between the
nodes misses the heading's change across an interval: about v dpsi / 2 of position-rate error).

`balance=True` (the default; DESIGN.md sec. 4) then puts each point in the quasi-static equilibrium
of the corner it is in: with the double-track's controls, chassis speeds (vx, vy, r in {C}) and
wheel speeds, and the road plane the transcription gives that point (`collocation_roads`), a
Newton solve of the ABA itself (`VehicleModel.dynamics`, tyres with friction) finds the chassis
height over the road plane, its pitch and roll relative to the road, and the four suspension
travels such that the chassis' vertical, roll and pitch accelerations and the four unsprung
accelerations (rows vz, wx, wy, zddot of the state derivative) vanish: the springs and tyres carry
the corner's load transfer and the aero load instead of the static weight. Two passes: the second
adds the rates of the first pass's solution (suspension velocities, chassis heave, pitch and roll
rates, by finite differences in time over the points) to the twist and repeats the solve with the
dampers loaded. All points are solved at once (casadi's map on two threads), the first pass from the
static equilibrium of the start, the second from the first pass's solution; a point whose Newton
solve fails, or ends at a root that is not a car on its wheels (`_plausible`), is solved again from
the point before it, and keeps that point's equilibrium when it fails again (all points at once:
docs/performance.md compares it with point after point). Radau only (its last collocation point
is the next node); other schemes get the static mapping.

`balance=False` is the former static mapping: the ABA's own centre-line guess at the double-track's
forward speed supplies the static chassis height, pitch and roll over the road and the static
suspension travel (with the downforce of that speed); suspension rates are zero, and collocation
states are interpolated linearly in arc length between the nodes.

In both the chassis is placed at the double-track's (n, xi) with its twist from (vx, vy, r)
(`multibody_model.place_chassis`), the wheel speeds are the double-track's (balanced: scaled by R / R_l
to keep its slip ratios, see `_radius_ratio`), and controls and
interval durations are copied. The ABA has no algebraic variables.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mltp.ocp.collocation import Collocation
from mltp.ocp.transcription import Trajectory, collocation_roads, road_vectors
from mltp.spatial.so3 import Rx, Ry, Rz
from mltp.track.frames import TrackFrames
from mltp.track.ribbon import euler_zyx_to_rotation
from mltp.vehicle.model import ROAD_SIZE, VehicleModel, frame_vector
from mltp.vehicle.multibody_model import I_OMEGA, I_PITCH, I_ROLL, I_Z, STATIC_ROWS, place_chassis
from mltp.vehicle.params import CarParams

_NEWTON = {"abstol": 1e-8, "max_iter": 40, "error_on_fail": False, "show_eval_warnings": False}
#: A point's equilibrium counts when its accelerations (rows STATIC_ROWS) are below this [m/s^2, rad/s^2].
BALANCE_TOL = 1e-5
#: a balanced attitude counts up to this multiple of the attitude the wheel travel allows (`_plausible`)
ATTITUDE_MARGIN = 2.0


def dt_to_aba(dt_traj: Trajectory, frames: TrackFrames, dt_model: VehicleModel, aba_model: VehicleModel,
              car: CarParams, colloc: Collocation, balance: bool = True, road: str = "surface") -> Trajectory:
    """The ABA trajectory (physical values) of a double-track trajectory on the same mesh.

    `road` is the transcription's road mode (`MeshSettings.road`): it decides the road plane a
    collocation point's tyres contact, which the balanced guess is put on."""
    if dt_model.name != "dt" or aba_model.name != "aba":
        raise ValueError(f"dt_to_aba maps a 'dt' trajectory to the 'aba' model, got {dt_model.name!r}, "
                         f"{aba_model.name!r}")
    if not balance or not colloc.ends_at_one:  # the balanced points follow Radau's layout
        return _static_mapping(dt_traj, frames, dt_model, aba_model, colloc)
    return _balanced_mapping(dt_traj, frames, dt_model, aba_model, car, colloc, road)


def _static_mapping(dt_traj, frames, dt_model, aba_model, colloc) -> Trajectory:
    idx = {name: i for i, name in enumerate(dt_model.state_names)}
    xd = dt_traj.x
    n, xi, vx, vy, r = (xd[:, idx[k]] for k in ("n", "xi", "vx", "vy", "r"))
    omega = xd[:, [idx[k] for k in ("omega_fl", "omega_fr", "omega_rl", "omega_rr")]]
    m = len(frames.s)
    kappa = frames.omega[:, 2]
    x_static, _, _ = aba_model.initial_guess(frames, vx, kappa, np.zeros(m))
    x = np.zeros((m, aba_model.nx))
    for k in range(m):
        R, o = frames.rotation[k], frames.origin[k]
        rel = R.T @ (x_static[k, 0:3] - o)
        R_rel = R.T @ euler_zyx_to_rotation(x_static[k, 3:6])  # static pitch and roll over the road
        static = np.zeros(aba_model.nx)
        static[2] = rel[2]
        static[I_PITCH] = -np.arcsin(np.clip(R_rel[2, 0], -1.0, 1.0))
        static[I_ROLL] = np.arctan2(R_rel[2, 1], R_rel[2, 2])
        x[k, :12] = place_chassis(R, o, frames.euler_zyx[k, 0], frames.omega[k], n[k], xi[k], vx[k], vy[k],
                                  r[k], static)
    x[:, I_Z:I_Z + 4] = x_static[:, I_Z:I_Z + 4]
    x[:, I_OMEGA:I_OMEGA + 4] = omega
    s = frames.s
    N, d = m - 1, colloc.degree
    sc = (s[:-1, None] + colloc.tau[None, 1:] * np.diff(s)[:, None]).ravel()
    xc = np.column_stack([np.interp(sc, s, x[:, i]) for i in range(aba_model.nx)]).reshape(N, d, -1)
    return Trajectory(x=x, xc=xc, zc=np.zeros((N, d, 0)), zn=np.zeros((m, 0)), u=dt_traj.u.copy(),
                      h=dt_traj.h.copy())


# --- balanced mapping -------------------------------------------------------------------------------

def _dt_points(dt_traj, frames, colloc):
    """DT states at every point in time order (node 0, then per interval its collocation points, the
    last being the next node for Radau), with (interval, tau, time) of each point. A collocation
    state whose s lies outside its interval (a trajectory without meaningful collocation states)
    is replaced by the linear interpolation of the node states in tau."""
    N, d = frames.n_intervals, colloc.degree
    tau = colloc.tau[1:]
    t_nodes = np.concatenate([[0.0], np.cumsum(dt_traj.h)])
    pts, ks, taus, ts = [dt_traj.x[0]], [0], [0.0], [0.0]
    for k in range(N):
        for j in range(d):
            xc = dt_traj.xc[k, j] if dt_traj.xc.shape[1] == d else None
            lo, hi = frames.s[k], frames.s[k + 1]
            tol = 1e-6 * (hi - lo)
            if xc is None or not np.all(np.isfinite(xc)) or not (lo - tol <= xc[0] <= hi + tol):
                xc = (1 - tau[j]) * dt_traj.x[k] + tau[j] * dt_traj.x[k + 1]
            if colloc.ends_at_one and j == d - 1:
                xc = dt_traj.x[k + 1]
            pts.append(xc)
            ks.append(k)
            taus.append(tau[j])
            ts.append(t_nodes[k] + tau[j] * dt_traj.h[k])
    return np.array(pts), np.array(ks), np.array(taus), np.array(ts)


def _horizontal_frame(frames: TrackFrames, k: int, s: float):
    """Centre-line point, unit tangent, yaw and omega at arc length s in interval k: cubic Hermite
    in s between the node frames (tangents x_s), yaw and omega linear."""
    s0, s1 = frames.s[k], frames.s[k + 1]
    L = s1 - s0
    t = float(np.clip((s - s0) / L, 0.0, 1.0))
    p0, p1 = frames.origin[k], frames.origin[k + 1]
    m0, m1 = frames.rotation[k][:, 0] * L, frames.rotation[k + 1][:, 0] * L
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    point = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
    d00, d10, d01, d11 = 6 * t**2 - 6 * t, 3 * t**2 - 4 * t + 1, -6 * t**2 + 6 * t, 3 * t**2 - 2 * t
    tangent = d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1
    yaw = (1 - t) * frames.euler_zyx[k, 0] + t * frames.euler_zyx[k + 1, 0]
    omega = (1 - t) * frames.omega[k] + t * frames.omega[k + 1]
    return point, tangent / np.linalg.norm(tangent), yaw, omega, t


def _point_frame(point, tangent, road):
    """(R_c, o_c): z along the road frame's normal (of the vector `road`), x the tangent in that
    plane, origin the centre-line point moved onto the plane along the normal."""
    o_p, z = road[7:10], road[16:19] / np.linalg.norm(road[16:19])
    x = tangent - np.dot(tangent, z) * z
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return R, point - np.dot(point - o_p, z) * z


def _state_function(aba_model: VehicleModel) -> ca.Function:
    """(y, data) -> ABA state (24), y = (height over the plane, pitch, roll relative to the point
    frame, travel (4)); data = R_c (9, column-major), o_c, (n, xi), v_c (3), w_c (3), wheel speeds
    (4), travel rates (4), as `place_chassis` places the chassis."""
    y, data = ca.SX.sym("y", 7), ca.SX.sym("data", 31)
    Rc, oc = ca.reshape(data[0:9], 3, 3), data[9:12]
    n, xi, v_c, w_c = data[12], data[13], data[14:17], data[17:20]
    omega, zdot = data[20:24], data[24:28]
    R_rel = Ry(y[1]) @ Rx(y[2])
    R_gb = Rc @ Rz(xi) @ R_rel
    d_gb = oc + n * Rc[:, 1] + y[0] * Rc[:, 2]
    phi = ca.vertcat(ca.atan2(R_gb[1, 0], R_gb[0, 0]), -ca.asin(R_gb[2, 0]), ca.atan2(R_gb[2, 1], R_gb[2, 2]))
    x = ca.vertcat(d_gb, phi, R_rel.T @ v_c, R_rel.T @ w_c, y[3:7], zdot, omega)
    return ca.Function("mapped_state", [y, data], [x])


def _balance_solver(aba_model: VehicleModel, state: ca.Function):
    y, data = ca.SX.sym("y", 7), ca.SX.sym("data", 31)
    u, road = ca.SX.sym("u", aba_model.nu), ca.SX.sym("road", ROAD_SIZE)
    p = ca.SX.sym("p", len(aba_model.param_names))
    x = state(y, data)
    xdot, _ = aba_model.dynamics(x, ca.SX(0, 1), u, road, p)
    g = xdot[list(STATIC_ROWS)]
    par = ca.vertcat(data, u, road, p)
    solver = ca.rootfinder("balance", "newton", {"x": y, "p": par, "g": g}, _NEWTON)
    residual = ca.Function("balance_residual", [y, par], [g])
    return solver, residual


def _radius_ratio(aba_model: VehicleModel, state: ca.Function, Y, data, u_pts, roads, p, car: CarParams) -> np.ndarray:
    """R / R_l per point and wheel: the double-track's wheel speeds give its slip ratios with the
    wheel radius R, the multibody's tyres slip with their loaded radius R_l (`mltp.vehicle.contact`),
    which is R at rest and shorter under load transfer and downforce. Scaling omega by R / R_l keeps
    the double-track's slip ratios (unscaled, a wheel carrying 1,500 N would start with -4 % slip)."""
    names = aba_model.output_extra_names
    cols = [names.index(f"loaded_radius_{w}") for w in ("fl", "fr", "rl", "rr")]
    y, dat = ca.SX.sym("y", 7), ca.SX.sym("data", 31)
    u, road, par = ca.SX.sym("u", aba_model.nu), ca.SX.sym("road", ROAD_SIZE), ca.SX.sym("p", len(p))
    extra = aba_model.outputs(state(y, dat), ca.SX(0, 1), u, road, par)[5]
    radius = ca.Function("loaded_radius", [y, dat, u, road, par], [extra[cols]]).map(len(Y))
    return car.wheel_radius / np.asarray(radius(Y.T, data.T, u_pts.T, roads.T, np.tile(p, (len(Y), 1)).T)).T


def _balance_points(solver: ca.Function, residual: ca.Function, Y0: np.ndarray, par: np.ndarray,
                    y_start: np.ndarray, plausible) -> np.ndarray:
    """Every point's equilibrium (rows of `par`), all solved at once from the rows of Y0. A point
    whose solve fails, or ends at a root `plausible` (rows of Y -> bool) rejects, is solved again
    from the point before it (in time order, from `y_start` for the first), and keeps that point's
    equilibrium when it fails again."""
    def accepted(Y, par):
        return _balanced(residual, Y, par) & plausible(Y)

    Y = np.asarray(solver.map(len(Y0), "thread", 2)(Y0.T, par.T)).T
    for i in np.flatnonzero(~accepted(Y, par)):
        y_prev = Y[i - 1] if i > 0 else y_start
        y_i = np.asarray(solver(y_prev, par[i])).ravel()
        Y[i] = y_i if accepted(y_i[None, :], par[i:i + 1])[0] else y_prev
    return Y


def _balanced(residual: ca.Function, Y: np.ndarray, par: np.ndarray) -> np.ndarray:
    """Which rows of Y are finite equilibria (accelerations below BALANCE_TOL)."""
    res = np.abs(np.asarray(residual.map(len(Y))(Y.T, par.T))).max(axis=0)
    return np.all(np.isfinite(Y), axis=1) & np.isfinite(res) & (res < BALANCE_TOL)


def _plausible(aba_model: VehicleModel, car: CarParams):
    """Rows of Y (height, pitch, roll relative to the road, travels) -> which are a car on its wheels:
    travels within the NLP's bounds, and pitch and roll within ATTITUDE_MARGIN times the attitude
    at which one wheel pair is at full bump and the other at full droop (the travel range over the
    wheelbase, over the narrower track). The smoothed contact admits other roots with the same
    vanishing accelerations, the chassis far over on its nose or side (docs/performance.md)."""
    lo, hi = aba_model.state_lb[I_Z:I_Z + 4], aba_model.state_ub[I_Z:I_Z + 4]
    travel = float(np.min(hi - lo))
    pitch_max = ATTITUDE_MARGIN * np.arctan(travel / car.wheelbase)
    roll_max = ATTITUDE_MARGIN * np.arctan(travel / min(car.track_front, car.track_rear))

    def plausible(Y: np.ndarray) -> np.ndarray:
        z = Y[:, 3:7]
        return (np.all((z >= lo) & (z <= hi), axis=1) & (np.abs(Y[:, 1]) <= pitch_max)
                & (np.abs(Y[:, 2]) <= roll_max))
    return plausible


def _balanced_mapping(dt_traj, frames, dt_model, aba_model, car, colloc, road_mode) -> Trajectory:
    idx = {name: i for i, name in enumerate(dt_model.state_names)}
    pts, ks, taus, ts = _dt_points(dt_traj, frames, colloc)
    N, d = frames.n_intervals, colloc.degree
    roads_n = road_vectors(frames, road_mode, aba_model.contact_reach)
    roads_c = collocation_roads(frames, colloc, road_mode, aba_model.contact_reach).T  # (N*d, ROAD_SIZE)
    n_pts = len(pts)
    # per point: frame data, twist in {C}
    base = np.zeros((n_pts, 31))
    roads = np.zeros((n_pts, ROAD_SIZE))
    yaw_target = np.zeros(n_pts)
    for i in range(n_pts):
        k = ks[i]
        roads[i] = roads_n[0] if i == 0 else roads_c[k * d + (i - 1) % d]
        s, n, xi, vx, vy, r = (pts[i, idx[c]] for c in ("s", "n", "xi", "vx", "vy", "r"))
        if i == 0:
            point, tangent, yaw, omega_s = (frames.origin[0], frames.rotation[0][:, 0], frames.euler_zyx[0, 0],
                                            frames.omega[0])
        else:
            point, tangent, yaw, omega_s, _ = _horizontal_frame(frames, k, s)
        Rc, oc = _point_frame(point, tangent, roads[i])
        c, sn = np.cos(xi), np.sin(xi)
        s_dot = (vx * c - vy * sn) / (1 - n * omega_s[2])
        w_c = np.array([s_dot * (c * omega_s[0] + sn * omega_s[1]), s_dot * (-sn * omega_s[0] + c * omega_s[1]), r])
        base[i, 0:9] = Rc.T.ravel()
        base[i, 9:12] = oc
        base[i, 12:14] = n, xi
        base[i, 14:17] = vx, vy, 0.0
        base[i, 17:20] = w_c
        base[i, 20:24] = pts[i, [idx[c] for c in ("omega_fl", "omega_fr", "omega_rl", "omega_rr")]]
        yaw_target[i] = yaw + xi
    u_pts = np.vstack([dt_traj.u[0], dt_traj.u[ks[1:]]])  # node 0 takes interval 0's control
    p = np.asarray(aba_model.param_values, float)

    state = _state_function(aba_model)
    solver, residual = _balance_solver(aba_model, state)
    plausible = _plausible(aba_model, car)
    ref0 = np.asarray(aba_model.reference(frame_vector(frames.s[0], frames.origin[0], frames.rotation[0]))).ravel()
    R0 = frames.rotation[0]
    R_rel0 = R0.T @ euler_zyx_to_rotation(ref0[3:6])
    y_start = np.r_[(R0.T @ (ref0[0:3] - frames.origin[0]))[2], -np.arcsin(np.clip(R_rel0[2, 0], -1, 1)),
                    np.arctan2(R_rel0[2, 1], R_rel0[2, 2]), ref0[I_Z:I_Z + 4]]
    data = base.copy()
    Y = np.tile(y_start, (n_pts, 1))
    for sweep in range(2):
        par = np.hstack([data, u_pts, roads, np.tile(p, (n_pts, 1))])
        Y = _balance_points(solver, residual, Y, par, y_start, plausible)
        if sweep == 0:  # rates of the equilibrium, then solve again with them
            rates = np.gradient(Y, ts, axis=0) if n_pts > 2 else np.zeros_like(Y)
            data[:, 24:28] = rates[:, 3:7]
            data[:, 16] = rates[:, 0]  # normal speed of the chassis over the road
            data[:, 17] = base[:, 17] + rates[:, 2]  # roll and pitch rates (small angles)
            data[:, 18] = base[:, 18] + rates[:, 1]
            data[:, 20:24] = base[:, 20:24] * _radius_ratio(aba_model, state, Y, data, u_pts, roads, p, car)
    X = np.asarray(state.map(n_pts)(Y.T, data.T)).T
    X[:, 3] += 2 * np.pi * np.round((yaw_target - X[:, 3]) / (2 * np.pi))  # unwrap the yaw
    x_nodes = np.vstack([X[0], X[d::d]])
    xc = X[1:].reshape(N, d, -1)
    xc[:, -1] = x_nodes[1:]
    m = N + 1
    return Trajectory(x=x_nodes, xc=xc, zc=np.zeros((N, d, 0)), zn=np.zeros((m, 0)), u=dt_traj.u.copy(),
                      h=dt_traj.h.copy())
