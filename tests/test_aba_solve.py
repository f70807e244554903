"""The multibody (ABA) model end to end: `mltp solve --model aba` on the shipped demo sector, the
result contract for both models, the warm start from an earlier /aba solution, and a re-simulation of
the optimal controls with an independent stiff integrator (the collocation must converge to the ODE)."""
from __future__ import annotations

import subprocess
import sys

import casadi as ca
import h5py
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mltp.config import load_run
from mltp.ocp.collocation import collocation
from mltp.ocp.transcription import collocation_roads
from mltp.vehicle.model import ROAD_SIZE
from mltp.pipeline import build_multibody, setup_vector
from mltp.strategy.continuation import mesh_frames
from mltp.results.h5io import read_trajectory
from mltp.vehicle import double_track
from test_cli import DEMO, SHARED, invoke



@pytest.fixture(scope="module")
def aba_results(tmp_path_factory):
    """The demo solved with --model aba at N = 40 and N = 80 on its own node placement (denser in the
    corner), through the command line. (On a uniform 40-interval mesh, which does not resolve the
    banked corner for the multibody, its solve can end in a slower local optimum.)"""
    folder = tmp_path_factory.mktemp("aba")
    out = {}
    for N in (40, 80):
        out[N] = folder / f"short_aba_{N}.h5"
        result = invoke("solve", DEMO, "--model", "aba", "--nodes", N, "--out", out[N], "--quiet")
        assert result.exit_code == 0, result.output
    return out


@pytest.mark.slow
def test_solve_aba_writes_both_models_to_the_contract(aba_results):
    out = aba_results[40]
    checker = SHARED / "tools" / "check_h5_contract.py"
    if checker.is_file():
        proc = subprocess.run([sys.executable, str(checker), str(out), "dt", "aba"], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    with h5py.File(out) as f:
        dt, aba = f["dt"], f["aba"]
        assert dt.attrs["status"] == "converged" and aba.attrs["status"] == "converged"
        assert aba.attrs["nodes"] == dt.attrs["nodes"] == 41
        assert aba.attrs["warm_started_from"] == "dt"
        assert aba["states"].shape == (41, 24)

        assert abs(aba["vx"][0] - 15.0) < 1e-9  # the configured start speed
        assert aba["tyres/Fz"][()].min() >= 0.0  # the penalty force stays >= 0 at the nodes
    # over the sector the tyres carry what the double-track's carry: the time average of the total
    # vertical load is the weight and downforce plus m times the road-normal acceleration (crest, dip,
    # banking), which the two solutions share up to their speed profiles. Averaged with the collocation
    # quadrature (the points where the dynamics hold): the node values alone are biased while h is
    # longer than the wheel-hop period.
    run = _run(40)
    dt_mean, aba_mean = (_mean_total_load(out, run, m) for m in ("dt", "aba"))
    assert aba_mean == pytest.approx(dt_mean, rel=0.05)


@pytest.mark.slow
def test_plots_of_the_multibody_channels(aba_results, tmp_path):
    """`mltp plot` of a multibody result draws its suspension travel, camber and tyre deflection,
    for the multibody run only (the double-track has no such channels)."""
    from mltp.results.plots import MULTIBODY_FIGURES, result_figures

    figures = result_figures([aba_results[40]])
    for name in MULTIBODY_FIGURES:
        labels = {t.get_text() for ax in figures[name].axes if ax.get_legend() for t in ax.get_legend().get_texts()}
        assert labels and all("multibody" in text for text in labels), (name, labels)
    result = invoke("plot", aba_results[40], "-o", tmp_path)
    assert result.exit_code == 0, result.output
    assert all((tmp_path / f"{name}.png").is_file() for name in MULTIBODY_FIGURES)


@pytest.mark.slow
def test_multibody_sector_time_is_close_to_the_double_track_on_a_resolved_mesh(aba_results):
    """The same car on the same sector: the multibody adds suspension and load-transfer dynamics,
    which the paper found worth 2.2 % on its sector; more than 1 % apart on a mesh that resolves the
    multibody's vertical dynamics would be a modelling error (the demo's own mesh placement, denser
    in the corner, N = 80; docs/validation.md has today's figures and those on the frame planes,
    which do work on the car). Coarser meshes are not resolved: with both inside wheels at the load
    floor in the banked corner this check fails there."""
    with h5py.File(aba_results[80]) as f:
        assert f["aba"].attrs["status"] == "converged"
        assert abs(f["aba"].attrs["lap_time_s"] / f["dt"].attrs["lap_time_s"] - 1.0) < 0.01


def _run(N: int):
    return load_run(DEMO, [f"mesh.nodes={N}", "mesh.spacing_m=null"])


def _mean_total_load(path, run, name: str) -> float:
    """Time average of the four tyres' F_z over the sector by the collocation quadrature
    (weights b_j = integral of the Lagrange basis of point j over [0, 1])."""
    frames = mesh_frames(run)
    traj, _, col = read_trajectory(path, name)
    model = build_multibody(run) if name == "aba" else double_track.build(run.car)
    N, d = frames.n_intervals, col.degree
    tau = col.tau[1:]
    b = np.array([np.polyval(np.polyint(np.polyfit(tau, np.eye(d)[j], d - 1)), 1.0) for j in range(d)])
    roads = collocation_roads(frames, col, run.settings.mesh.road, model.contact_reach)
    p = setup_vector(run.car)
    out = model.outputs.map(N * d)(traj.xc.reshape(N * d, -1).T, traj.zc.reshape(N * d, -1).T,
                                   np.repeat(traj.u, d, axis=0).T, roads, np.tile(p[:, None], (1, N * d)))
    fz = np.asarray(out[4]).sum(axis=0).reshape(N, d)
    return float((traj.h[:, None] * b[None, :] * fz).sum() / traj.h.sum())


@pytest.mark.slow
def test_warm_start_from_an_earlier_multibody_solution(aba_results, tmp_path):
    """Same mesh, brake balance moved: the /aba solution of the file starts the multibody, in far
    fewer iterations than the mapped double-track needs."""
    out = tmp_path / "warm.h5"
    result = invoke("solve", DEMO, "--model", "aba", "--nodes", 80, "--out", out, "--quiet",
                    "--warm-start", aba_results[80], "--set", "car.brakes.balance=0.62")
    assert result.exit_code == 0, result.output
    with h5py.File(out) as f:
        aba = f["aba"]
        assert aba.attrs["status"] == "converged"
        assert aba.attrs["warm_started_from"] == f"{aba_results[80]}:/aba"
        assert aba.attrs["iterations"] <= 15


def _local_defects(path, N: int) -> np.ndarray:
    """Each interval re-integrated from its collocation node with the optimal control (constant) and the
    road data of the transcription at the interval's time (`collocation_roads`), scipy's Radau at rtol 1e-9:
    (end state - next node) / state scale, of the intervals that start beyond the first 1/40 of the
    sector: that stretch holds the pinned start's wheel spin-up layer (see test_transcription), and
    every N then compares the same road."""
    run = _run(N)
    frames = mesh_frames(run)
    traj, s, _ = read_trajectory(path, "aba")
    np.testing.assert_allclose(s, frames.s, atol=1e-9)
    model, p = build_multibody(run), setup_vector(run.car)
    x, u, r = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu), ca.SX.sym("r", ROAD_SIZE)
    xdot = model.dynamics(x, ca.SX(0, 1), u, r, p)[0]
    f = ca.Function("f", [x, u, r], [xdot])
    jac = ca.Function("J", [x, u, r], [ca.jacobian(xdot, x)])
    col = collocation("radau", 3)
    defects = []
    first = int(np.searchsorted(frames.s, frames.length / 40.0 - 1e-9))
    for k in range(first, N):
        h, uk = traj.h[k], traj.u[k]

        def rd(t, k=k, h=h):
            return collocation_roads(frames, col, run.settings.mesh.road, model.contact_reach, taus=t / h,
                                     interval=k)[:, 0]

        res = solve_ivp(lambda t, y: np.asarray(f(y, uk, rd(t))).ravel(), (0.0, h), traj.x[k], method="Radau",
                        jac=lambda t, y: np.asarray(jac(y, uk, rd(t))), rtol=1e-9, atol=1e-9 * model.state_scale)
        assert res.success, res.message
        defects.append((res.y[:, -1] - traj.x[k + 1]) / model.state_scale)
    return np.abs(np.array(defects))


@pytest.mark.slow
def test_projected_start_reaches_the_same_optimum(tmp_path):
    """`solver.project_multibody_start`: the mapped start's vertical states re-solved on their
    collocation equations (`mltp.ocp.projection`) before the multibody solve, at N = 80 on the demo
    with its curvature placement. The result records the projection, and the solve ends where the
    default start's does (measured: 26 IPOPT iterations against 33, 8.8129416 s both). On the uniform
    N = 80 mesh (3.6 m, which does not resolve the vertical dynamics) the two starts reached
    different local optima with the 25 N m torque split, 9.2009 against 9.1900 s (at 5 N m they had
    agreed, 9.1886997 s), and at N = 100 8.88485 against 8.88427 s."""
    out = {}
    for flag in ("false", "true"):
        out[flag] = tmp_path / f"projected_{flag}.h5"
        result = invoke("solve", DEMO, "--model", "aba", "--nodes", 80, "--out", out[flag], "--quiet",
                        "--set", f"solver.project_multibody_start={flag}")
        assert result.exit_code == 0, result.output
    with h5py.File(out["true"]) as f, h5py.File(out["false"]) as g:
        projected, default = f["aba"].attrs, g["aba"].attrs
        assert projected["status"] == default["status"] == "converged"
        assert projected["start_residual"] > 1.0 > 1e-8 > projected["start_residual_projected"]
        assert projected["start_projection_iterations"] > 0
        assert "start_residual" not in default  # off by default
        assert projected["lap_time_s"] == pytest.approx(default["lap_time_s"], rel=1e-6)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the N = 40 multibody optimum is not the N = 80 one (its corner-entry roll "
                   "transient is under-resolved) and moves with the last bits of the expression graph, so the two "
                   "defects do not compare one solution at two steps (issue 28, robust multibody solves; "
                   "docs/performance.md 2026-12-24)")
def test_resimulated_controls_converge_to_the_collocation_states(aba_results):
    """Halving h must shrink the local defects: Radau IIA (3 stages) has order 5 at the nodes for smooth
    ODEs, but h (~0.1 s at N = 40) is longer than the wheel-hop and wheel-spin time constants (7 ms,
    1-3 ms), so the stiff states converge at the stage order or less. Required: rms of all states
    >= 4x, the chassis' planar pose (x, y, yaw) >= 16x (order 4), and the planar position within
    0.3 m of the ODE at N = 80 (docs/performance.md has the measured ratios)."""
    e40, e80 = (_local_defects(aba_results[N], N) for N in (40, 80))
    rms40, rms80 = np.sqrt(np.mean(e40**2)), np.sqrt(np.mean(e80**2))
    assert rms40 / rms80 >= 4.0, (rms40, rms80)
    for i in (0, 1, 3):  # x_gb, y_gb, yaw_gb
        assert e40[:, i].max() / e80[:, i].max() >= 16.0, (i, e40[:, i].max(), e80[:, i].max())
    assert e80[:, 0:2].max() * 2.0 < 0.3  # state scale of x, y: 2 m


def test_ladder_nodes_halve_while_the_spacing_allows():
    from mltp.strategy.continuation import ladder_nodes

    assert ladder_nodes(2000, 2000.0, 5.0) == [500, 1000, 2000]  # 4 m, 2 m, 1 m
    assert ladder_nodes(800, 2000.0, 5.0) == [400, 800]  # 5 m is within 5 m
    assert ladder_nodes(400, 2000.0, 5.0) == [400]
    assert ladder_nodes(2000, 2000.0, None) == [2000]
    assert ladder_nodes(70, 100.0, 5.0) == [70]  # 35 intervals: below the coarse minimum of 40


def test_the_default_ladder_of_a_1_m_mesh_on_2_km_is_one_2_m_level():
    """The default coarse spacing (2.5 m) gives the paper's density one level, 2 m, started from the
    mapped double-track (see `multibody_start` for what the 4 m level cost); the schema's default is the
    settings' default."""
    from mltp.config.schemas import Solver
    from mltp.ocp.settings import SolverSettings
    from mltp.strategy.continuation import ladder_nodes

    default = SolverSettings().multibody_coarse_spacing
    assert Solver().multibody_coarse_spacing_m == default
    assert ladder_nodes(2000, 2000.0, default) == [1000, 2000]
    assert ladder_nodes(1333, 2000.0, default) == [1333]  # 1.5 m: its half, 3 m, is coarser than 2.5 m


def test_coarse_levels_stop_at_looser_tolerances_unless_the_user_set_them():
    """A level only starts the next mesh (`level_settings`): IPOPT stops it at LEVEL_TOLERANCES; the
    fine mesh keeps the run's; a looser run tolerance and the user's own IPOPT options win."""
    import dataclasses

    from mltp.ocp.settings import RunSettings, SolverSettings
    from mltp.ocp.solver import ipopt_options
    from mltp.strategy.continuation import LEVEL_TOLERANCES, level_settings

    run = RunSettings()
    level = ipopt_options(level_settings(run).solver, "pushed")
    assert level["ipopt.tol"] == LEVEL_TOLERANCES["tol"] > run.solver.tol
    assert level["ipopt.constr_viol_tol"] == LEVEL_TOLERANCES["constr_viol_tol"]
    assert level["ipopt.compl_inf_tol"] == LEVEL_TOLERANCES["compl_inf_tol"]
    assert level["ipopt.acceptable_tol"] >= level["ipopt.tol"]
    fine = ipopt_options(run.solver, "primal")
    assert fine["ipopt.tol"] == run.solver.tol and "ipopt.constr_viol_tol" not in fine
    user = dataclasses.replace(run, solver=SolverSettings(tol=1e-2, extra_options={"constr_viol_tol": 1e-5}))
    mine = ipopt_options(level_settings(user).solver, "pushed")
    assert mine["ipopt.tol"] == 1e-2 and mine["ipopt.constr_viol_tol"] == 1e-5
    assert mine["ipopt.compl_inf_tol"] == LEVEL_TOLERANCES["compl_inf_tol"]


@pytest.mark.slow
def test_mesh_ladder_solves_the_coarse_mesh_and_starts_the_fine_one_from_it(tmp_path):
    """The demo at N = 160 (its curvature placement, 1.8 m): a coarse spacing of 5 m (the default
    2.5 m opens none here) opens one coarse level, N = 80, whose solution (resampled) starts N = 160
    instead of the mapped double-track. The result records the ladder, and the fine mesh reaches the
    optimum of the direct start (ladder off) in fewer iterations. Both meshes resolve the vertical
    dynamics; on the unresolved uniform N = 40 to 80 the two starts can end in different local
    optima (docs/performance.md)."""
    paths = {}
    for name, extra in (("ladder", ["--set", "solver.multibody_coarse_spacing_m=5"]),
                        ("direct", ["--set", "solver.multibody_coarse_spacing_m=null"])):
        paths[name] = tmp_path / f"{name}.h5"
        result = invoke("solve", DEMO, "--model", "aba", "--nodes", 160, "--out", paths[name], "--quiet", *extra,
                        "--set", "solver.tol=1e-8")  # both optima to well within the 1e-6 compared
        assert result.exit_code == 0, result.output
    with h5py.File(paths["ladder"]) as f, h5py.File(paths["direct"]) as g:
        ladder, direct = f["aba"], g["aba"]
        assert direct.attrs["status"] == "converged" and direct.attrs["coarse_iterations"] == 0
        assert list(ladder.attrs["ladder_nodes"]) == [81] and ladder.attrs["ladder_status"] == "converged"
        assert ladder.attrs["coarse_iterations"] > 0
        assert ladder.attrs["warm_started_from"] == "dt" and ladder.attrs["nodes"] == 161
        assert ladder.attrs["status"] == "converged"
        assert ladder.attrs["lap_time_s"] == pytest.approx(direct.attrs["lap_time_s"], rel=1e-6)
        assert ladder.attrs["iterations"] < direct.attrs["iterations"]


@pytest.mark.slow
def test_closed_skidpad_lap_is_periodic_and_steady(tmp_path):
    """A closed lap of the multibody: every state's offset from the track frame repeats, so the car
    ends where it started with its heading turned by one full turn (anticlockwise: +2 pi), and the
    optimum on a circle is the steady state (constant speed), near the double-track's lap time.
    (Here the primal warm start from the mapped double-track falls into IPOPT's restoration phase
    and is stopped there (`PRIMAL_MAX_RESTO_ITER`) after 16 iterations; the cold retry of `solve_stage`
    converges in 12, measured: 4.70295 against the double-track's 4.72818 s. Without the stop it
    spent 380 iterations, and ended in the steady or a non-steady optimum, 4.7134 s, depending on
    the rounding inside MUMPS's BLAS.)"""
    import yaml

    config = tmp_path / "skidpad.yaml"
    config.write_text(yaml.safe_dump({
        "car": str(DEMO.parent.parent / "cars" / "fsae.yaml"), "track": str(DEMO.parent.parent / "tracks" / "skidpad.yaml"),
        "model": "aba", "mesh": {"nodes": 40, "placement": "uniform"}}))
    out = tmp_path / "skidpad.h5"
    result = invoke("solve", config, "--out", out, "--quiet")
    assert result.exit_code == 0, result.output
    with h5py.File(out) as f:
        dt, aba = f["dt"], f["aba"]
        assert aba.attrs["status"] == "converged" and aba.attrs["iterations"] < 100
        names = [n.decode() if isinstance(n, bytes) else n for n in aba["states"].attrs["names"]]
        x = aba["states"][()]
        turn = np.where(np.array(names) == "yaw_gb", 2 * np.pi, 0.0)
        scale = build_multibody(load_run(config)).state_scale
        assert np.abs((x[-1] - x[0] - turn) / scale).max() < 1e-6
        speed = aba["speed"][()]
        assert np.ptp(speed) < 0.01 * speed.mean()
        assert abs(aba.attrs["lap_time_s"] / dt.attrs["lap_time_s"] - 1.0) < 0.03
    # the energy audit of the closed lap: the balance closes, the road does no work, friction dissipates
    audit = _audit(out)
    assert abs(audit.relative(audit.residual)) < 1e-3
    assert abs(audit.relative(audit.work["road"])) < 1e-4
    assert audit.max_friction_power <= 0.0 and audit.max_slip_power <= 0.0


def _audit(path, road_mode: str | None = None):
    """The energy audit of a result file, optionally on another road than the one it was solved on."""
    from mltp.config.build import build_suspension
    from mltp.energy_audit import audit_file, audit_trajectory
    from mltp.vehicle.multibody_model import MultibodyVehicle

    if road_mode is None:
        return audit_file(path)
    with h5py.File(path) as f:
        s_nodes = f["aba"]["s"][()]
    run = load_run(DEMO)
    traj, _, col = read_trajectory(path, "aba")
    mv = MultibodyVehicle.from_setup(run.car, build_suspension(run.car_file))
    l0, _ = mv.design_preload()
    return audit_trajectory(mv, l0, run.ribbon.frames(s_nodes), col, traj, setup_vector(run.car), road_mode)


@pytest.mark.slow
def test_energy_audit_of_the_open_sector(aba_results):
    """The demo sector (N = 80) on the road surface: the energies at the start and the end
    against the work of every force close to 1e-3 of the drive work (the collocation quadrature's
    error), the road does at most 1e-4 of it, and no tyre's friction power is positive. The same
    trajectory over the frames' planes interpolated across each interval (the road the paper's
    contact sees moving under the wheels) shows the road working: more than 1e-4 of the drive work."""
    audit = _audit(aba_results[80])
    assert audit.work["drive"] > 0.0
    assert abs(audit.relative(audit.residual)) < 1e-3
    assert abs(audit.relative(audit.work["road"])) < 1e-4
    assert audit.max_friction_power <= 0.0 and audit.max_slip_power <= 0.0
    planes = _audit(aba_results[80], "interpolated")
    assert abs(planes.relative(planes.work["road"])) > 1e-4
    result = invoke("check", "energy", aba_results[80])
    assert result.exit_code == 0, result.output
    assert "pass" in result.output


def test_failed_primal_warm_start_is_retried_once_with_the_cold_options():
    from mltp.ocp.solver import SolverOutput
    from mltp.strategy.stage import solve_or_retry_cold

    def fake(first_status):
        calls = []

        def solve_once(warm):
            calls.append(warm)
            status = first_status if warm else "converged"
            return SolverOutput(np.zeros(1), np.zeros(1), np.zeros(1), 0.0, status, 30 if warm else 13, 1.0)
        return solve_once, calls

    solve_once, calls = fake("Infeasible_Problem_Detected")
    out, first = solve_or_retry_cold(solve_once, True)
    assert calls == [True, False] and out.converged and out.iterations == 43
    assert first == ("Infeasible_Problem_Detected", 30)
    for status in ("converged", "Maximum_WallTime_Exceeded", "Solved_To_Acceptable_Level"):
        solve_once, calls = fake(status)
        out, first = solve_or_retry_cold(solve_once, True)
        assert calls == [True] and first is None and out.iterations == 30
    solve_once, calls = fake("Infeasible_Problem_Detected")
    out, first = solve_or_retry_cold(solve_once, False)  # a cold solve is not retried
    assert calls == [False] and first is None


@pytest.mark.slow
def test_flat_straight_gives_the_multibody_nothing_to_exploit(tmp_path):
    """A flat 400 m straight at full power from 15 m/s: nothing of the track for the multibody's
    suspension to use, and its wheels spin at v / R_l (the loaded radius, shorter than the double-
    track's R), so they store more energy. It must not be faster than the double-track, and not far
    off either. Measured at N = 100: +0.08 % (10.433 against 10.424 s). With body-fixed aero forces
    (lift along z_b: 32 N of thrust from an 8 mrad nose-up pitch at 45 m/s) it was 0.29 % faster."""
    import yaml

    from mltp.track.generators import Course, Straight, course_to_dict
    from mltp.track.importers import write_track_yaml

    track = tmp_path / "straight.yaml"
    write_track_yaml(track, course_to_dict(Course(name="straight", closed=False, layout=(Straight(400.0),),
                                                  summary="Flat straight.")))
    config = tmp_path / "straight_run.yaml"
    config.write_text(yaml.safe_dump({"car": str(DEMO.parent.parent / "cars" / "fsae.yaml"), "track": str(track),
                                      "model": "aba", "mesh": {"nodes": 100, "placement": "uniform"},
                                      "start": {"speed_mps": 15.0}}))
    out = tmp_path / "straight.h5"
    result = invoke("solve", config, "--out", out, "--quiet")
    assert result.exit_code == 0, result.output
    with h5py.File(out) as f:
        dt, aba = f["dt"], f["aba"]
        assert dt.attrs["status"] == "converged" and aba.attrs["status"] == "converged"
        assert 0.0 < aba.attrs["lap_time_s"] / dt.attrs["lap_time_s"] - 1.0 < 0.005
