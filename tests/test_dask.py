"""A sweep through a real Dask cluster: `dask scheduler` and `dask worker` started on 127.0.0.1."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).parent / "dask"


def _address(proc: subprocess.Popen, timeout: float = 60.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line and proc.poll() is not None:
            break
        found = re.search(r"Scheduler at:\s*(tcp://[\d.]+:\d+)", line)
        if found:
            return found.group(1)
    raise RuntimeError("dask scheduler did not report its address")


def _stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    exe = str(DASK) if DASK.exists() else shutil.which("dask")
    if exe is None:
        pytest.skip("the `dask` executable (dask[distributed]) is not installed")
    log = tmp_path_factory.mktemp("dask")
    scheduler = subprocess.Popen([exe, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                                 stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, cwd=log)
    worker = None
    try:
        address = _address(scheduler)
        worker = subprocess.Popen([exe, "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                                   "--no-dashboard", "--memory-limit", "0", "--local-directory", str(log)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:
        if worker is not None:
            _stop(worker)
        _stop(scheduler)


@pytest.mark.slow
def test_sweep_on_dask(cluster, tmp_path):
    from typer.testing import CliRunner

    from mltp.cli import app

    result = CliRunner().invoke(app, ["sweep", str(ROOT / "configs" / "demo.yaml"), "--set",
                                      "car.brakes.balance=0.58,0.62", "--nodes", "40", "-o", str(tmp_path),
                                      "--scheduler", cluster])
    assert result.exit_code == 0, result.output
    files = sorted(tmp_path.glob("brakes.balance=*.h5"))
    assert [f.name for f in files] == ["brakes.balance=0.58.h5", "brakes.balance=0.62.h5"]
    lines = (tmp_path / "summary.csv").read_text().splitlines()
    assert len(lines) == 3 and all(",converged," in line for line in lines[1:])
