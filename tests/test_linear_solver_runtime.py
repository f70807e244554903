"""The process settings of `mltp.ocp.linear_solver_runtime`, applied by the first solve of a process."""
import os
import subprocess
import sys

import pytest

from mltp.ocp.linear_solver_runtime import casadi_openblas

SOLVE_ONE = """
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
before = casadi_openblas().openblas_get_num_threads()
out = Solver(problem, SolverSettings(), jac_g=jac_g, hess_lag=hess_lag).solve(np.zeros(2), np.zeros(0))
assert out.converged
print(before, casadi_openblas().openblas_get_num_threads(), tune_process()["malloc_keeps_memory"])
"""


def _run(env_extra: dict) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MALLOC_MMAP_MAX_")}
    env.update(env_extra)
    done = subprocess.run([sys.executable, "-c", SOLVE_ONE], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


@pytest.mark.skipif(casadi_openblas() is None or not sys.platform.startswith("linux"),
                    reason="casadi without its own OpenBLAS, or not glibc")
def test_the_first_solve_puts_casadis_openblas_on_one_thread_and_keeps_freed_memory_unless_the_user_chose():
    """OpenBLAS starts with a thread per core (2 here); after the first solve MUMPS's BLAS runs on one
    and malloc keeps freed memory. A user's OPENBLAS_NUM_THREADS and MALLOC_MMAP_MAX_ are kept."""
    before, after, malloc = _run({})
    assert int(before) == min(os.cpu_count(), 16) and int(after) == 1 and malloc == "True"
    _, after, malloc = _run({"OPENBLAS_NUM_THREADS": "2", "MALLOC_MMAP_MAX_": "65536"})
    assert int(after) == 2 and malloc == "False"
