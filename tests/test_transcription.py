"""Collocation transcription (mltp.ocp.transcription, derivatives): exact block-assembled derivatives,
re-simulation of the optimal controls, mesh convergence, and agreement across schemes and road modes."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import ROOT
from mltp.config import load_track
from mltp.ocp.collocation import collocation
from mltp.ocp.compiled import PORTABLE_FLAGS, compile_flags, compiler
from mltp.ocp.derivatives import constraint_jacobian, lagrangian_hessian
from mltp.ocp.settings import MeshSettings, ObjectiveSettings, StartSettings
from mltp.ocp.transcription import road_vectors, transcribe
from mltp.ocp.warmstart import cold_trajectory
from mltp.vehicle import double_track


def _small_problem(car, track: str, scheme: str, N: int = 30, threads: int = 1):
    ribbon = load_track(ROOT / "tracks" / f"{track}.yaml")
    frames = ribbon.frames(np.linspace(0.0, ribbon.length if track == "skidpad" else 150.0, N + 1))
    model = double_track.build(car)
    mesh = MeshSettings(nodes=N, scheme=scheme)
    tr = transcribe(model, frames, mesh, StartSettings(speed=12.0), ObjectiveSettings(0.1, 0.2), car.half_width,
                    ribbon.length / N / 12.0, threads)
    w0 = tr.pack(cold_trajectory(model, car, frames, collocation(scheme, 3), 12.0))
    return tr, w0


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["radau", "legendre"])
@pytest.mark.parametrize("track", ["short", "skidpad"])  # open (with a slope and banking) and closed
def test_block_derivatives_equal_casadi_ad(car, scheme, track):
    tr, w0 = _small_problem(car, track, scheme)
    rng = np.random.default_rng(1)
    w = w0 + 0.05 * rng.standard_normal(w0.size)  # a random point near the guess (vx stays > 0)
    p = tr.model.param_values * (1 + 0.1 * rng.standard_normal(len(tr.model.param_values)))
    lam_f = 0.7
    lam_g = rng.standard_normal(tr.n_constraints)
    x, g, f = tr.nlp["x"], tr.nlp["g"], tr.nlp["f"]
    lf, lg = ca.MX.sym("lf"), ca.MX.sym("lg", tr.n_constraints)
    ad_jac = ca.Function("J", [x, tr.nlp["p"]], [ca.jacobian(g, x)])(w, p)
    ad_hess = ca.Function("H", [x, tr.nlp["p"], lf, lg],
                          [ca.triu(ca.hessian(lf * f + ca.dot(lg, g), x)[0])])(w, p, lam_f, lam_g)
    g_blk, jac_blk = constraint_jacobian(tr)(w, p)
    hess_blk = lagrangian_hessian(tr)(w, p, lam_f, lam_g)
    assert np.abs(np.asarray(ad_jac).ravel()).max() > 1.0  # non-trivial
    for blk, ad in ((jac_blk, ad_jac), (hess_blk, ad_hess)):
        a, b = blk.sparse().toarray(), ad.sparse().toarray()
        scale = np.abs(b).max()
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(np.asarray(g_blk).ravel(),
                               np.asarray(ca.Function("g", [x, tr.nlp["p"]], [g])(w, p)).ravel(), atol=1e-12)


@pytest.mark.slow
@pytest.mark.skipif(compiler() is None, reason="no C compiler")
def test_compiled_threaded_derivatives_equal_the_virtual_machine(car, tmp_path, monkeypatch):
    """The solver's default: residual blocks and their derivatives compiled (host-tuned flags, cached)
    and mapped on 2 threads give the SX virtual machine's numbers (g: those of tr.nlp["g"], built
    from the interval functions); a second build reuses the cached libraries."""
    monkeypatch.setenv("MLTP_CACHE", str(tmp_path))
    tr, w0 = _small_problem(car, "short", "radau")
    rng = np.random.default_rng(2)
    w = w0 + 0.05 * rng.standard_normal(w0.size)
    p = tr.model.param_values
    lam_g = rng.standard_normal(tr.n_constraints)
    g = ca.Function("g", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["g"]])
    reference = (g(w, p), constraint_jacobian(tr)(w, p)[1], lagrangian_hessian(tr)(w, p, 0.7, lam_g))
    compiled = (*constraint_jacobian(tr, threads=2, compiled=True)(w, p),
                lagrangian_hessian(tr, threads=2, compiled=True)(w, p, 0.7, lam_g))
    libraries = sorted(tmp_path.glob("*.so"))
    assert len(libraries) == 3 * len(tr.blocks)  # the residuals, a Jacobian and a Hessian per block type
    assert np.abs(np.asarray(reference[0])).max() > 1e-3  # non-trivial at this point
    for a, b in zip(compiled, reference):
        a, b = a.sparse().toarray(), b.sparse().toarray()
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
    stamps = [lib.stat().st_mtime_ns for lib in libraries]
    constraint_jacobian(tr, compiled=True)
    assert sorted(tmp_path.glob("*.so")) == libraries
    assert [lib.stat().st_mtime_ns for lib in libraries] == stamps


def test_residuals_mapped_on_threads_equal_the_serial_map(car):
    """`transcribe(..., threads=2)` (the pipeline passes the solver's threads) gives the serial residuals."""
    tr, w0 = _small_problem(car, "short", "radau")
    threaded, _ = _small_problem(car, "short", "radau", threads=2)
    p = tr.model.param_values
    values = [np.asarray(ca.Function("g", [t.nlp["x"], t.nlp["p"]], [t.nlp["g"]])(w0, p)).ravel()
              for t in (tr, threaded)]
    assert np.abs(values[0]).max() > 1e-3  # non-trivial at the cold guess
    np.testing.assert_array_equal(values[1], values[0])


def test_a_compiler_that_cannot_probe_the_host_gets_portable_flags():
    """`-march=native` only where the compiler resolves it for this host (`false` fails any probe)."""
    assert compile_flags("false") == (PORTABLE_FLAGS, "")


def _dae_rhs(model):
    """x -> xdot of the DAE with z eliminated by Newton's method (casadi rootfinder), and its Jacobian."""
    x, u = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu)
    z = ca.SX.sym("z", model.nz)
    road, p = ca.SX.sym("road", model.dynamics.size1_in(3)), ca.SX.sym("p", model.dynamics.size1_in(4))
    xdot, alg = model.dynamics(x, z, u, road, p)
    scale = ca.DM(model.alg_scale)
    g = ca.Function("g", [z, ca.vertcat(x, u, road, p)], [alg / scale])
    solver = ca.rootfinder("z_of_x", "newton", g, {"abstol": 1e-12, "max_iter": 50})
    xs, us, rs, ps, z0 = (ca.MX.sym(n, s.shape[0]) for n, s in (("x", x), ("u", u), ("r", road), ("p", p), ("z0", z)))
    zx = solver(z0, ca.vertcat(xs, us, rs, ps))
    f = model.dynamics(xs, zx, us, rs, ps)[0]
    return ca.Function("f", [xs, z0, us, rs, ps], [f, zx]), ca.Function("J", [xs, z0, us, rs, ps], [ca.jacobian(f, xs)])


def _resimulate(sol, *, restart_each_interval: bool, first: int = 0, last: int | None = None):
    """Integrate the DAE with the optimal piecewise-constant controls u_k on [t_k, t_k+1], the road data
    linear in time across each interval (exactly what the 'interpolated' transcription uses), from the
    collocation state at node `first` (or at every node), with scipy's Radau (rtol 1e-10) and z eliminated
    by Newton at every right-hand-side call. Returns the states at nodes first..last."""
    tr, traj, model = sol.tr, sol.traj, sol.tr.model
    last = tr.N if last is None else last
    road = road_vectors(tr.frames)
    f, jac = _dae_rhs(model)
    p = model.param_values
    x = traj.x[first].copy()
    x_out = [x]
    z = {"z": traj.zn[first]}
    for k in range(first, last):
        if restart_each_interval:
            x = traj.x[k].copy()
        h, u = traj.h[k], traj.u[k]

        def args(t, y):
            tau = t / h
            return y, z["z"], u, road[k] + tau * (road[k + 1] - road[k]), p

        def rhs(t, y):
            xdot, zz = f(*args(t, y))
            z["z"] = np.asarray(zz).ravel()
            return np.asarray(xdot).ravel()

        res = solve_ivp(rhs, (0.0, h), x, method="Radau", jac=lambda t, y: np.asarray(jac(*args(t, y))),
                        rtol=1e-10, atol=1e-10 * model.state_scale)
        assert res.success, res.message
        x = res.y[:, -1]
        x_out.append(x)
    return np.array(x_out)


@pytest.mark.slow
def test_resimulated_controls_match_collocation_states(sector_solver):
    """Re-integrate the optimal controls on tracks/short.yaml (Radau IIA, degree 3) and compare at the nodes.

    Expected accuracy: Radau IIA with 3 stages has order 2d - 1 = 5 at the nodes for smooth index-1 DAEs
    (local error O(h^6)); inside each interval the control is constant and the road data linear in
    time, so the DAE is smooth there. The stiff wheel-spin modes (time constant I v / (R^2 K) ~ 1-3 ms,
    << h ~ 50-100 ms) reduce this to the stage order for those components, O(h^4) locally.
    Interval 0 is excluded from the local check: the start is pinned to rolling wheels (omega = v/R) and
    the driven wheels spin up within milliseconds, a boundary layer no polynomial of degree 3 over
    h_0 resolves (its defect, ~1e-2, is the layer itself, not a convergence failure).
    Checks, errors in the units of the state scales:
    (1) local defects (each interval restarted at the collocation node): max < 5e-3 at N = 80, rms shrinks by
        >= 4 from N = 80 to 160 (measured 5.7), and the slow geometric states n, xi by >= 16 (measured ~30);
    (2) one open-loop re-simulation from node 1 along the first 100 m (straight and climb): max < 2e-3.
        Further on the car corners at the grip limit, where the open-loop yaw and lateral dynamics are
        unstable and any defect grows exponentially (measured ~1 m in n at the end), so no global bound there.
    """
    local = {}
    for N in (80, 160):
        sol = sector_solver(N)
        assert sol.status == "converged"
        x_sim = _resimulate(sol, restart_each_interval=True)
        local[N] = np.abs((x_sim - sol.traj.x) / sol.tr.model.state_scale)[2:]  # nodes 2.. (intervals 1..)
    assert local[80].max() < 5e-3
    rms = {N: np.sqrt(np.mean(e**2)) for N, e in local.items()}
    assert rms[80] / rms[160] >= 4.0, rms
    names = sector_solver.model.state_names
    for name in ("n", "xi"):
        i = names.index(name)
        assert local[80][:, i].max() / local[160][:, i].max() >= 16.0, (name, local[80][:, i].max(), local[160][:, i].max())
    sol = sector_solver(160)
    last = int(np.searchsorted(sol.tr.frames.s, 100.0))
    x_sim = _resimulate(sol, restart_each_interval=False, first=1, last=last)
    err = np.abs((x_sim - sol.traj.x[1:last + 1]) / sol.tr.model.state_scale)
    assert err.max() < 2e-3, err.max(axis=0)


def test_open_start_is_rolling_straight_ahead(car):
    """Open sector: node 0 holds the model's start state (vx = v0, vy = r = 0, wheels rolling), and the
    collocation states of interval 0 are NOT frozen to it (regression: they inherited node 0's bounds, which
    froze vx over the first interval and made the optimiser start sideways at 90 m/s or with wheels spinning
    30x too fast)."""
    tr, _ = _small_problem(car, "short", "radau")
    m = tr.model
    x0 = slice(tr.slices["x"].start, tr.slices["x"].start + m.nx)
    lo = tr.lbw[x0] * m.state_scale + tr.x_ref[0]
    hi = tr.ubw[x0] * m.state_scale + tr.x_ref[0]
    v0 = 12.0
    expected = {"vx": v0, "vy": 0.0, "r": 0.0, **{f"omega_{c}": v0 / car.wheel_radius for c in ("fl", "fr", "rl", "rr")}}
    for name, value in expected.items():
        i = m.state_names.index(name)
        assert lo[i] == pytest.approx(value) and hi[i] == pytest.approx(value), name
    xc = tr.slices["xc"]
    assert np.all(np.isneginf(tr.lbw[xc][m.state_names.index("vy")::m.nx]))
    vx_lb = tr.lbw[xc][m.state_names.index("vx")::m.nx] * m.state_scale[m.state_names.index("vx")]
    assert np.all(vx_lb < v0 - 1.0)  # model bound (1 m/s), not the start speed


@pytest.mark.slow
def test_mesh_refinement_converges(sector_solver):
    """Sector time on N = 40, 80, 160 uniform intervals converges, differences shrinking by >= 2 per halving.

    Expected rate: the collocation itself is order 5, but the time error is dominated by
    (i) piecewise-constant controls: O(h) control error, O(h^2) in the (stationary) optimal time;
    (ii) the road data linear across an interval: O(h^2); and (iii) path constraints (power limit, Fz >= 0)
    imposed at the nodes only: within an interval the torque is constant while the wheel speed grows, so the
    power exceeds P by O(h) on accelerating stretches: O(h). Measured on this sector: 9.0785, 9.1256, 9.1382 s,
    ratio 3.8 (between 2 and 4); on a power-limited straight alone the ratio is exactly 2 (first order).
    """
    times = [sector_solver(N).time for N in (40, 80, 160)]
    assert all(sector_solver(N).status == "converged" for N in (40, 80, 160))
    d1, d2 = times[1] - times[0], times[2] - times[1]
    assert d1 > 0 and d2 > 0, times  # monotone: coarse meshes are faster (they under-resolve the limits)
    assert d1 / d2 >= 2.0, times
    assert abs(d2) / times[2] < 2e-3


@pytest.mark.slow
def test_schemes_and_road_modes_agree_on_a_fine_mesh(sector_solver):
    """N = 160: Radau vs Legendre (both degree 3) and interpolated vs interval-frame road data.

    Both schemes converge to the same continuous problem; their difference must be far below the
    remaining mesh error (~ d(80->160) / 3 = 4e-3 s): measured 3e-4 s, bound 1e-4 relative. The
    interval-frame road data is a first-order approximation of the ribbon (O(h) where the road bends), so
    the two road modes differ by the order of the mesh error: measured 3.4e-3 s, bound 1e-3 relative, and below
    the N = 80 -> 160 change.
    """
    ref = sector_solver(160)
    leg = sector_solver(160, "legendre")
    frm = sector_solver(160, "radau", "interval_frame")
    for sol in (ref, leg, frm):
        assert sol.status == "converged"
    assert abs(leg.time - ref.time) / ref.time < 1e-4
    assert abs(frm.time - ref.time) / ref.time < 1e-3
    assert abs(frm.time - ref.time) < abs(ref.time - sector_solver(80).time)
    # the trajectories agree too, node by node (same mesh): speed within 0.5 % of the scale
    assert np.abs(leg.traj.x[:, 3] - ref.traj.x[:, 3]).max() < 0.005 * 20.0


def test_cached_libraries_are_verified_before_they_are_loaded(tmp_path, monkeypatch):
    """A cached library that differs from the digest recorded at its build (or has none) is built
    again, not loaded."""
    import casadi as ca

    from mltp.ocp import compiled

    if compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("MLTP_CACHE", str(tmp_path))
    x = ca.SX.sym("x")
    fn = ca.Function("square_of", [x], [x * x])
    assert float(compiled.compile_function(fn)(3.0)) == 9.0
    (library,) = tmp_path.glob("square_of_*.so")
    assert compiled.verified(library)
    built = library.stat().st_mtime_ns
    library.write_bytes(library.read_bytes() + b"\0")  # changed after it was built
    assert not compiled.verified(library)
    assert float(compiled.compile_function(fn)(4.0)) == 16.0
    assert compiled.verified(library) and library.stat().st_mtime_ns != built
    library.with_name(library.name + ".sha256").unlink()
    assert not compiled.verified(library)
