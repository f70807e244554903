"""Magic Formula (mltp.vehicle.tyre) against hand-computed values of Pacejka, Tyre and Vehicle Dynamics,
3rd ed., sec. 4.3.2 (eqs. 4.E9-4.E30, 4.E50-4.E57), and its symmetries."""
from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from mltp.vehicle import tyre
from mltp.vehicle.params import MagicFormula

# A small coefficient set chosen so that the formulas evaluate by hand (E = 0, dfz = 0 at Fz = Fz0):
#   x: C = 1.5, D = 1.2 Fz, K = 20 Fz, B = K / (C D) = 100/9;
#   y: C = 1.3, D = 1.0 Fz, K = 15 Fz0 sin(2 atan(1/2)) = 15 Fz0 * 0.8 = 12 Fz0 at Fz = Fz0, B = 12 / 1.3.
SIMPLE = MagicFormula(
    Fz0=1000.0,
    pCx1=1.5, pDx1=1.2, pDx2=0.0, pDx3=0.0, pEx1=0.0, pKx1=20.0, pKx3=0.0,
    pCy1=1.3, pDy1=1.0, pDy2=0.0, pDy3=0.0, pEy1=0.0, pKy1=15.0, pKy2=2.0, pVy3=0.0,
    rBx1=10.0, rBx2=0.0, rCx1=1.0, rBy1=10.0, rBy2=0.0, rCy1=1.0,
)
FZ = 1000.0
BX = 20.0 / (1.5 * 1.2)
BY = 12.0 / 1.3


def f(v) -> float:
    return float(np.asarray(ca.DM(v)).squeeze()) if not isinstance(v, float) else v


def grid(fn, *args):
    """Evaluate a casadi-generic tyre function elementwise on the broadcast of numpy args -> numpy arrays.

    casadi turns numpy arguments into 2D DM (no numpy broadcasting), so the arguments are broadcast
    and flattened to one column first.
    """
    b = np.broadcast_arrays(*[np.asarray(x, float) for x in args])
    out = fn(*[x.reshape(-1, 1) for x in b])
    if isinstance(out, tuple):
        return tuple(np.asarray(o).reshape(b[0].shape) for o in out)
    return np.asarray(out).reshape(b[0].shape)


def test_pure_longitudinal_hand_values():
    # peak D = mu Fz where C atan(B kappa) = pi/2, i.e. B kappa = tan(pi/3) = sqrt(3)
    assert f(tyre.pure_longitudinal(SIMPLE, FZ, math.sqrt(3) / BX, 0.0)) == pytest.approx(1200.0, rel=1e-12)
    # B kappa = 1: D sin(1.5 pi/4) = 1200 sin(3 pi/8)
    assert f(tyre.pure_longitudinal(SIMPLE, FZ, 1.0 / BX, 0.0)) == pytest.approx(1200.0 * math.sin(3 * math.pi / 8),
                                                                                rel=1e-12)
    # with curvature E = 0.5 at B kappa = 1: D sin(C atan(1 - 0.5 (1 - pi/4)))
    e = replace(SIMPLE, pEx1=0.5)
    expected = 1200.0 * math.sin(1.5 * math.atan(1 - 0.5 * (1 - math.pi / 4)))
    assert f(tyre.pure_longitudinal(e, FZ, 1.0 / BX, 0.0)) == pytest.approx(expected, rel=1e-12)
    # slope at zero slip = K = pKx1 Fz (central difference, exact to O(dk^2))
    dk = 1e-6
    slope = (f(tyre.pure_longitudinal(SIMPLE, FZ, dk, 0.0)) - f(tyre.pure_longitudinal(SIMPLE, FZ, -dk, 0.0))) / (2 * dk)
    assert slope == pytest.approx(20.0 * FZ, rel=1e-6)
    # pKx3: K = pKx1 Fz exp(pKx3 dfz); at Fz = 2 Fz0, dfz = 1
    k3 = replace(SIMPLE, pKx3=-0.2)
    slope2 = (f(tyre.pure_longitudinal(k3, 2 * FZ, dk, 0.0)) - f(tyre.pure_longitudinal(k3, 2 * FZ, -dk, 0.0))) / (2 * dk)
    assert slope2 == pytest.approx(20.0 * 2 * FZ * math.exp(-0.2), rel=1e-6)


def test_pure_lateral_hand_values():
    a_peak = math.tan(math.pi / (2 * 1.3)) / BY
    # the formulas take tan(alpha) (4.E3)
    assert f(tyre.pure_lateral(SIMPLE, FZ, math.atan(a_peak), 0.0)) == pytest.approx(1000.0, rel=1e-12)
    assert f(tyre.pure_lateral(SIMPLE, FZ, math.atan(1.0 / BY), 0.0)) == pytest.approx(1000.0 * math.sin(1.3 * math.pi / 4),
                                                                           rel=1e-12)
    da = 1e-6
    slope = (f(tyre.pure_lateral(SIMPLE, FZ, da, 0.0)) - f(tyre.pure_lateral(SIMPLE, FZ, -da, 0.0))) / (2 * da)
    assert slope == pytest.approx(12.0 * FZ, rel=1e-6)  # 15 Fz0 sin(2 atan(1/2)) = 12 Fz0
    # cornering stiffness peaks at Fz = pKy2 Fz0 with value pKy1 Fz0
    slope_max = (f(tyre.pure_lateral(SIMPLE, 2 * FZ, da, 0.0)) - f(tyre.pure_lateral(SIMPLE, 2 * FZ, -da, 0.0))) / (2 * da)
    assert slope_max == pytest.approx(15.0 * FZ, rel=1e-6)
    # the peak is never exceeded: sin <= 1
    alphas = np.linspace(-1.0, 1.0, 2001)
    assert np.max(np.abs(grid(lambda *x: tyre.pure_lateral(SIMPLE, *x), FZ, alphas, 0.0))) <= 1000.0 * (1 + 1e-12)


def test_odd_symmetry_at_zero_camber():
    mf = replace(SIMPLE, pEx1=0.3, pEy1=-0.4, rBx2=5.0, rBy2=4.0)
    k = np.linspace(-0.5, 0.5, 41)[:, None]
    a = np.linspace(-0.4, 0.4, 33)[None, :]
    fx, fy = grid(lambda *x: tyre.magic_formula(mf, *x), FZ, k, a, 0.0)
    fx_m, fy_m = grid(lambda *x: tyre.magic_formula(mf, *x), FZ, -k, a, 0.0)
    np.testing.assert_allclose(fx_m, -fx, atol=1e-9)  # Fx odd in kappa
    np.testing.assert_allclose(fy_m, fy, atol=1e-9)  # Fy even in kappa
    fx_a, fy_a = grid(lambda *x: tyre.magic_formula(mf, *x), FZ, k, -a, 0.0)
    np.testing.assert_allclose(fy_a, -fy, atol=1e-9)  # Fy odd in alpha
    np.testing.assert_allclose(fx_a, fx, atol=1e-9)
    assert np.all(fx[k.ravel() > 0, :] > 0) and np.all(fy[:, a.ravel() > 0] >= 0)  # ISO: kappa>0 drives, alpha>0 left


def test_camber_thrust_sign_and_mirror():
    mf = replace(SIMPLE, pVy3=0.25, pDy3=3.0)
    gamma = 0.05  # top leaning to +y (left)
    assert f(tyre.pure_lateral(mf, FZ, 0.0, gamma)) == pytest.approx(FZ * 0.25 * gamma, rel=1e-12)  # towards the lean
    assert f(tyre.pure_lateral(mf, FZ, 0.0, -gamma)) < 0
    # camber lowers the peak: mu_y (1 - pDy3 gamma^2)
    a_peak = math.tan(math.pi / (2 * 1.3)) / BY
    peak = max(f(tyre.pure_lateral(replace(mf, pVy3=0.0), FZ, math.atan(a), gamma))
               for a in np.linspace(0.5, 1.5, 201) * a_peak)
    assert peak == pytest.approx(1000.0 * (1 - 3.0 * gamma**2), rel=1e-4)
    # mirror image: Fy(-alpha, -gamma) = -Fy(alpha, gamma)
    a = np.linspace(-0.3, 0.3, 13)
    lat = lambda *x: tyre.pure_lateral(mf, *x)  # noqa: E731
    np.testing.assert_allclose(grid(lat, FZ, -a, -gamma), -grid(lat, FZ, a, gamma), atol=1e-9)


def test_combined_slip_reduces_both_forces(car):
    for mf in (SIMPLE, car.tyre):
        k = np.linspace(-0.4, 0.4, 81)[:, None]
        a = np.linspace(-0.3, 0.3, 61)[None, :]
        fx, fy = grid(lambda *x: tyre.magic_formula(mf, *x), 700.0, k, a, 0.0)
        fx0 = grid(lambda *x: tyre.pure_longitudinal(mf, *x), 700.0, k, 0.0) * np.ones_like(a)
        fy0 = grid(lambda *x: tyre.pure_lateral(mf, *x), 700.0, a, 0.0) * np.ones_like(k)
        both = (np.abs(k) > 1e-9) & (np.abs(a) > 1e-9)
        assert np.all(np.abs(fx[both]) < np.abs(fx0[both]))
        assert np.all(np.abs(fy[both]) < np.abs(fy0[both]))
        # no reduction in pure slip
        np.testing.assert_allclose(fx[:, 30], fx0[:, 30], rtol=1e-12)
        np.testing.assert_allclose(fy[40, :], fy0[40, :], rtol=1e-12)
    # hand value of the weight: rBx2 = 0, rCx1 = 1: G_xa = cos(atan(rBx1 tan(alpha))); at tan(alpha) = 0.1: cos(pi/4)
    g_xa, g_yk = tyre.combined_weights(SIMPLE, FZ, 0.3, math.atan(0.1), 0.0)
    assert f(g_xa) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert f(g_yk) == pytest.approx(math.cos(math.atan(3.0)), rel=1e-12)


@pytest.mark.slow
def test_combined_resultant_stays_near_the_peak(car):
    """The cosine weights of 4.E50-4.E57 are not a friction circle: |(Fx, Fy)| may exceed mu Fz slightly.

    Measured bounds (the skidpad test relies on the first): the load-insensitive tyre of
    `conftest.ideal_car` exceeds mu Fz by at most 1.2e-4 at any load (near kappa = -0.24, alpha = 0.02);
    the project's tyre (with pDx1 = pDy1) by 0.6 % at 150 N, less at higher loads.
    """
    from conftest import ideal_car

    mu = 1.6
    k = np.linspace(-1.0, 1.0, 401)[:, None]
    a = np.linspace(-0.8, 0.8, 321)[None, :]
    for mf, bound in ((ideal_car(car, mu).tyre, 2e-4), (replace(car.tyre, pDx1=mu, pDy1=mu, pDx2=0.0, pDy2=0.0), 1e-2)):
        for fz in (150.0, 700.0, 1500.0):
            fx, fy = grid(lambda *x: tyre.magic_formula(mf, *x), fz, k, a, 0.0)
            assert np.max(np.hypot(fx, fy)) <= mu * fz * (1 + bound)
            assert np.max(np.abs(fy)) <= mu * fz * (1 + 1e-12) and np.max(np.abs(fx)) <= mu * fz * (1 + 1e-12)


def test_load_sensitivity():
    mf = replace(SIMPLE, pDx2=-0.1, pDy2=-0.12)
    k = np.linspace(0.0, 1.0, 4001)
    a = np.linspace(0.0, 1.0, 4001)
    mus_x = [np.max(grid(lambda *x: tyre.pure_longitudinal(mf, *x), fz, k, 0.0)) / fz for fz in (500.0, 1000.0, 2000.0)]
    mus_y = [np.max(grid(lambda *x: tyre.pure_lateral(mf, *x), fz, a, 0.0)) / fz for fz in (500.0, 1000.0, 2000.0)]
    np.testing.assert_allclose(mus_x, [1.2 + 0.05, 1.2, 1.2 - 0.1], rtol=1e-6)  # (pDx1 + pDx2 dfz)
    np.testing.assert_allclose(mus_y, [1.0 + 0.06, 1.0, 1.0 - 0.12], rtol=1e-6)
    np.testing.assert_allclose([f(v) for v in tyre.peak_friction(mf, 2000.0)], (1.1, 0.88), rtol=1e-12)


def test_smooth_positive_error_bound():
    eps = 5.0
    x = np.concatenate([np.linspace(-1000.0, 1000.0, 20001), [0.0]])
    y = grid(tyre.smooth_positive, x, eps)
    err = y - np.maximum(x, 0.0)
    assert np.all(y > 0) and np.all(err > 0)
    assert np.max(err) == pytest.approx(eps / 2, rel=1e-12)  # at x = 0
    nz = np.abs(x) > 0
    assert np.all(err[nz] <= eps**2 / (4 * np.abs(x[nz])) * (1 + 1e-12))
    big = np.abs(x) > 100 * eps  # and the bound is tight far from zero
    np.testing.assert_allclose(err[big], eps**2 / (4 * np.abs(x[big])), rtol=1e-3)


def test_slip_signs():
    k, a = tyre.slips(10.0, -1.0, 11.0 / 0.25, 0.25)
    assert f(k) == pytest.approx(0.1) and f(a) == pytest.approx(math.atan(0.1))


def test_symbolic_equals_numeric(car):
    rng = np.random.default_rng(0)
    fz, k, a, g = (ca.SX.sym(n) for n in ("fz", "k", "a", "g"))
    fx, fy = tyre.magic_formula(car.tyre, fz, k, a, g)
    fn = ca.Function("mf", [fz, k, a, g], [fx, fy])
    for _ in range(20):
        args = (rng.uniform(100, 2000), rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4), rng.uniform(-0.05, 0.05))
        sym = [float(v) for v in fn(*args)]
        num = tyre.magic_formula(car.tyre, *args)
        np.testing.assert_allclose(sym, [float(num[0]), float(num[1])], rtol=1e-13, atol=1e-10)
