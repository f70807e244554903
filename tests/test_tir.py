"""TYDEX .tir property files (mltp.config.tir) and the full Magic Formula (mltp.vehicle.tyre):
the forces against the published equations written out term by term below (Pacejka, Tire and
Vehicle Dynamics, 3rd ed., sec. 4.3.2, eqs. 4.E1-4.E67 for MF 6.1; the 2nd ed.'s for MF 5.2),
hand-checkable properties, the files' angle convention and tyre side, the YAML block as the same
model, and the `mltp tyre` commands. The two test files are self-authored (tests/data)."""
from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from mltp.cli import app
from mltp.config import InputError, load_car, load_run
from mltp.config.tir import read_tir
from mltp.vehicle import tyre
from mltp.vehicle.tyre_curves import COLUMNS, forces

DATA = Path(__file__).parent / "data"
MF61 = DATA / "mltp_mf61.tir"
MF52 = DATA / "mltp_mf52.tir"
ROOT = Path(__file__).resolve().parents[1]


def reference(m, fz, kappa, alpha, gamma):
    """(Fx, Fy) of the book's equations in the file's own angles, every term written out."""
    sgn = np.sign
    fz0 = m.Fz0 * m.LFZO
    dfz = (fz - fz0) / fz0
    dpi = (m.p - m.p0) / m.p0 if m.p0 > 0 else 0.0
    ta = np.tan(alpha)
    v61 = m.version == "61"
    gx = gamma if v61 else gamma * m.LGAX
    gy = np.sin(gamma) if v61 else gamma * m.LGAY
    lmux_d = 10 * m.LMUX / (1 + 9 * m.LMUX)  # digressive LMU' (4.E8), 6.1 only
    lmuy_d = 10 * m.LMUY / (1 + 9 * m.LMUY)
    # longitudinal
    shx = (m.pHx1 + m.pHx2 * dfz) * m.LHX
    kx = kappa + shx
    cx = m.pCx1 * m.LCX
    mux = (m.pDx1 + m.pDx2 * dfz) * (1 + m.ppx3 * dpi + m.ppx4 * dpi ** 2) * (1 - m.pDx3 * gx ** 2) * m.LMUX
    dx = mux * fz
    ex = np.minimum((m.pEx1 + m.pEx2 * dfz + m.pEx3 * dfz ** 2) * (1 - m.pEx4 * sgn(kx)) * m.LEX, 1.0)
    kxk = fz * (m.pKx1 + m.pKx2 * dfz) * np.exp(m.pKx3 * dfz) * (1 + m.ppx1 * dpi + m.ppx2 * dpi ** 2) * m.LKX
    bx = kxk / (cx * dx)
    svx = fz * (m.pVx1 + m.pVx2 * dfz) * m.LVX * (lmux_d if v61 else m.LMUX)
    fx0 = dx * np.sin(cx * np.arctan(bx * kx - ex * (bx * kx - np.arctan(bx * kx)))) + svx
    # lateral
    muy = (m.pDy1 + m.pDy2 * dfz) * (1 + m.ppy3 * dpi + m.ppy4 * dpi ** 2) * (1 - m.pDy3 * gy ** 2) * m.LMUY
    dy = muy * fz
    cy = m.pCy1 * m.LCY
    kya = m.pKy1 * fz0 * (1 + m.ppy1 * dpi) * (1 - m.pKy3 * abs(gy)) * np.sin(
        m.pKy4 * np.arctan(fz / ((m.pKy2 + m.pKy5 * gy ** 2) * (1 + m.ppy2 * dpi) * fz0))) * m.LKY
    if v61:
        svyg = fz * (m.pVy3 + m.pVy4 * dfz) * gy * m.LKYC * lmuy_d
        svy = fz * (m.pVy1 + m.pVy2 * dfz) * m.LVY * lmuy_d + svyg
        kyg0 = fz * (m.pKy6 + m.pKy7 * dfz) * (1 + m.ppy5 * dpi) * m.LKYC
        shy = (m.pHy1 + m.pHy2 * dfz) * m.LHY + (kyg0 * gy - svyg) / kya
        ay = ta + shy
        ey = (m.pEy1 + m.pEy2 * dfz) * (1 + m.pEy5 * gy ** 2 - (m.pEy3 + m.pEy4 * gy) * sgn(ay)) * m.LEY
    else:
        svy = fz * ((m.pVy1 + m.pVy2 * dfz) * m.LVY + (m.pVy3 + m.pVy4 * dfz) * gy) * m.LMUY
        shy = (m.pHy1 + m.pHy2 * dfz) * m.LHY + m.pHy3 * gy
        ay = ta + shy
        ey = (m.pEy1 + m.pEy2 * dfz) * (1 - (m.pEy3 + m.pEy4 * gy) * sgn(ay)) * m.LEY
    ey = np.minimum(ey, 1.0)
    by = kya / (cy * dy)
    fy0 = dy * np.sin(cy * np.arctan(by * ay - ey * (by * ay - np.arctan(by * ay)))) + svy
    # combined
    shxa = m.rHx1
    bxa = (m.rBx1 + m.rBx3 * gy ** 2) * np.cos(np.arctan(m.rBx2 * kappa)) * m.LXAL
    exa = min(m.rEx1 + m.rEx2 * dfz, 1.0) if np.isscalar(dfz) else np.minimum(m.rEx1 + m.rEx2 * dfz, 1.0)

    def g(b, c, e, x):
        return np.cos(c * np.arctan(b * x - e * (b * x - np.arctan(b * x))))

    gxa = g(bxa, m.rCx1, exa, ta + shxa) / g(bxa, m.rCx1, exa, shxa)
    shyk = m.rHy1 + m.rHy2 * dfz
    byk = (m.rBy1 + m.rBy4 * gy ** 2) * np.cos(np.arctan(m.rBy2 * (ta - m.rBy3))) * m.LYKA
    eyk = np.minimum(m.rEy1 + m.rEy2 * dfz, 1.0)
    gyk = g(byk, m.rCy1, eyk, kappa + shyk) / g(byk, m.rCy1, eyk, shyk)
    dvyk = muy * fz * (m.rVy1 + m.rVy2 * dfz + m.rVy3 * gy) * np.cos(np.arctan(m.rVy4 * ta))
    svyk = dvyk * np.sin(m.rVy5 * np.arctan(m.rVy6 * kappa)) * m.LVYKA
    return gxa * fx0, gyk * fy0 + svyk


def sample(mf, n=400, seed=1):
    rng = np.random.default_rng(seed)
    return (rng.uniform(0.2, 2.5, n) * mf.Fz0, rng.uniform(-0.4, 0.4, n), rng.uniform(-0.3, 0.3, n),
            rng.uniform(-0.08, 0.08, n))


@pytest.mark.parametrize("path", [MF61, MF52])
def test_forces_equal_the_published_equations(path, monkeypatch):
    """With the NLP's smoothing of sgn() and |gamma| made negligible, the model is the book's
    equations to rounding; `test_smoothing_error` bounds what the smoothing changes."""
    monkeypatch.setattr(tyre, "SIGN_SHARE", 1e-13)
    monkeypatch.setattr(tyre, "ABS_CAMBER_EPS", 1e-13)
    mf = read_tir(path)
    fz, k, a, g = sample(mf)
    fx, fy = forces(mf, fz, k, a, g)
    sign = -1.0 if mf.iso_angles else 1.0
    fx_ref, fy_ref = reference(mf, fz, k, sign * a, sign * g)
    np.testing.assert_allclose(fx, fx_ref, rtol=1e-9, atol=1e-6 * mf.Fz0)
    np.testing.assert_allclose(fy, fy_ref, rtol=1e-9, atol=1e-6 * mf.Fz0)


def test_smoothing_error():
    """The smoothed sgn(alpha_y) and |gamma| change the forces by less than 1e-4 of the load
    beyond ten smoothing widths of zero, and nowhere by more than 1 % of it."""
    mf = read_tir(MF61)
    fz, k, a, g = sample(mf, 4000)
    fx, fy = forces(mf, fz, k, a, g)
    fx_ref, fy_ref = reference(mf, fz, k, -a, -g)
    err = np.maximum(np.abs(fx - fx_ref), np.abs(fy - fy_ref)) / fz
    far = (np.abs(a) > 0.05) & (np.abs(g) > 10 * tyre.ABS_CAMBER_EPS)
    assert np.max(err[far]) < 1e-4 and np.max(err) < 1e-2


def test_reading_the_files():
    m61, m52 = read_tir(MF61), read_tir(MF52)
    assert (m61.version, m61.Fz0, m61.p, m61.p0, m61.side) == ("61", 4000.0, 200000.0, 180000.0, "left")
    assert m61.iso_angles and m61.pKy1 == -15.6 and m61.pEy5 == 90.0 and m61.LFZO == 1.05 and m61.rVy6 == 22.0
    # kilonewton FNOMIN to N; the [SHAPE] table and [ALIGNING_COEFFICIENTS] are read past
    assert (m52.version, m52.side, m52.iso_angles) == ("52", "symmetric", False) and m52.Fz0 == pytest.approx(900.0)
    assert m52.pHy3 == 0.02 and m52.LGAY == 1.1 and m52.pKy4 == 2.0  # MF 5.2: sin(2 atan(...))
    assert read_tir(MF61, inflation_pressure=150000.0).p == 150000.0


def test_our_angles_whatever_the_file():
    """Both files in our convention: Fy has the sign of alpha, camber thrust pushes towards the lean."""
    for mf in (read_tir(MF61), read_tir(MF52)):
        fz = np.full(2, mf.Fz0)
        fy = forces(mf, fz, np.zeros(2), np.array([0.03, -0.03]), np.zeros(2))[1]
        assert fy[0] > 0 > fy[1]
        thrust = forces(mf, fz, np.zeros(2), np.zeros(2), np.array([0.05, -0.05]))[1]
        assert thrust[0] - thrust[1] > 0
        assert float(tyre.peak_friction(mf, mf.Fz0)[1]) > 0


def test_iso_file_is_the_mirror_of_the_book_file():
    """A book-convention tyre and the same tyre written with ISO angles (odd coefficients negated)
    give the same forces once read."""
    book = replace(read_tir(MF52), pHy1=0.0, pHy2=0.0, pVy1=0.0, pVy2=0.0, rBy3=0.0, rHy1=0.0, rVy1=0.0, rVy2=0.0)
    iso = replace(book, pKy1=-book.pKy1, pVy3=-book.pVy3, pVy4=-book.pVy4, pEy3=-book.pEy3, rVy3=-book.rVy3,
                  rHx1=-book.rHx1, iso_angles=True)
    fz, k, a, g = sample(book)
    for x, y in zip(forces(book, fz, k, a, g), forces(iso, fz, k, a, g)):
        np.testing.assert_allclose(y, x, rtol=1e-12, atol=1e-9)


def test_hand_values_of_mf61():
    mf = read_tir(MF61)
    fz0 = mf.Fz0 * mf.LFZO
    dpi = (mf.p - mf.p0) / mf.p0
    # slip stiffness at the nominal load (dfz = 0): pKx1 (1 + ppx1 dpi + ppx2 dpi^2) LKX Fz0, the slope at kappa = -S_Hx
    shx = mf.pHx1 * mf.LHX
    h = 1e-7
    slope = (tyre.pure_longitudinal(mf, fz0, -shx + h, 0.0) - tyre.pure_longitudinal(mf, fz0, -shx - h, 0.0)) / (2 * h)
    assert float(slope) == pytest.approx(fz0 * mf.pKx1 * (1 + mf.ppx1 * dpi + mf.ppx2 * dpi ** 2) * mf.LKX, rel=1e-6)
    # at zero camber and alpha_y = 0 the lateral force is the vertical shift alone
    s_h = mf.pHy1 * mf.LHY
    lmuy = 10 * mf.LMUY / (1 + 9 * mf.LMUY)
    fy_at_shift = float(tyre.pure_lateral(mf, fz0, math.atan(s_h), 0.0))  # our alpha = -(file's)
    assert fy_at_shift == pytest.approx(fz0 * mf.pVy1 * mf.LVY * lmuy, rel=1e-9)
    # the peak of the pure lateral force is |D_y| + S_Vy
    mu = (mf.pDy1 * (1 + mf.ppy3 * dpi + mf.ppy4 * dpi ** 2)) * mf.LMUY
    alphas = np.linspace(-0.5, 0.0, 20001)
    fy = forces(mf, np.full_like(alphas, fz0), np.zeros_like(alphas), alphas, np.zeros_like(alphas))[1]
    assert np.max(np.abs(fy)) == pytest.approx(mu * fz0 - fz0 * mf.pVy1 * mf.LVY * lmuy, rel=1e-6)


def test_yaml_block_is_mf52_with_the_other_coefficients_zero(tmp_path):
    """The car file's block is the .tir model of the same coefficients, at the slip angle itself
    where the book takes its tangent: F_yaml(kappa, alpha) = F_tir(kappa, atan(alpha))."""
    car = load_car(ROOT / "cars" / "fsae.yaml")
    doc = yaml.safe_load((ROOT / "cars" / "fsae.yaml").read_text())["tyre"]
    lines = ["[MODEL]", "FITTYP = 52", "[VERTICAL]", f"FNOMIN = {doc['Fz0_N']}", "[COEFFICIENTS]"]
    for block in ("longitudinal", "lateral", "combined"):
        lines += [f"{k.upper()} = {v}" for k, v in doc[block].items()]
    tir = tmp_path / "fsae.tir"
    tir.write_text("\n".join(lines) + "\n")
    from_file = read_tir(tir)
    fz, k, a, g = sample(car.tyre)
    assert not car.tyre.slip_tangent and from_file.slip_tangent
    for x, y in zip(forces(car.tyre, fz, k, a, g), forces(from_file, fz, k, np.arctan(a), g)):
        np.testing.assert_allclose(y, x, rtol=1e-13, atol=1e-9)
    assert not np.allclose(forces(car.tyre, fz, k, a, g)[1], forces(from_file, fz, k, a, g)[1])


def test_tyre_side_mirrors_on_the_other_side():
    mf = read_tir(MF61)
    fz, k, a, g = sample(mf, 50)
    args = [v.reshape(-1, 1) for v in (fz, k, a, g)]
    left = np.hstack([np.asarray(v) for v in tyre.wheel_forces(mf, *args, left=True)])
    right = np.hstack([np.asarray(v) for v in tyre.wheel_forces(mf, *args, left=False)])
    mirrored = np.hstack([np.asarray(v) for v in tyre.magic_formula(mf, args[0], args[1], -args[2], -args[3])])
    np.testing.assert_allclose(right[:, 0], mirrored[:, 0], rtol=1e-14)
    np.testing.assert_allclose(right[:, 1], -mirrored[:, 1], rtol=1e-14)
    assert not np.allclose(left, right)
    sym = replace(mf, side="symmetric")
    np.testing.assert_allclose(np.hstack([np.asarray(v) for v in tyre.wheel_forces(sym, *args, left=False)]), left)


@pytest.mark.parametrize("text, key", [
    ("[MODEL]\nFITTYP = 61\n", "VERTICAL.FNOMIN"),
    ("[MODEL]\nFITTYP = 5\n[VERTICAL]\nFNOMIN = 4000\n", "MODEL.FITTYP"),
    ("[UNITS]\nANGLE = 'degrees'\n[MODEL]\nFITTYP = 61\n[VERTICAL]\nFNOMIN = 4000\n", "UNITS.ANGLE"),
    ("[UNITS]\nFORCE = 'dyne'\n[MODEL]\nFITTYP = 61\n[VERTICAL]\nFNOMIN = 4000\n", "UNITS.FORCE"),
    ("[MODEL]\nFITTYP = 61\n[VERTICAL]\nFNOMIN = 4000\n[LATERAL_COEFFICIENTS]\nPKY1 = abc\n", "LATERAL_COEFFICIENTS.PKY1"),
    ("[MODEL]\nFITTYP = 61\n[VERTICAL]\nFNOMIN = 4000\n[LATERAL_COEFFICIENTS]\nPKY1 = 0\n", "LATERAL_COEFFICIENTS.PKY1"),
])
def test_bad_files_name_the_key(tmp_path, text, key):
    path = tmp_path / "bad.tir"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        read_tir(path)
    assert any(p.key == key and p.source == str(path) for p in info.value.problems), str(info.value)


def _car_with_tir(tmp_path, tir: str) -> Path:
    car = yaml.safe_load((ROOT / "cars" / "fsae.yaml").read_text())
    car["tyre"] = {"tir": tir}
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(car))
    return path


@pytest.mark.slow
def test_car_with_a_tir_file_solves_a_closed_lap(tmp_path):
    (tmp_path / "tyres").mkdir()
    (tmp_path / "tyres" / "mf52.tir").write_text(MF52.read_text())
    car = _car_with_tir(tmp_path, "tyres/mf52.tir")
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump({"car": "car.yaml", "track": str(ROOT / "tracks" / "skidpad.yaml"), "model": "dt",
                                   "mesh": {"nodes": 40, "placement": "uniform"}}))
    loaded = load_run(run)
    assert loaded.car.tyre == read_tir(MF52)
    assert Path(loaded.resolved["car"]["tyre"]["tir"]).is_absolute()
    result = CliRunner().invoke(app, ["solve", str(run), "--out", str(tmp_path / "r.h5"), "--quiet"])
    assert result.exit_code == 0, result.output
    with h5py.File(tmp_path / "r.h5") as f:
        stored = yaml.safe_load(f.attrs["config_yaml"])["car"]["tyre"]
    assert stored["tir"] == str((tmp_path / "tyres" / "mf52.tir").resolve()) and car.is_file()


def test_car_with_a_missing_tir_file_is_an_input_error(tmp_path):
    car = _car_with_tir(tmp_path, "nowhere.tir")
    result = CliRunner().invoke(app, ["tyre", "plot", str(car), "-o", str(tmp_path / "t.png")])
    assert result.exit_code == 2 and "tyre.tir" in result.output and "nowhere.tir" in result.output
    assert not (tmp_path / "t.png").exists()


def test_tyre_curves_command(tmp_path):
    out = tmp_path / "curves.csv"
    result = CliRunner().invoke(app, ["tyre", "curves", str(MF61), "--out", str(out), "--loads", "2000,4000",
                                      "--cambers", "0,0.03", "--slip-ratios", "-0.1:0.1:5", "--slip-angles", "-0.1,0.05"])
    assert result.exit_code == 0, result.output
    with out.open() as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == COLUMNS == ("fz_N", "camber_rad", "slip_ratio", "slip_angle_rad", "fx_N", "fy_N")
    data = np.array(rows[1:], float)
    assert data.shape == (2 * 2 * 5 * 2, 6)
    fx, fy = forces(read_tir(MF61), data[:, 0], data[:, 2], data[:, 3], data[:, 1])
    np.testing.assert_allclose(data[:, 4], fx, rtol=1e-9)
    np.testing.assert_allclose(data[:, 5], fy, rtol=1e-9)
    assert set(np.round(data[:, 2], 12)) == {-0.1, -0.05, 0.0, 0.05, 0.1}
    bad = CliRunner().invoke(app, ["tyre", "curves", str(MF61), "--out", str(out), "--loads", "-5"])
    assert bad.exit_code == 2 and "--loads" in bad.output


@pytest.mark.slow
def test_tyre_plot_command(tmp_path):
    out = tmp_path / "tyre.png"
    result = CliRunner().invoke(app, ["tyre", "plot", str(MF61), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from_car = CliRunner().invoke(app, ["tyre", "plot", str(ROOT / "cars" / "fsae.yaml"), "-o", str(out)])
    assert from_car.exit_code == 0, from_car.output
