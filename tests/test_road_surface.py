"""The road surface the multibody's tyres contact (`mltp.track.surface`, `mltp.vehicle.contact`):
patches reproduce the ribbon, a tangent patch is the frame's plane, and on a curved road the
contact is a function of where the wheel is: two patches around different reference points give
the same deflection, and the deflection's rate along any motion is the contact's -n . v_P, so the
road does no work."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mltp.config import load_run
from mltp.strategy.continuation import mesh_frames
from mltp.spatial import SE3
from mltp.spatial.so3 import rot_zyx
from mltp.track.surface import PATCH_DEGREE, surface_patches, tangent_patches
from mltp.vehicle.contact import RoadPatch, RoadPlane, TyreContact, tyre_contact
from test_cli import DEMO
from test_contact import MF

HILL = DEMO.parent / "hillclimb.yaml"
TYRE = TyreContact(MF, radial_stiffness=1e5, radial_damping=0.0, unloaded_radius=0.235, load_eps=20.0)


@pytest.fixture(scope="module")
def hill_frames():
    run = load_run(HILL, ["mesh.nodes=60", "mesh.spacing_m=null"])
    return mesh_frames(run)


def _patch_values(patch: np.ndarray, u: np.ndarray):
    k = PATCH_DEGREE + 1
    c = patch[1:1 + 3 * k].reshape(3, k)
    y = patch[1 + 3 * k:].reshape(3, k)
    return (np.array([np.polyval(c[i][::-1], u) for i in range(3)]).T,
            np.array([np.polyval(y[i][::-1], u) for i in range(3)]).T)


def test_patches_reproduce_the_ribbon(hill_frames):
    """Within 1e-5 m of the ribbon's centre line and lateral axis over their reach (2 m)."""
    s = hill_frames.s[1:-1]
    patches = surface_patches(hill_frames.surface, s, np.full(len(s), 2.0))
    u = np.linspace(-1.0, 1.0, 41)
    worst = 0.0
    for s_r, patch in zip(s, patches):
        c_ref, y_ref = hill_frames.surface(s_r + 2.0 * u)
        c, y = _patch_values(patch, u)
        worst = max(worst, np.abs(c - c_ref).max(), np.abs(y - y_ref).max())
    assert worst < 1e-5


def _wheel(rng, frames, k):
    """A wheel over node k's frame: hub about a radius above the road, tilted a little."""
    R_s, o = frames.rotation[k], frames.origin[k]
    offset = R_s @ np.r_[rng.uniform(-0.8, 0.8), rng.uniform(-3.0, 3.0), 0.0]
    surface_point = frames.surface(np.r_[frames.s[k] + offset @ R_s[:, 0]])
    hub = o + offset + R_s[:, 2] * (0.228 + rng.uniform(-0.01, 0.01))
    R = R_s @ np.asarray(rot_zyx(ca.DM(rng.normal(scale=[0.3, 0.03, 0.04]))))
    return R, hub, surface_point


def test_a_tangent_patch_is_the_frame_plane(hill_frames):
    rng = np.random.default_rng(3)
    patches = tangent_patches(hill_frames.origin, hill_frames.rotation)
    for k in rng.integers(1, hill_frames.n_intervals, 5):
        R, hub, _ = _wheel(rng, hill_frames, k)
        V = rng.normal(size=6)
        a = tyre_contact(TYRE, SE3(ca.DM(R), ca.DM(hub)), ca.DM(V), 60.0, RoadPatch(ca.DM(patches[k])), left=True)
        b = tyre_contact(TYRE, SE3(ca.DM(R), ca.DM(hub)), ca.DM(V), 60.0,
                         RoadPlane(ca.DM(hill_frames.origin[k]), ca.DM(hill_frames.rotation[k][:, 2])), left=True)
        assert np.allclose(np.asarray(ca.DM(a.W_h)), np.asarray(ca.DM(b.W_h)), rtol=1e-10, atol=1e-8)


def test_the_contact_is_fixed_in_space_and_does_no_work(hill_frames):
    """Patches around s_k and s_k + 0.6 m see one road under the wheel (deflection to 1e-7 m);
    d/dt of the deflection along the wheel's motion (g_gh moving with twist V_h) equals the
    contact's d_dot = -n . v_P to 1e-6 of |v|: the normal force is the gradient of the tyre's
    elastic potential on this crested, banked road."""
    rng = np.random.default_rng(7)
    t = ca.SX.sym("t")
    for k in rng.integers(2, hill_frames.n_intervals - 2, 8):
        R, hub, _ = _wheel(rng, hill_frames, k)
        V = np.r_[rng.normal(scale=10.0, size=3), rng.normal(scale=2.0, size=3)]
        s_ref = np.r_[hill_frames.s[k], hill_frames.s[k] + 0.6]
        patches = surface_patches(hill_frames.surface, s_ref, np.full(2, 2.5))
        w = ca.DM(V[3:6])
        w_hat = ca.skew(w)
        R_t = ca.DM(R) @ (ca.DM.eye(3) + ca.sin(t * ca.norm_2(w)) / ca.norm_2(w) * w_hat
                          + (1 - ca.cos(t * ca.norm_2(w))) / ca.dot(w, w) * w_hat @ w_hat)
        hub_t = ca.DM(hub) + t * ca.DM(R) @ ca.DM(V[0:3])
        deflections = []
        for patch in patches:
            out = tyre_contact(TYRE, SE3(R_t, hub_t), ca.DM(V), 60.0, RoadPatch(ca.DM(patch)), left=True)
            f = ca.Function("f", [t], [out.deflection, ca.jacobian(out.deflection, t), out.deflection_rate])
            d, d_true, d_dot = (float(v) for v in f(0.0))
            deflections.append(d)
            assert abs(d_true - d_dot) < 1e-6 * np.linalg.norm(V[0:3])
        assert abs(deflections[0] - deflections[1]) < 1e-7


def test_a_closed_lap_surface_is_continuous_across_the_start():
    """On a closed lap the surface past the finish is the surface past the start: a patch at the
    last node (s = L) equals a patch at the first (s = 0), so the periodic lap sees one road."""
    from mltp.config import load_track

    ribbon = load_track(DEMO.parent.parent / "tracks" / "skidpad.yaml")
    u = np.linspace(-2.0, 2.0, 9)
    for part_end, part_start in zip(ribbon.surface_points(ribbon.length + u), ribbon.surface_points(u)):
        np.testing.assert_allclose(part_end, part_start, atol=1e-9)
    ends = surface_patches(ribbon.surface_points, np.array([0.0, ribbon.length]), np.array([2.0, 2.0]))
    np.testing.assert_allclose(ends[0], ends[1], atol=1e-9)
