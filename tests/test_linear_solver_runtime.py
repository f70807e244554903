"""The process settings of `mltp.ocp.linear_solver_runtime` (malloc keeps freed memory, casadi's
OpenBLAS on one thread), applied by the first solve of a process."""
import os
import subprocess
import sys

import pytest

SOLVE_THEN_ALLOCATE = """
import resource
import casadi as ca, numpy as np
from types import SimpleNamespace
from mltp.ocp.linear_solver_runtime import casadi_openblas, tune_process
from mltp.ocp.settings import SolverSettings
from mltp.ocp.solver import Solver
x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 0)
lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", 1)
f, g = ca.sumsqr(x), x[0] + x[1]
jac_g = ca.Function("nlp_jac_g", [x, p], [g, ca.jacobian(g, x)], ["x", "p"], ["g", "jac_g_x"])
hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(ca.hessian(lam_f * f + lam_g.T @ g, x)[0])],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
problem = SimpleNamespace(nlp={"x": x, "p": p, "f": f, "g": g}, lbw=-np.inf * np.ones(2), ubw=np.inf * np.ones(2),
                          lbg=np.ones(1), ubg=np.ones(1))
assert Solver(problem, SolverSettings(), jac_g=jac_g, hess_lag=hess_lag).solve(np.zeros(2), np.zeros(0)).converged
getattr(np, "_core", getattr(np, "core", None)).multiarray._set_madvise_hugepage(False)  # count 4 KiB pages
a = np.ones(25_000_000)  # 200 MB, written
del a
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
b = np.ones(25_000_000)
blas = casadi_openblas()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, tune_process()["malloc_keeps_memory"],
      blas.openblas_get_num_threads() if blas is not None else None)
"""


def _run(env_extra: dict) -> tuple[int, str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("MALLOC_MMAP_MAX_", "OPENBLAS_NUM_THREADS")}
    env.update(env_extra)
    done = subprocess.run([sys.executable, "-c", SOLVE_THEN_ALLOCATE], env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    faults, applied, threads = done.stdout.split()
    return int(faults), applied, threads


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_after_the_first_solve_a_freed_large_array_is_reused_without_new_page_faults():
    """After a solve, 200 MB freed and allocated again come back from the heap (no page is faulted
    in anew, where a fresh mapping faults all 48,828 pages); a user's own MALLOC_MMAP_MAX_ is kept,
    and then the second allocation faults its pages in again."""
    faults, applied, _ = _run({})
    assert applied == "True" and faults < 1_000
    faults, applied, _ = _run({"MALLOC_MMAP_MAX_": "65536"})
    assert applied == "False" and faults > 40_000


def test_after_the_first_solve_casadis_openblas_runs_on_one_thread_unless_the_user_said_otherwise():
    """casadi's own OpenBLAS (MUMPS's BLAS) starts with a thread per core; after a solve it has one,
    and a user's OPENBLAS_NUM_THREADS is kept."""
    _, _, threads = _run({})
    if threads == "None":
        pytest.skip("this casadi has no OpenBLAS of its own")
    assert threads == "1"
    _, _, threads = _run({"OPENBLAS_NUM_THREADS": "2"})
    assert threads == "2"
