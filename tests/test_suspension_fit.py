"""Double-wishbone kinematics: closure solutions, cubic fit residuals, left/right mirror."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mltp.spatial import rot_zxy
from mltp.vehicle.suspension import (
    DoubleWishboneHardpoints,
    closure,
    fit_double_wishbone,
    mirror_joint,
)

FRONT_LEFT = DoubleWishboneHardpoints(
    upper_front=(0.93, 0.25, 0.02),
    upper_rear=(0.65, 0.25, 0.03),
    upper_ball=(0.79, 0.54, 0.06),
    lower_front=(0.95, 0.20, -0.15),
    lower_rear=(0.60, 0.20, -0.14),
    lower_ball=(0.80, 0.57, -0.16),
    tie_rod_inner=(0.88, 0.20, -0.10),
    tie_rod_outer=(0.87, 0.56, -0.10),
    wheel_centre=(0.80, 0.60, -0.05),
    spring_chassis=(0.78, 0.25, 0.25),
    spring_lower=(0.78, 0.45, -0.15),
    rack_gain=0.012,
)
Z = np.linspace(-0.03, 0.03, 13)
DELTA = np.linspace(-1.5, 1.5, 11)


@pytest.fixture(scope="module")
def front_left_fit():
    return fit_double_wishbone(FRONT_LEFT, Z, DELTA)


def test_closure_holds_at_design_and_samples(front_left_fit):
    F = closure(FRONT_LEFT)
    q0 = np.r_[FRONT_LEFT.wheel_centre, 0.0, 0.0, 0.0]
    assert np.allclose(np.asarray(F(q0, [0.0, 0.0])), 0.0, atol=1e-15)
    assert front_left_fit.max_closure_error < 1e-12
    # the solution is a real motion: the wheel centre moves with z and steers with delta
    s = front_left_fit.samples
    assert np.allclose(s[:, :, 2] - FRONT_LEFT.wheel_centre[2], Z[:, None])
    steer = s[len(Z) // 2, :, 3]
    assert np.all(np.diff(steer) > 0.0) and 0.1 < steer[-1] < 0.6


def test_knuckle_points_keep_link_lengths(front_left_fit):
    """An independent check of the solved poses: ball joints keep their distance to the pivots."""
    hp = FRONT_LEFT
    wc = np.array(hp.wheel_centre)
    for q in front_left_fit.samples.reshape(-1, 7)[::7, :6]:
        R = np.asarray(ca.DM(rot_zxy(q[3:6])))
        for ball, pivot in (("upper_ball", "upper_front"), ("lower_ball", "lower_rear")):
            p = q[:3] + R @ (np.array(getattr(hp, ball)) - wc)
            L0 = np.linalg.norm(np.array(getattr(hp, ball)) - np.array(getattr(hp, pivot)))
            assert np.isclose(np.linalg.norm(p - np.array(getattr(hp, pivot))), L0, atol=1e-12)


def test_cubic_fit_residuals(front_left_fit):
    """Complete cubics fit the grid to 10 micrometres and 0.2 milliradian."""
    fit = front_left_fit
    assert np.all(fit.max_residual[[0, 1, 2]] < 1e-5)  # d_bh [m]
    assert np.all(fit.max_residual[[3, 4, 5]] < 2e-4)  # Theta_bh [rad]
    assert fit.max_residual[6] < 1e-5  # spring length [m]
    assert fit.max_residual[2] < 1e-12  # d_bh,3 = WC_3 + z is itself a polynomial
    # the fitted joint reproduces a sample inside the grid
    q = fit.samples[3, 4]
    fitted = [float(p(Z[3], DELTA[4])) for p in fit.joint.q_bh]
    assert np.allclose(fitted, q[:6], atol=2e-4)
    # bump compresses the spring
    assert float(fit.joint.spring_length.derivative(1, 0, 0.0, 0.0)) < 0.0


def test_rear_corner_without_rack_fits_in_z_only():
    rear = DoubleWishboneHardpoints(
        **{
            k: (p[0] - 1.55, p[1], p[2]) if isinstance(p, tuple) else p
            for k, p in vars(FRONT_LEFT).items()
            if k != "rack_gain"
        }
    )
    fit = fit_double_wishbone(rear, Z, DELTA)
    assert fit.samples.shape == (len(Z), 1, 7)
    kin = fit.joint.kinematics(0.01, 0.3, 0.5, 1.0, 3.0)
    assert np.allclose(np.asarray(ca.DM(kin.J_bh_delta)), 0.0)


def test_left_right_mirror_symmetry(front_left_fit):
    """Fitting the mirrored hardpoints gives the mirror of the left joint, and the two poses are
    reflections of each other: g_R(z, delta) = S g_L(z, -delta) S with S = diag(1, -1, 1, 1)."""
    right = fit_double_wishbone(FRONT_LEFT.mirrored(), Z, DELTA)
    expected = mirror_joint(front_left_fit.joint)
    for p_fit, p_exp in zip(
        right.joint.q_bh + (right.joint.spring_length,),
        expected.q_bh + (expected.spring_length,),
        strict=True,
    ):
        assert np.allclose(p_fit.coeffs, p_exp.coeffs, atol=1e-9)
    S = np.diag([1.0, -1.0, 1.0, 1.0])
    for z, d in ((0.02, 0.7), (-0.01, -1.2)):
        g_R = np.asarray(ca.DM(right.joint.g_bh(z, d)))
        g_L = np.asarray(ca.DM(front_left_fit.joint.g_bh(z, -d)))
        assert np.allclose(g_R, S @ g_L @ S, atol=1e-9)


def test_without_travel_rotation_keeps_the_upright_angles_of_the_design_position(front_left_fit):
    """`without_travel_rotation`: at every travel the upright's rotation equals the fitted one at
    z = 0 and the same steering angle (camber, toe and caster do not change with z), while the
    wheel centre's position and the spring length are the fitted ones; the fitted joint itself
    does turn the upright with the travel (more than 1e-3 rad over the range)."""
    from mltp.vehicle.suspension import without_travel_rotation

    fitted = front_left_fit.joint
    fixed = without_travel_rotation(fitted)
    turned = 0.0
    for z in (-0.03, -0.01, 0.02, 0.03):
        for d in (-1.2, 0.0, 0.7):
            g_fit = np.asarray(ca.DM(fitted.g_bh(z, d)))
            g_fix = np.asarray(ca.DM(fixed.g_bh(z, d)))
            g_design = np.asarray(ca.DM(fitted.g_bh(0.0, d)))
            assert np.allclose(g_fix[:3, :3], g_design[:3, :3], atol=1e-12)
            assert np.allclose(g_fix[:3, 3], g_fit[:3, 3], atol=1e-12)
            assert float(ca.DM(fixed.spring_length.derivative(0, 0, z, d))) == pytest.approx(
                float(ca.DM(fitted.spring_length.derivative(0, 0, z, d))), abs=1e-12)
            turned = max(turned, np.linalg.norm(g_fit[:3, :3] - g_design[:3, :3]))
    assert turned > 1e-3


def test_the_car_option_removes_the_travel_terms_of_the_multibody_joints():
    """`suspension.camber_toe_from_travel: false` in a car file: the multibody's joints
    (`SuspensionSetup.joints`) have no z terms in their three angles, the wheel centre's fitted
    path kept; with the default the angles do depend on z."""
    from pathlib import Path

    from mltp.config import load_run
    from mltp.config.build import build_suspension
    from mltp.vehicle.joints import CUBIC_MONOMIALS

    config = Path(__file__).resolve().parents[1] / "configs" / "demo.yaml"
    runs = [load_run(config, overrides) for overrides in ([], ["car.suspension.camber_toe_from_travel=false"])]
    fitted, fixed = (build_suspension(run.car_file).joints(run.car.max_steer) for run in runs)
    in_z = [k for k, (r, _) in enumerate(CUBIC_MONOMIALS) if r > 0]
    for a, b in zip(fitted, fixed, strict=True):
        assert any(abs(a.q_bh[i].coeffs[k]) > 1e-6 for i in (3, 4, 5) for k in in_z)
        assert all(b.q_bh[i].coeffs[k] == 0.0 for i in (3, 4, 5) for k in in_z)
        assert all(a.q_bh[i].coeffs == b.q_bh[i].coeffs for i in (0, 1, 2))
