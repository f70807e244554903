"""Ribbon geometry against closed forms, validation errors, and node placement."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mltp.track.importers import read_track_yaml, ribbon_from_track_dict
from mltp.track.mesh import place_nodes
from mltp.track.ribbon import Ribbon, TrackError

TRACKS = Path(__file__).resolve().parents[1] / "tracks"


def circle(radius, n, *, bank=0.0, width_left=2.0, width_right=2.0, turns=1.0, clockwise=False,
           closed=True, **kwargs):
    """n samples of a flat circle centred at the origin (anticlockwise unless clockwise)."""
    phi = np.linspace(0.0, 2 * np.pi * turns, n, endpoint=not closed)
    sign = -1.0 if clockwise else 1.0
    x, y = radius * np.cos(phi), sign * radius * np.sin(phi)
    ones = np.ones(n)
    return Ribbon.from_samples(x, y, 0 * ones, bank * ones, width_left * ones, width_right * ones,
                               closed=closed, name="circle", **kwargs)


@pytest.fixture(scope="module")
def hillclimb():
    return ribbon_from_track_dict(read_track_yaml(TRACKS / "hillclimb.yaml"))


def test_banked_circle_matches_closed_form():
    # Anticlockwise circle, heading rate psi' = 1/R, pitch 0, constant roll b (negative: outer,
    # right edge raised). Eq. (3): omega = (0, sin(b)/R, cos(b)/R); geodesic curvature cos(b)/R.
    radius, bank = 30.0, -0.15
    ribbon = circle(radius, 60, bank=bank)
    assert ribbon.closed and ribbon.length == pytest.approx(2 * np.pi * radius, rel=1e-6)
    s = np.linspace(0.0, ribbon.length, 97)
    f = ribbon.frames(s)
    angle = np.unwrap(np.arctan2(f.origin[:, 1], f.origin[:, 0]))
    np.testing.assert_allclose(np.linalg.norm(f.origin[:, :2], axis=1), radius, atol=1e-5)
    np.testing.assert_allclose(angle - angle[0], s / radius, atol=1e-6)
    np.testing.assert_allclose(f.euler_zyx[:, 0], angle + np.pi / 2, atol=1e-6)
    np.testing.assert_allclose(f.euler_zyx[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(f.euler_zyx[:, 2], bank, atol=1e-9)
    expected = np.array([0.0, np.sin(bank) / radius, np.cos(bank) / radius])
    np.testing.assert_allclose(f.omega, np.broadcast_to(expected, f.omega.shape), atol=1e-7)
    np.testing.assert_allclose(ribbon.curvature(s), np.cos(bank) / radius, atol=1e-7)
    # the road normal tilts towards the centre by -b: favourable banking for a left turn
    inward = -f.origin / radius
    np.testing.assert_allclose(np.sum(f.rotation[:, :, 2] * inward, axis=1), -np.sin(bank), atol=1e-6)
    np.testing.assert_allclose(f.width_left, 2.0, atol=1e-9)


def test_helix_matches_frenet_closed_form():
    # c(sigma) = (R cos(sigma/R), R sin(sigma/R), g sigma): s = sigma sqrt(1+g^2), pitch = -atan(g).
    # With bank 0, y_s is the principal normal, so omega is the Darboux vector (torsion, 0,
    # curvature) = (g, 0, 1) / (R (1 + g^2)).
    radius, grade = 40.0, 0.1
    sigma = np.linspace(0.0, 3 * np.pi * radius, 400)
    ones = np.ones_like(sigma)
    ribbon = Ribbon.from_samples(radius * np.cos(sigma / radius), radius * np.sin(sigma / radius),
                                 grade * sigma, 0 * ones, 4 * ones, 4 * ones, closed=False, name="helix")
    assert ribbon.length == pytest.approx(sigma[-1] * math.sqrt(1 + grade**2), rel=1e-4)
    s = np.linspace(30.0, ribbon.length - 30.0, 200)  # away from the free ends of the open fit
    f = ribbon.frames(s)
    expected = np.array([grade, 0.0, 1.0]) / (radius * (1 + grade**2))
    np.testing.assert_allclose(f.omega, np.broadcast_to(expected, f.omega.shape), atol=3e-6)
    np.testing.assert_allclose(f.euler_zyx[:, 1], -math.atan(grade), atol=1e-6)
    np.testing.assert_allclose(f.euler_zyx[:, 2], 0.0, atol=1e-12)
    # climbing: z_s leans back against the direction of travel
    assert np.all(np.sum(f.rotation[:, :, 2] * f.rotation[:, :, 0], axis=1) == pytest.approx(0.0, abs=1e-12))
    assert np.all(f.rotation[:, 2, 0] > 0.0)


def test_arc_length_parametrisation_and_omega_by_finite_differences(hillclimb):
    s = np.linspace(1.0, hillclimb.length - 1.0, 301)
    h = 1e-3
    f = hillclimb.frames(s)
    fp, fm = hillclimb.frames(s + h), hillclimb.frames(s - h)
    dc = (fp.origin - fm.origin) / (2 * h)
    np.testing.assert_allclose(np.linalg.norm(dc, axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(dc, f.rotation[:, :, 0], atol=1e-6)
    rtr = np.einsum("nji,njk->nik", f.rotation, f.rotation)
    np.testing.assert_allclose(rtr, np.broadcast_to(np.eye(3), rtr.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(f.rotation), 1.0, atol=1e-12)
    # hat(omega) = R^T dR/ds, independent of the Euler-rate formula (3)
    w_hat = np.einsum("nji,njk->nik", f.rotation, (fp.rotation - fm.rotation) / (2 * h))
    omega_fd = np.stack((w_hat[:, 2, 1], w_hat[:, 0, 2], w_hat[:, 1, 0]), axis=1)
    np.testing.assert_allclose(f.omega, omega_fd, atol=1e-6)
    # d2c/ds2 = omega_z y_s - omega_y z_s
    ddc = (fp.origin - 2 * f.origin + fm.origin) / h**2
    expected = f.omega[:, 2:3] * f.rotation[:, :, 1] - f.omega[:, 1:2] * f.rotation[:, :, 2]
    np.testing.assert_allclose(ddc, expected, atol=2e-4)


def test_circle_shrinks_as_the_butterworth_filter_predicts():
    # Eq. (1) passes a circle of radius R with gain 1 / (1 + (ell/R)^6), ell = smoothing * spacing.
    radius, ell = 9.125, 3.0
    ribbon = circle(radius, 400, resample_spacing=1.0, smoothing=ell)
    shrink = (ell / radius) ** 6
    kappa = ribbon.curvature(np.linspace(0.0, ribbon.length, 50))
    np.testing.assert_allclose(kappa * radius - 1.0, shrink, rtol=0.05)


def test_closed_lap_with_repeated_first_sample_is_the_same_lap():
    radius, n = 20.0, 50
    phi = np.linspace(0.0, 2 * np.pi, n + 1)  # the last point repeats the first
    ones = np.ones(n + 1)
    repeated = Ribbon.from_samples(radius * np.cos(phi), radius * np.sin(phi), 0 * ones, 0 * ones, ones,
                                   ones, closed=True, name="repeated")
    assert repeated.length == pytest.approx(circle(radius, n, width_left=1, width_right=1).length, abs=1e-9)


def test_closed_lap_frames_wrap_round():
    ribbon = circle(25.0, 80)
    f = ribbon.frames(np.linspace(0.0, ribbon.length, 11))
    np.testing.assert_allclose(f.origin[-1], f.origin[0], atol=1e-9)
    np.testing.assert_allclose(f.rotation[-1], f.rotation[0], atol=1e-9)
    assert f.euler_zyx[-1, 0] - f.euler_zyx[0, 0] == pytest.approx(2 * np.pi, abs=1e-9)


def test_closed_lap_that_does_not_close():
    with pytest.raises(TrackError, match=r"does not close.*m from the first"):
        circle(20.0, 40, turns=0.75)


def _samples(n=20):
    x = np.linspace(0.0, 95.0, n)
    ones = np.ones(n)
    return dict(x=x, y=0 * x, z=0 * x, bank=0 * x, width_left=3 * ones, width_right=3 * ones)


def _build(closed=False, **samples):
    return Ribbon.from_samples(**samples, closed=closed, name="t")


@pytest.mark.parametrize("edit, pattern", [
    (lambda d: {k: v[:3] for k, v in d.items()}, r"3 samples; at least 4"),
    (lambda d: {**d, "x": 0 * d["x"]}, r"zero length"),
    (lambda d: {**d, "x": np.insert(d["x"][:-1], 7, d["x"][7])}, r"duplicated consecutive points at samples 7 and 8 \(s = 35\.000 m"),
    (lambda d: {**d, "width_left": np.where(np.arange(20) == 5, -0.5, 3.0)}, r"width_left must be positive; width_left = -0.5 m at sample 5 \(s = 25\.0 m"),
    (lambda d: {**d, "width_right": np.where(np.arange(20) == 0, 0.0, 3.0)}, r"width_right must be positive; width_right = 0 m at sample 0"),
    (lambda d: {**d, "z": np.where(np.arange(20) == 2, np.nan, 0.0)}, r"z is not finite at sample 2"),
    (lambda d: {**d, "bank": np.zeros(19)}, r"differ in length"),
    (lambda d: {**d, "z": 2.0 * d["x"]}, r"pitch = -63\.4 deg at s = .* exceeds 60 deg"),
])
def test_invalid_samples_raise_track_error(edit, pattern):
    _build(**_samples())  # the unedited samples are valid
    with pytest.raises(TrackError, match=pattern):
        _build(**edit(_samples()))


@pytest.mark.parametrize("clockwise, side", [(False, "left"), (True, "right")])
def test_edge_that_folds_over_is_rejected(clockwise, side):
    radius = 10.0
    widths = {"width_left": 2.0, "width_right": 2.0, f"width_{side}": 10.5}
    with pytest.raises(TrackError, match=rf"the {side} edge folds over itself: width_{side} \* geodesic "
                                         rf"curvature = 1\.05\d >= 1 at s = .* m"):
        circle(radius, 60, clockwise=clockwise, **widths)
    circle(radius, 60, clockwise=clockwise, **{**widths, f"width_{side}": 9.5})  # 0.95 < 1: accepted
    circle(radius, 60, clockwise=not clockwise, **widths)  # the wide edge on the outside: accepted


def test_uniform_nodes(hillclimb):
    s = place_nodes(hillclimb, nodes=50)
    assert s.shape == (51,) and s[0] == 0.0 and s[-1] == hillclimb.length
    np.testing.assert_allclose(np.diff(s), hillclimb.length / 50)
    s = place_nodes(hillclimb, spacing=7.0)
    assert len(s) - 1 == math.ceil(hillclimb.length / 7.0) and np.diff(s).max() <= 7.0
    for kwargs in ({}, {"nodes": 10, "spacing": 5.0}, {"nodes": 10, "placement": "random"}):
        with pytest.raises(ValueError):
            place_nodes(hillclimb, **kwargs)


def test_curvature_nodes_are_denser_in_corners():
    ribbon = ribbon_from_track_dict(read_track_yaml(TRACKS / "circuit.yaml"))
    s = place_nodes(ribbon, nodes=200, placement="curvature", curvature_weight=1.0)
    assert s[0] == 0.0 and s[-1] == ribbon.length and np.all(np.diff(s) > 0.0)
    mid = 0.5 * (s[1:] + s[:-1])
    kappa = np.abs(ribbon.curvature(mid))
    corner, straight = np.diff(s)[kappa > 0.04], np.diff(s)[kappa < 1e-4]
    assert corner.size and straight.size
    assert corner.mean() < 0.6 * straight.mean()
    np.testing.assert_array_equal(place_nodes(ribbon, nodes=20, placement="curvature", curvature_weight=0.0),
                                  place_nodes(ribbon, nodes=20))
    straight_track = _build(**_samples())
    np.testing.assert_allclose(place_nodes(straight_track, nodes=9, placement="curvature"),
                               place_nodes(straight_track, nodes=9), atol=1e-9)
