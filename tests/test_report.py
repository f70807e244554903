"""The HTML report: self-contained, references every figure, holds the summary and solver statistics."""
from __future__ import annotations

import base64
import csv
import shutil
from pathlib import Path

import h5py
import pytest

from mltp.results.report import write_report

ROOT = Path(__file__).resolve().parents[1]
IMG = '<img src="data:image/png;base64,'
RESULT_FIGURES = 7  # track_map, track_map_zoom, velocities, inputs, tyre_loads, gg, friction


@pytest.fixture(scope="module")
def solved(demo60) -> Path:
    return demo60


@pytest.fixture(scope="module")
def sweep_dir(solved) -> Path:
    """A sweep folder of two runs (copies of the solve, the second slower) with its summary.csv."""
    folder = solved.parent / "sweep"
    folder.mkdir()
    rows = []
    for i, balance in enumerate((0.55, 0.65)):
        path = folder / f"case_{i:03d}.h5"
        shutil.copy(solved, path)
        with h5py.File(path, "r+") as f:
            f["dt"].attrs["lap_time_s"] = f["dt"].attrs["lap_time_s"] + 0.1 * i
            rows.append({"file": str(path), "track": "short", "model": "dt", "status": "converged",
                         "lap_time_s": float(f["dt"].attrs["lap_time_s"]), "car.brakes.balance": balance})
    with open(folder / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return folder


@pytest.mark.slow
def test_report_of_files_and_a_sweep(solved, sweep_dir, tmp_path):
    out = write_report([solved, sweep_dir], tmp_path / "out" / "report.html")
    assert out == tmp_path / "out" / "report.html"
    page = out.read_text(encoding="utf-8")
    # result figures of the file, the sweep line plot, and the figures of the sweep's fastest run
    assert page.count(IMG) == RESULT_FIGURES + 1 + RESULT_FIGURES
    for chunk in page.split(IMG)[1:]:
        assert base64.b64decode(chunk.split('"', 1)[0]).startswith(b"\x89PNG\r\n\x1a\n")
    assert 'alt="sweep_car_brakes_balance"' in page
    assert "fastest converged run, case_000.h5" in page
    for text in ("short.h5", "case_001.h5", "converged", "radau-3", "mumps", "time_nlp_jac_g_s",
                 "ipopt_version", "mltp FSAE reference car"):
        assert text in page, text
    assert "src=\"http" not in page and "src=\"file" not in page  # self-contained
    assert [p.name for p in out.parent.iterdir()] == ["report.html"]  # no temporary file left behind


@pytest.mark.slow
def test_sweep_without_summary_csv_has_no_sweep_figures(sweep_dir, tmp_path):
    folder = tmp_path / "plain"
    folder.mkdir()
    shutil.copy(sweep_dir / "case_001.h5", folder / "only.h5")
    page = write_report([folder], tmp_path / "report.html").read_text(encoding="utf-8")
    assert page.count(IMG) == RESULT_FIGURES
    assert 'alt="sweep_' not in page and "Sweep over" not in page
    assert "<h3>Figures of only.h5</h3>" in page


def test_bad_inputs(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.h5"):
        write_report([tmp_path / "missing.h5"], tmp_path / "r.html")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no \\*.h5"):
        write_report([tmp_path / "empty"], tmp_path / "r.html")
    assert not (tmp_path / "r.html").exists()
