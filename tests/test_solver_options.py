"""IPOPT's options as `mltp.ocp.solver.ipopt_options` builds them from the settings, and the start
they give."""
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from mltp.ocp.settings import SolverSettings
from mltp.ocp.solver import Solver, ipopt_options


def test_mumps_gets_the_qamd_ordering_and_a_raised_pivot_tolerance_that_a_config_can_override():
    opts = ipopt_options(SolverSettings(), "cold")
    assert opts["ipopt.linear_solver"] == "mumps"
    assert opts["ipopt.mumps_pivot_order"] == 6 and opts["ipopt.mumps_pivtol"] == 1e-3
    assert "ipopt.warm_start_init_point" not in opts and "ipopt.max_resto_iter" not in opts
    spral = ipopt_options(SolverSettings(linear_solver="spral"), "warm")
    assert not any(k.startswith("ipopt.mumps_") for k in spral)
    assert spral["ipopt.warm_start_init_point"] == "yes" and spral["ipopt.mu_init"] == 1e-4
    assert "ipopt.max_resto_iter" not in spral
    primal = ipopt_options(SolverSettings(), "primal")
    assert primal["ipopt.warm_start_init_point"] == "yes" and primal["ipopt.max_resto_iter"] == 10
    assert primal["ipopt.warm_start_bound_push"] == primal["ipopt.warm_start_mult_bound_push"] == 1e-6
    pushed = ipopt_options(SolverSettings(), "pushed")
    assert pushed["ipopt.warm_start_init_point"] == "yes" and pushed["ipopt.max_resto_iter"] == 10
    assert all(pushed[f"ipopt.warm_start_{k}bound_push"] == 1e-2 for k in ("", "slack_", "mult_"))
    with pytest.raises(ValueError, match="start"):
        ipopt_options(SolverSettings(), "hot")
    own = ipopt_options(SolverSettings(extra_options={"mumps_pivot_order": 5, "mumps_pivtol": 1e-6}), "cold")
    assert own["ipopt.mumps_pivot_order"] == 5 and own["ipopt.mumps_pivtol"] == 1e-6


def test_a_primal_start_begins_at_the_given_point_where_a_cold_one_is_pushed_into_the_bounds():
    """min x0 + (x1 - 1/2)^2 with x0 >= -1 and x0 + x1 <= 1, started at its optimum (-1, 1/2): with
    `primal_warm` IPOPT's first iterate (iteration 0 of the progress callback) is the start within
    the warm-start push of 1e-6, and the solve converges there; a cold start is pushed 1e-2 off the
    active bound."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 0)
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", 1)
    f, g = x[0] + (x[1] - 0.5) ** 2, x[0] + x[1]
    nlp = {"x": x, "p": p, "f": f, "g": g}
    jac_g = ca.Function("nlp_jac_g", [x, p], [g, ca.jacobian(g, x)], ["x", "p"], ["g", "jac_g_x"])
    hess = ca.triu(ca.hessian(lam_f * f + lam_g.T @ g, x)[0])
    hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"],
                           ["triu_hess_gamma_x_x"])
    problem = SimpleNamespace(nlp=nlp, lbw=np.array([-1.0, -np.inf]), ubw=np.array([np.inf, np.inf]),
                              lbg=np.array([-np.inf]), ubg=np.array([1.0]))
    solver = Solver(problem, SolverSettings(), jac_g=jac_g, hess_lag=hess_lag)
    first = {}
    for primal in (True, False):
        seen = []
        out = solver.solve(np.array([-1.0, 0.5]), np.zeros(0), primal_warm=primal, progress=seen.append)
        assert out.converged and abs(out.objective + 1.0) < 1e-6
        first[primal] = seen[0].objective
    assert abs(first[True] + 1.0) < 2e-6
    assert first[False] + 1.0 > 5e-3
