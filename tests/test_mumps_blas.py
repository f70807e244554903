"""MUMPS's dense kernels on scipy's OpenBLAS (`mltp.ocp.mumps_blas`): after the first solve of a
process they run through the shim, and the solve's answer is the closed-form one either way."""
import os
import subprocess
import sys

import pytest

#: min |x - c|^2 subject to A x = b with a dense A (40 x 120): MUMPS factorizes a dense 160 x 160 front
DENSE_KKT_SOLVE = """
import casadi as ca, numpy as np
from types import SimpleNamespace
from mltp.ocp import mumps_blas
from mltp.ocp.linear_solver_runtime import tune_process
from mltp.ocp.settings import SolverSettings
from mltp.ocp.solver import Solver
rng = np.random.default_rng(7)
A, b, c = rng.normal(size=(40, 120)), rng.normal(size=40), rng.normal(size=120)
x, p = ca.SX.sym("x", 120), ca.SX.sym("p", 0)
lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", 40)
f, g = ca.sumsqr(x - c), ca.DM(A) @ x
jac_g = ca.Function("nlp_jac_g", [x, p], [g, ca.jacobian(g, x)], ["x", "p"], ["g", "jac_g_x"])
hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(ca.hessian(lam_f * f + lam_g.T @ g, x)[0])],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
problem = SimpleNamespace(nlp={"x": x, "p": p, "f": f, "g": g}, lbw=-np.inf * np.ones(120), ubw=np.inf * np.ones(120),
                          lbg=b, ubg=b)
out = Solver(problem, SolverSettings(tol=1e-10), jac_g=jac_g, hess_lag=hess_lag).solve(np.zeros(120), np.zeros(0))
exact = c - A.T @ np.linalg.solve(A @ A.T, A @ c - b)
print(out.converged, np.abs(out.w - exact).max(), tune_process()["mumps_blas"], mumps_blas.calls())
"""


def _run(env_extra: dict) -> tuple[str, float, str, str]:
    env = {k: v for k, v in os.environ.items() if k != "MLTP_MUMPS_BLAS"}
    env.update(env_extra)
    done = subprocess.run([sys.executable, "-c", DENSE_KKT_SOLVE], env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    converged, error, core, calls = done.stdout.split()
    return converged, float(error), core, calls


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the shim is an ELF shared object")
def test_mumps_factorizes_with_scipys_openblas_and_gets_the_closed_form_answer():
    """The shim forwards MUMPS's calls (counted) and the solution is exact; MLTP_MUMPS_BLAS=casadi
    keeps casadi's OpenBLAS (no routing, nothing counted) and gets the same answer."""
    converged, error, core, calls = _run({})
    if core == "None":
        pytest.skip("nothing routed here (no C compiler, or a scipy without a bundled OpenBLAS)")
    assert converged == "True" and error < 1e-8
    assert int(calls) > 0
    converged, error, core, calls = _run({"MLTP_MUMPS_BLAS": "casadi"})
    assert converged == "True" and error < 1e-8
    assert core == "None" and calls == "None"


def test_the_shim_forwards_each_routine_with_its_hidden_character_lengths():
    from mltp.ocp.mumps_blas import ROUTINES, shim_source
    source = shim_source()
    for name, signature in ROUTINES.items():
        n_args = len(signature.split(","))
        forward = f"scipy_{name}_(" + ", ".join(f"a{i}" for i in range(n_args)) + ");"
        assert forward in source and f"void {name}_(" in source
        assert signature.count("size_t") == signature.count("char*")
