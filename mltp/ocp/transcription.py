"""Direct collocation on the track-frame mesh (paper sec. 4.1, eqs. 26-30; DESIGN.md sec. 4).

Decision variables, all scaled (x = x_ref + x_scale * x_scaled, see `VehicleModel`):
- node states x_k, k = 0..N; collocation states x_{k,j} (for Radau the last collocation point is the
  next node, so only d-1 per interval are separate variables);
- algebraic variables z at every collocation point and every node;
- one control u_k = (T, delta) per interval, and the interval durations h_k (free, positive).

Constraints: the collocation equations p_k'(tau_j) = h_k f(x_{k,j}, u_k) (eq. 29) with the road data
of the interval's frame or interpolated across it; continuity (Legendre only); the DAE residual at
every collocation point and node; at each node the chassis CoM in the yz-plane of {S_k} (ds = 0)
and within the track width minus the car's half-width; the model's path constraints at nodes;
start speed (open sector) or periodic states (closed lap).
Cost (eq. 30 with the lap time as the text says): sum h_k + rate penalties on the controls.

The per-interval and per-node equations are SX Functions mapped over the mesh, so the NLP graph
(MX) stays small and quick to build whatever the mesh size.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from mltp.ocp.collocation import Collocation, collocation
from mltp.ocp.settings import MeshSettings, ObjectiveSettings, StartSettings
from mltp.track.frames import TrackFrames
from mltp.track.surface import PATCH_SIZE, patch_reach, surface_patches, tangent_patches
from mltp.vehicle.model import ROAD_SIZE, VehicleModel, frame_vector


@dataclass
class Trajectory:
    """Physical values of every decision variable (the unscaled NLP vector)."""

    x: np.ndarray  # (N+1, nx) node states
    xc: np.ndarray  # (N, d, nx) collocation states (for Radau, xc[k, -1] = x[k+1])
    zc: np.ndarray  # (N, d, nz)
    zn: np.ndarray  # (N+1, nz)
    u: np.ndarray  # (N, nu)
    h: np.ndarray  # (N,)


def frame_matrix(frames: TrackFrames) -> np.ndarray:
    """(N+1, 13) node frames packed as `frame` vectors."""
    return np.array([frame_vector(frames.s[k], frames.origin[k], frames.rotation[k])
                     for k in range(frames.n_intervals + 1)])


ROAD_MODES = ("surface", "interpolated", "interval_frame")


def _patches(frames: TrackFrames, s, origin, rotation, omega_z, width_left, width_right, mode: str,
             reach: float) -> np.ndarray:
    """The road patches at points of the mesh: the ribbon surface ("surface", for a model that
    contacts the road where its wheels are, reach > 0) or the points' road-frame planes."""
    if mode == "surface" and reach > 0.0 and frames.surface is not None:
        return surface_patches(frames.surface, s, patch_reach(reach, omega_z, width_left, width_right))
    return tangent_patches(origin, rotation)


def road_vectors(frames: TrackFrames, mode: str = "surface", reach: float = 0.0, g: float = 9.81) -> np.ndarray:
    """(N+1, ROAD_SIZE) road data (omega, gravity in {S}, the frame, the road patch) at the nodes;
    `reach`: the model's `contact_reach`."""
    patches = _patches(frames, frames.s, frames.origin, frames.rotation, frames.omega[:, 2],
                       frames.width_left, frames.width_right, mode, reach)
    return np.hstack([frames.omega, frames.gravity_in_frame(g), frame_matrix(frames), patches])


def collocation_roads(frames: TrackFrames, col: Collocation, mode: str, reach: float = 0.0,
                      taus: np.ndarray | None = None, interval: int | None = None) -> np.ndarray:
    """(ROAD_SIZE, N*d) road data at the collocation points (or at `taus`) of every interval (or of
    `interval` alone): the interval's frame ("interval_frame", the paper) or the frames interpolated
    in tau, with the ribbon's patch at the interpolated arc length ("surface") or the plane of that
    point's frame."""
    if mode not in ROAD_MODES:
        raise ValueError(f"unknown road mode {mode!r}: expected one of {', '.join(ROAD_MODES)}")
    taus = col.tau[1:] if taus is None else np.atleast_1d(np.asarray(taus, float))
    ks = np.arange(frames.n_intervals) if interval is None else np.array([interval])
    w = np.zeros(len(taus)) if mode == "interval_frame" else taus

    def at_points(values: np.ndarray) -> np.ndarray:
        values = values.reshape(frames.n_intervals + 1, -1)
        pts = values[ks, None, :] * (1 - w)[None, :, None] + values[ks + 1, None, :] * w[None, :, None]
        return pts.reshape(len(ks) * len(taus), -1)

    base = at_points(road_vectors(frames, "interval_frame")[:, :ROAD_SIZE - PATCH_SIZE])
    s = at_points(frames.s)[:, 0]
    origin, rotation = base[:, 7:10], base[:, 10:19].reshape(-1, 3, 3).transpose(0, 2, 1)
    patches = _patches(frames, s, origin, rotation, at_points(frames.omega[:, 2])[:, 0],
                       at_points(frames.width_left)[:, 0], at_points(frames.width_right)[:, 0], mode, reach)
    return np.hstack([base, patches]).T


@dataclass
class Transcription:
    model: VehicleModel
    frames: TrackFrames
    colloc: Collocation
    nlp: dict
    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    h_scale: float
    x_ref: np.ndarray  # (N+1, nx)
    slices: dict  # name -> slice into w
    blocks: list  # [(Function, data inputs, variable index matrix, multiplier rows)] of the separable parts
    objective_hessian: tuple  # constant (quadratic cost): (rows, cols, values) of the full Hessian
    linear_jacobian: tuple  # constant Jacobian (rows, cols, values) of the linear constraints
    affine_residuals: ca.MX  # g less the blocks' contributions: affine in w (see `mltp.ocp.derivatives`)
    roads_nodes: np.ndarray  # (ROAD_SIZE, N+1) road data at the nodes

    @property
    def n_variables(self) -> int:
        return len(self.lbw)

    @property
    def n_constraints(self) -> int:
        return len(self.lbg)

    @property
    def N(self) -> int:
        return self.frames.n_intervals

    def _dims(self):
        m, N, d = self.model, self.N, self.colloc.degree
        dc = d - 1 if self.colloc.ends_at_one else d
        return m.nx, m.nz, m.nu, N, d, dc

    def state_variables(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices into w of the node states, (N+1, nx), and of each interval's own collocation
        states, (N, dc, nx): the layout `pack` writes."""
        nx, nz, nu, N, d, dc = self._dims()
        index = np.arange(self.n_variables)
        return index[self.slices["x"]].reshape(N + 1, nx), index[self.slices["xc"]].reshape(N, dc, nx)

    def state_rows(self) -> np.ndarray:
        """Rows of g, (N, d, nx), of each interval's collocation equation per point and state; for a
        scheme that does not end at tau = 1 (Legendre) a last (N, d+1, nx) slice: the continuity rows."""
        nx, nz, nu, N, d, dc = self._dims()
        n_int = self.row_counts()[0]
        offsets = np.arange(d if self.colloc.ends_at_one else d + 1) * (nx + nz)
        return np.arange(N)[:, None, None] * n_int + offsets[None, :, None] + np.arange(nx)[None, None, :]

    def row_counts(self) -> tuple[int, int, int]:
        """Rows of g per interval (each point's collocation and DAE rows, point after point, then for
        Legendre the continuity rows), per node, and a closed lap's periodicity rows (they come last)."""
        nx, nz, nu, N, d, dc = self._dims()
        n_int = d * (nx + nz) + (0 if self.colloc.ends_at_one else nx)
        m = self.model
        n_periodic = int(np.count_nonzero(m.periodic)) + int(m.lateral_periodic) if self.frames.closed else 0
        return n_int, (self.n_constraints - n_int * N - n_periodic) // (N + 1), n_periodic

    def pack(self, traj: Trajectory) -> np.ndarray:
        """Physical trajectory -> scaled NLP vector."""
        nx, nz, nu, N, d, dc = self._dims()
        m = self.model
        xs = (traj.x - self.x_ref) / m.state_scale
        xc = (traj.xc[:, :dc, :] - self.x_ref[:-1, None, :]) / m.state_scale
        parts = [xs.ravel(), xc.ravel(), (traj.zc / m.alg_scale).ravel(), (traj.zn / m.alg_scale).ravel(),
                 (traj.u / m.control_scale).ravel(), traj.h / self.h_scale]
        return np.concatenate(parts)

    def unpack(self, w: np.ndarray) -> Trajectory:
        """Scaled NLP vector -> physical trajectory."""
        nx, nz, nu, N, d, dc = self._dims()
        m, sl = self.model, self.slices
        x = np.asarray(w[sl["x"]]).reshape(N + 1, nx) * m.state_scale + self.x_ref
        xc_own = np.asarray(w[sl["xc"]]).reshape(N, dc, nx) * m.state_scale + self.x_ref[:-1, None, :]
        xc = np.concatenate([xc_own, x[1:, None, :]], axis=1) if self.colloc.ends_at_one else xc_own
        return Trajectory(
            x=x, xc=xc,
            zc=np.asarray(w[sl["zc"]]).reshape(N, d, nz) * m.alg_scale,
            zn=np.asarray(w[sl["zn"]]).reshape(N + 1, nz) * m.alg_scale,
            u=np.asarray(w[sl["u"]]).reshape(N, nu) * m.control_scale,
            h=np.asarray(w[sl["h"]]) * self.h_scale,
        )


def _point_function(model: VehicleModel) -> ca.Function:
    """The nonlinear part of the residuals at one collocation point: (-h f / (S h_ref), alg / alg_scale).

    The collocation residual at point j is (p_k'(tau_j) - h f(x_j, z_j, u, road_j)) / (S h_ref); its
    polynomial part is linear in the states (see `_linear_function`), so all second derivatives of
    an interval live in this small function of (x_j, z_j, u_k, h_k).
    """
    nx, nz, nu = model.nx, model.nz, model.nu
    S = ca.DM(model.state_scale)
    xt, zt, ut, ht = ca.SX.sym("x", nx), ca.SX.sym("z", nz), ca.SX.sym("u", nu), ca.SX.sym("h")
    road, ref = ca.SX.sym("road", ROAD_SIZE), ca.SX.sym("ref", nx)
    p = ca.SX.sym("p", len(model.param_names))
    f, alg = model.dynamics(ref + S * xt, zt * ca.DM(model.alg_scale), ut * ca.DM(model.control_scale), road, p)
    # -(h f) / (S h_ref) with h = h_ref * ht: h_ref cancels, so the function (and its compiled
    # derivatives, cached on disk) is the same for every mesh of a car
    res = ca.vertcat(-ht * f / (S * ca.DM(model.collocation_row_scale)), alg / ca.DM(model.alg_scale))
    return ca.Function("point", [xt, zt, ut, ht, road, ref, p], [res])


def _interval_symbols(model: VehicleModel, col: Collocation):
    nx, d = model.nx, col.degree
    dc = d - 1 if col.ends_at_one else d
    S = ca.DM(model.state_scale)
    xt0, xt1, xtc = ca.SX.sym("x0", nx), ca.SX.sym("x1", nx), ca.SX.sym("xc", nx, dc)
    ref0, ref1 = ca.SX.sym("ref0", nx), ca.SX.sym("ref1", nx)
    pts = [ref0 + S * xt0] + [ref0 + S * xtc[:, j] for j in range(dc)]
    if col.ends_at_one:
        pts.append(ref1 + S * xt1)
    return xt0, xtc, xt1, ref0, ref1, pts


def _linear_function(model: VehicleModel, col: Collocation, h_scale: float) -> ca.Function:
    """The linear part of an interval's residuals: p_k'(tau_j) / (S h_ref), zeros for the algebraic
    rows, and (Legendre only) the continuity x_{k+1} - p_k(1)."""
    nz, d = model.nz, col.degree
    S = ca.DM(model.state_scale)
    rows = S * ca.DM(model.collocation_row_scale) * h_scale
    xt0, xtc, xt1, ref0, ref1, pts = _interval_symbols(model, col)
    res = []
    for j in range(1, d + 1):
        res.append(sum(col.C[r, j] * pts[r] for r in range(d + 1)) / rows)
        res.append(ca.DM.zeros(nz))
    if not col.ends_at_one:
        res.append((ref1 + S * xt1 - sum(col.D[r] * pts[r] for r in range(d + 1))) / S)
    return ca.Function("linear", [xt0, xtc, xt1, ref0, ref1], [ca.vertcat(*res)])


def _interval_function(model: VehicleModel, col: Collocation, point: ca.Function,
                       linear: ca.Function) -> ca.Function:
    """All residuals of interval k: the collocation equations (eq. 29) and DAE residuals at its points
    (`point`, `linear`: the model's `_point_function` and the interval's `_linear_function`)."""
    nx, nz, nu, d = model.nx, model.nz, model.nu, col.degree
    dc = d - 1 if col.ends_at_one else d
    xt0, xtc, xt1 = ca.SX.sym("x0", nx), ca.SX.sym("xc", nx, dc), ca.SX.sym("x1", nx)
    zt, ut, ht = ca.SX.sym("z", nz, d), ca.SX.sym("u", nu), ca.SX.sym("h")
    roads = ca.SX.sym("road", ROAD_SIZE, d)
    ref0, ref1 = ca.SX.sym("ref0", nx), ca.SX.sym("ref1", nx)
    p = ca.SX.sym("p", len(model.param_names))
    res = linear(xt0, xtc, xt1, ref0, ref1)
    parts = []
    for j in range(d):
        last = col.ends_at_one and j == d - 1
        parts.append(point(xt1 if last else xtc[:, j], zt[:, j], ut, ht, roads[:, j], ref1 if last else ref0, p))
    if not col.ends_at_one:
        parts.append(ca.DM.zeros(nx))
    return ca.Function("interval", [xt0, xtc, xt1, zt, ut, ht, roads, ref0, ref1, p], [res + ca.vertcat(*parts)])


def _node_function(model: VehicleModel) -> ca.Function:
    nx, nz, nu = model.nx, model.nz, model.nu
    xt, zt, ut = ca.SX.sym("x", nx), ca.SX.sym("z", nz), ca.SX.sym("u", nu)
    road, frame, ref = ca.SX.sym("road", ROAD_SIZE), ca.SX.sym("frame", 13), ca.SX.sym("ref", nx)
    p = ca.SX.sym("p", len(model.param_names))
    x = ref + ca.DM(model.state_scale) * xt
    z = zt * ca.DM(model.alg_scale)
    u = ut * ca.DM(model.control_scale)
    ds, n = model.track_position(x, frame)
    _, alg = model.dynamics(x, z, u, road, p)
    g = model.path(x, z, u, road, p)
    return ca.Function("node", [xt, zt, ut, road, frame, ref, p],
                       [ca.vertcat(ds, n, alg / ca.DM(model.alg_scale), g)])


def transcribe(model: VehicleModel, frames: TrackFrames, mesh: MeshSettings, start: StartSettings,
               objective: ObjectiveSettings, car_half_width: float, h_scale: float,
               threads: int = 1) -> Transcription:
    """The NLP of the lap on `frames` (paper section 4; DESIGN.md section 4): residuals `g` of every
    interval and node, mapped over the mesh on `threads` threads of casadi's virtual machine."""
    col = collocation(mesh.scheme, mesh.degree)
    nx, nz, nu, N, d = model.nx, model.nz, model.nu, frames.n_intervals, col.degree
    dc = d - 1 if col.ends_at_one else d
    n_par = len(model.param_names)

    sizes = {"x": nx * (N + 1), "xc": nx * N * dc, "zc": nz * N * d, "zn": nz * (N + 1), "u": nu * N, "h": N}
    slices, start_i = {}, 0
    for name, size in sizes.items():
        slices[name] = slice(start_i, start_i + size)
        start_i += size
    w = ca.MX.sym("w", start_i)
    p = ca.MX.sym("p", n_par)
    Xn = ca.reshape(w[slices["x"]], nx, N + 1)
    Xc = ca.reshape(w[slices["xc"]], nx * dc, N)
    Zc = ca.reshape(w[slices["zc"]], nz * d, N)
    Zn = ca.reshape(w[slices["zn"]], nz, N + 1)
    U = ca.reshape(w[slices["u"]], nu, N)
    H = w[slices["h"]].T

    frame_mat = frame_matrix(frames).T
    x_ref = np.array(model.reference.map(N + 1)(frame_mat)).T  # (N+1, nx)
    for i in model.angle_states:  # continuous along the mesh: a lap's heading grows by 2 pi
        x_ref[:, i] = np.unwrap(x_ref[:, i])
    roads_c = collocation_roads(frames, col, mesh.road, model.contact_reach)
    roads_n = road_vectors(frames, mesh.road, model.contact_reach).T

    linear = _linear_function(model, col, h_scale)
    point = _point_function(model)
    F = _interval_function(model, col, point, linear)
    int_data = [ca.DM(roads_c), ca.DM(x_ref[:-1].T), ca.DM(x_ref[1:].T)]
    res_int = map_over_mesh(F, N, threads)(Xn[:, :-1], ca.reshape(Xc, nx, dc * N), Xn[:, 1:],
                                           ca.reshape(Zc, nz, d * N), U, H, *int_data, ca.repmat(p, 1, N))
    G = _node_function(model)
    nd_data = [ca.DM(roads_n), ca.DM(frame_mat), ca.DM(x_ref.T)]
    U_node = ca.horzcat(U, U[:, -1])
    res_node = map_over_mesh(G, N + 1, threads)(Xn, Zn, U_node, *nd_data, ca.repmat(p, 1, N + 1))
    blocks, linear_jac = _block_structure(slices, model, col, point, linear, roads_c, x_ref, G, nd_data, N)
    res_lin = linear.map(N)(Xn[:, :-1], ca.reshape(Xc, nx, dc * N), Xn[:, 1:], *int_data[1:])

    g_parts = [ca.vec(res_int), ca.vec(res_node)]
    affine_parts = [ca.vec(res_lin), ca.MX.zeros(res_node.numel())]
    n_block_rows = res_int.numel() + res_node.numel()
    n_int = res_int.shape[0]
    lbg = [np.zeros(n_int * N)]
    ubg = [np.zeros(n_int * N)]
    lb_node, ub_node = [], []
    for k in range(N + 1):
        n_lo = -frames.width_right[k] + car_half_width
        n_hi = frames.width_left[k] - car_half_width
        if k == 0 and not frames.closed and start.n is not None:
            n_lo = n_hi = start.n
        lb_node.append(np.concatenate([[0.0, n_lo], np.zeros(nz), model.path_lb]))
        ub_node.append(np.concatenate([[0.0, n_hi], np.zeros(nz), model.path_ub]))
    lbg.append(np.concatenate(lb_node))
    ubg.append(np.concatenate(ub_node))

    if frames.closed:
        mask = np.flatnonzero(model.periodic)
        gap = Xn[mask, N] - Xn[mask, 0]  # offsets from the reference: node N's frame is node 0's
        if model.lateral_periodic:  # n_N = n_0 (the along-track offset is 0 at both already)
            S = ca.DM(model.state_scale)
            n_end, n_start = (model.track_position(ca.DM(x_ref[k]) + S * Xn[:, k], frame_mat[:, k])[1]
                              for k in (N, 0))
            gap = ca.vertcat(gap, n_end - n_start)
        g_parts.append(gap)
        affine_parts.append(gap)
        jac = ca.Function("periodic_jac", [w], [ca.jacobian(gap, w)])(np.zeros(start_i)).sparse()
        jac = jac.tocoo()
        linear_jac = tuple(np.concatenate([a, b]) for a, b in zip(linear_jac, (jac.row + n_block_rows, jac.col, jac.data)))
        lbg.append(np.zeros(gap.numel()))
        ubg.append(np.zeros(gap.numel()))

    lap_time = h_scale * ca.sum2(H)
    dU = U[:, 1:] - U[:, :-1]
    if frames.closed:
        dU = ca.horzcat(dU, U[:, 0] - U[:, -1])
    weights = ca.DM([objective.torque_rate_weight, objective.steer_rate_weight])
    cost = lap_time + ca.sum1(weights * ca.sum2(dU**2))

    lbw, ubw = _variable_bounds(model, frames, start, slices, x_ref, dc, d, h_scale, start_i)
    nlp = {"x": w, "p": p, "f": cost, "g": ca.vertcat(*g_parts)}
    q = _rate_penalty_hessian(slices, objective, nu, N, frames.closed)
    return Transcription(model, frames, col, nlp, lbw, ubw, np.concatenate(lbg), np.concatenate(ubg),
                         h_scale, x_ref, slices, blocks, q, linear_jac, ca.vertcat(*affine_parts),
                         roads_n)


def map_over_mesh(fn: ca.Function, n: int, threads: int) -> ca.Function:
    """`fn` evaluated n times, on `threads` threads when more than one."""
    return fn.map(n, "thread", threads) if threads > 1 else fn.map(n)


def _block_structure(slices, model, col, point, linear, roads_c, x_ref, G, nd_data, N):
    """Which NLP variables and constraint rows each nonlinear block touches (for the derivatives),
    and the constant Jacobian of the linear part of the interval residuals."""
    nx, nz, nu, d = model.nx, model.nz, model.nu, col.degree
    dc = d - 1 if col.ends_at_one else d

    def idx(name, shape):
        return np.arange(slices[name].start, slices[name].stop).reshape(shape, order="F")
    ix, ixc = idx("x", (nx, N + 1)), idx("xc", (nx * dc, N))
    izc, izn = idx("zc", (nz * d, N)), idx("zn", (nz, N + 1))
    iu, ih = idx("u", (nu, N)), idx("h", (1, N))
    n_int = d * (nx + nz) + (0 if col.ends_at_one else nx)

    # collocation points, column k*d + j
    k_of, j_of = np.repeat(np.arange(N), d), np.tile(np.arange(d), N)
    last = col.ends_at_one & (j_of == d - 1)
    jj = np.minimum(j_of, dc - 1)
    x_pt = ix[:, k_of + 1].copy()
    if dc > 0:
        own = ~last
        x_pt[:, own] = ixc[jj[own][None, :] * nx + np.arange(nx)[:, None], k_of[own]]
    z_pt = izc[j_of[None, :] * nz + np.arange(nz)[:, None], k_of]
    v_pt = np.vstack([x_pt, z_pt, iu[:, k_of], ih[:, k_of]])
    rows_pt = k_of * n_int + j_of * (nx + nz)
    lam_pt = rows_pt[None, :] + np.arange(nx + nz)[:, None]
    ref_pt = np.where(last[:, None], x_ref[k_of + 1], x_ref[k_of]).T
    pt_data = [ca.DM(roads_c), ca.DM(ref_pt)]

    v_nd = np.vstack([ix, izn, np.hstack([iu, iu[:, -1:]])])
    n_nd = G.size1_out(0)
    lam_nd = n_int * N + np.arange(n_nd * (N + 1)).reshape((n_nd, N + 1), order="F")

    lin_in = [ca.SX.sym(linear.name_in(i), linear.sparsity_in(i)) for i in range(3)]
    v = ca.vertcat(*[ca.vec(s) for s in lin_in])
    jac = ca.Function("jl", [v], [ca.jacobian(linear(*lin_in, np.zeros(nx), np.zeros(nx)), v)])(0).sparse().tocoo()
    v_lin = np.vstack([ix[:, :-1], ixc, ix[:, 1:]])
    lin_rows = (jac.row[:, None] + n_int * np.arange(N)[None, :]).ravel()
    lin_cols = v_lin[jac.col, :].ravel()
    lin_vals = np.repeat(jac.data, N)
    blocks = [(point, pt_data, v_pt, lam_pt), (G, nd_data, v_nd, lam_nd)]
    return blocks, (lin_rows, lin_cols, lin_vals)


def _rate_penalty_hessian(slices, objective, nu, N, closed):
    """Constant Hessian of the control-rate penalty, as (rows, cols, values)."""
    weights = [objective.torque_rate_weight, objective.steer_rate_weight]
    rows, cols, vals = [], [], []
    pairs = [(k, k + 1) for k in range(N - 1)] + ([(N - 1, 0)] if closed else [])
    for c in range(nu):
        for a, b in pairs:
            ia, ib = slices["u"].start + a * nu + c, slices["u"].start + b * nu + c
            w2 = 2 * weights[c]
            rows += [ia, ib, ia, ib]
            cols += [ia, ib, ib, ia]
            vals += [w2, w2, -w2, -w2]
    return np.array(rows, dtype=int), np.array(cols, dtype=int), np.array(vals)


def _variable_bounds(model, frames, start, slices, x_ref, dc, d, h_scale, size):
    N = frames.n_intervals
    lbw, ubw = np.full(size, -np.inf), np.full(size, np.inf)
    S = model.state_scale
    lx = (model.state_lb - x_ref) / S  # (N+1, nx)
    ux = (model.state_ub - x_ref) / S
    # collocation states of interval k: the model's bounds in the offset of node k (taken before the start
    # pin below, which holds at node 0 only: copying it would freeze those states across interval 0)
    lbw[slices["xc"]] = np.repeat(lx[:-1], dc, axis=0).ravel()
    ubw[slices["xc"]] = np.repeat(ux[:-1], dc, axis=0).ravel()
    if not frames.closed:  # open sector: straight-line running at the start speed
        for i, value in model.start_state(start.speed, x_ref[0]).items():
            lx[0, i] = ux[0, i] = (value - x_ref[0, i]) / S[i]
    lbw[slices["x"]], ubw[slices["x"]] = lx.ravel(), ux.ravel()
    lbw[slices["u"]] = np.tile(model.control_lb / model.control_scale, N)
    ubw[slices["u"]] = np.tile(model.control_ub / model.control_scale, N)
    lbw[slices["h"]] = 1e-4 / h_scale
    ubw[slices["h"]] = 10.0 / h_scale
    return lbw, ubw
