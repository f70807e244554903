"""Double-track trajectory -> ABA initial trajectory (mltp.ocp.model_mapping)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mltp.config import build_car, read_car_file
from mltp.config.build import build_suspension
from mltp.ocp.collocation import collocation
from mltp.ocp.model_mapping import dt_to_aba
from mltp.ocp.transcription import Trajectory, collocation_roads, frame_matrix, road_vectors
from mltp.track.frames import TrackFrames
from mltp.vehicle import double_track
from mltp.vehicle.multibody_model import I_OMEGA, I_VX, I_Z, STATIC_ROWS, build

CAR_FILE = Path(__file__).resolve().parents[1] / "cars" / "fsae.yaml"


def arc_frames(n=8, radius=20.0) -> TrackFrames:
    """A flat left-hand arc through more than pi, so the yaw crosses +-pi."""
    s = np.linspace(0.0, 1.2 * np.pi * radius, n + 1)
    yaw = s / radius + 0.5 * np.pi
    origin = np.column_stack([radius * np.cos(yaw - 0.5 * np.pi), radius * np.sin(yaw - 0.5 * np.pi), 0 * s])
    c, sn = np.cos(yaw), np.sin(yaw)
    R = np.array([[[ci, -si, 0.0], [si, ci, 0.0], [0.0, 0.0, 1.0]] for ci, si in zip(c, sn)])
    omega = np.column_stack([0 * s, 0 * s, np.full(n + 1, 1.0 / radius)])
    return TrackFrames("arc", False, s[-1], s, origin, R, np.column_stack([yaw, 0 * s, 0 * s]), omega,
                       np.full(n + 1, 4.0), np.full(n + 1, 4.0))


@pytest.mark.slow
def test_dt_to_aba_places_the_car_on_the_ribbon():
    """The static mapping (balance=False)."""
    cf = read_car_file(CAR_FILE)
    car = build_car(cf)
    dt, aba = double_track.build(car), build(car, build_suspension(cf))
    fr = arc_frames()
    m = len(fr.s)
    rng = np.random.default_rng(1)
    xd = np.zeros((m, dt.nx))
    xd[:, 0] = fr.s
    xd[:, 1] = rng.uniform(-1.0, 1.0, m)  # n
    xd[:, 2] = rng.uniform(-0.1, 0.1, m)  # xi
    xd[:, 3] = rng.uniform(12.0, 18.0, m)  # vx
    xd[:, 4] = rng.uniform(-0.3, 0.3, m)  # vy
    xd[:, 5] = xd[:, 3] / 20.0  # r
    xd[:, 6:10] = xd[:, 3:4] / car.wheel_radius + rng.uniform(-1, 1, (m, 4))
    col = collocation("radau", 3)
    u = rng.normal(size=(m - 1, 2))
    h = rng.uniform(0.1, 0.2, m - 1)
    dt_traj = Trajectory(x=xd, xc=np.zeros((m - 1, 3, dt.nx)), zc=np.zeros((m - 1, 3, 2)),
                         zn=np.zeros((m, 2)), u=u, h=h)
    traj = dt_to_aba(dt_traj, fr, dt, aba, car, col, balance=False)
    frames = frame_matrix(fr)
    for k in range(m):
        ds, n = (float(v) for v in aba.track_position(traj.x[k], frames[k]))
        assert abs(ds) < 1e-12 and np.isclose(n, xd[k, 1])
    assert np.allclose(traj.x[:, 3], fr.euler_zyx[:, 0] + xd[:, 2], atol=1e-3)  # yaw unwrapped
    # body-frame twist: forward speed and yaw rate to within the static pitch
    assert np.allclose(traj.x[:, I_VX], xd[:, 3], rtol=1e-5)
    assert np.allclose(traj.x[:, I_VX + 1], xd[:, 4], atol=1e-4)
    assert np.allclose(traj.x[:, 11], xd[:, 5], rtol=1e-3)
    assert np.allclose(traj.x[:, I_OMEGA:], xd[:, 6:10])
    assert np.all(traj.x[:, I_Z:I_Z + 4] > 0.001)  # static travel under the downforce
    assert np.allclose(traj.xc[:, -1], traj.x[1:])  # Radau: the last point is the next node
    assert np.array_equal(traj.u, u) and np.array_equal(traj.h, h)
    assert traj.zc.shape == (m - 1, 3, 0) and traj.zn.shape == (m, 0)


@pytest.mark.slow
def test_balanced_mapping_is_in_quasi_static_equilibrium():
    """balance=True: steady left-hand cornering at 0.8 g; every point (nodes and collocation points,
    each on the road plane the transcription gives it) has zero heave, roll, pitch and unsprung
    accelerations, the car sits on the ribbon at the double-track's (n, xi), and it rolls to the
    outside (right wheels compressed more)."""
    cf = read_car_file(CAR_FILE)
    car = build_car(cf)
    dt, aba = double_track.build(car), build(car, build_suspension(cf))
    radius, v = 20.0, 12.5
    fr = arc_frames(radius=radius)
    m = len(fr.s)
    xd = np.zeros((m, dt.nx))
    xd[:, 0] = fr.s
    xd[:, 1] = 0.2
    xd[:, 2] = 0.02
    xd[:, 3] = v
    xd[:, 5] = v / (radius - 0.2)
    xd[:, 6:10] = v / car.wheel_radius
    col = collocation("radau", 3)
    h = np.diff(fr.s) / v
    xc = xd[:-1, None, :] + col.tau[None, 1:, None] * (xd[1:] - xd[:-1])[:, None, :]
    u = np.column_stack([np.full(m - 1, 30.0), np.full(m - 1, 0.02 * car.steering_ratio)])
    dt_traj = Trajectory(x=xd, xc=xc, zc=np.zeros((m - 1, 3, 2)), zn=np.zeros((m, 2)), u=u, h=h)
    traj = dt_to_aba(dt_traj, fr, dt, aba, car, col)
    frames = frame_matrix(fr)
    for k in range(m):
        ds, n = (float(c) for c in aba.track_position(traj.x[k], frames[k]))
        assert abs(ds) < 1e-12 and np.isclose(n, 0.2)
    assert np.allclose(traj.x[:, 3], fr.euler_zyx[:, 0] + 0.02, atol=0.05)  # yaw unwrapped (+ roll, pitch)
    # the double-track's slip ratios kept: omega times the tyre's loaded radius R_l is the
    # double-track's omega R (= v here), and R_l is shorter than R on the loaded outside wheels
    cols = [aba.output_extra_names.index(f"loaded_radius_{w}") for w in ("fl", "fr", "rl", "rr")]
    road_n = road_vectors(fr)
    for k in range(1, m):
        extra = np.asarray(aba.outputs(traj.x[k], np.zeros(0), u[k - 1], road_n[k], aba.param_values)[5]).ravel()
        assert np.allclose(traj.x[k, I_OMEGA:] * extra[cols], v, rtol=1e-3), k
        assert np.all(extra[cols][[1, 3]] < car.wheel_radius - 5e-4)
    assert np.allclose(traj.xc[:, -1], traj.x[1:])
    X = traj.xc.reshape(-1, aba.nx)
    n_pts = X.shape[0]
    roads = collocation_roads(fr, col, "interpolated")
    x_dot, _ = aba.dynamics.map(n_pts)(X.T, np.zeros((0, n_pts)), np.repeat(u, 3, axis=0).T, roads,
                                       np.tile(aba.param_values[:, None], (1, n_pts)))
    assert np.abs(np.asarray(x_dot)[list(STATIC_ROWS)]).max() < 1e-4
    z = traj.x[:, I_Z:I_Z + 4]
    assert np.all(z[:, 1] > z[:, 0] + 0.002) and np.all(z[:, 3] > z[:, 2] + 0.002)  # 0.8 g: 3 mm front


def test_a_point_whose_balance_fails_is_solved_from_the_point_before_or_keeps_its_equilibrium():
    """`_balance_points` on y^2 = c per point, roots y > 0 plausible: started at y = 10, c = 4
    converges to 2; c = -1 has no root and keeps the point before's 2; c = 9 at a start the map's
    Newton cannot leave (y = 0, a zero derivative) converges when started again from the point
    before (3); c = 16 started at y = -10 reaches the implausible root -4 and is solved again from
    the point before (4); c = 25 started at -10 is solved again from 4 and converges to 5."""
    import casadi as ca

    from mltp.ocp.model_mapping import _balance_points

    y, c = ca.SX.sym("y"), ca.SX.sym("c")
    opts = {"abstol": 1e-12, "max_iter": 40, "error_on_fail": False, "show_eval_warnings": False}
    solver = ca.rootfinder("toy", "newton", {"x": y, "p": c, "g": y**2 - c}, opts)
    residual = ca.Function("toy_residual", [y, c], [y**2 - c])
    Y0 = np.array([[10.0], [10.0], [0.0], [-10.0], [-10.0]])
    par = np.array([[4.0], [-1.0], [9.0], [16.0], [25.0]])
    Y = _balance_points(solver, residual, Y0, par, y_start=np.array([1.0]), plausible=lambda Y: Y[:, 0] > 0.0)
    assert np.allclose(Y.ravel(), [2.0, 2.0, 3.0, 4.0, 5.0], atol=1e-9)


@pytest.mark.slow
def test_the_hill_climb_maps_onto_a_car_on_its_wheels():
    """The double-track's solution on the shipped hill-climb (its 1.5 m mesh) mapped onto the
    multibody: at 42 m/s on the descent after s = 1,600 m and in the banked hairpin the Newton solve
    from the static start also finds roots with the chassis on its nose (pitch -84 deg) or rolled
    far over, whose accelerations vanish too (`_plausible` rejects them); every mapped point is
    within the NLP's bounds on the chassis attitude and the travels."""
    from mltp.config import load_run
    from mltp.pipeline import build_multibody, setup_vector
    from mltp.strategy.continuation import mapped_start, mesh_frames, solve_model
    from mltp.vehicle.multibody_model import I_PITCH, I_ROLL

    run = load_run(CAR_FILE.parents[1] / "configs" / "hillclimb.yaml")
    frames = mesh_frames(run)
    dt, aba, p = double_track.build(run.car), build_multibody(run), setup_vector(run.car)
    stage, _ = solve_model(dt, run.car, run.ribbon, frames, run.settings, p)
    assert stage.out.converged
    col = collocation(run.settings.mesh.scheme, run.settings.mesh.degree)
    guess = mapped_start(stage.traj, frames, dt, aba, run.car, col, run.settings)
    X = np.vstack([guess.x, guess.xc.reshape(-1, aba.nx)])
    lo, hi = aba.state_lb, aba.state_ub
    for i in (I_PITCH, I_ROLL, *range(I_Z, I_Z + 4)):
        assert np.all((X[:, i] >= lo[i]) & (X[:, i] <= hi[i])), aba.state_names[i]
