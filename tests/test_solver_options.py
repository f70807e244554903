"""IPOPT's options as `mltp.ocp.solver.ipopt_options` builds them from the settings."""
from mltp.ocp.settings import SolverSettings
from mltp.ocp.solver import ipopt_options


def test_mumps_gets_the_qamd_ordering_and_a_raised_pivot_tolerance_that_a_config_can_override():
    opts = ipopt_options(SolverSettings(), warm=False)
    assert opts["ipopt.linear_solver"] == "mumps"
    assert opts["ipopt.mumps_pivot_order"] == 6 and opts["ipopt.mumps_pivtol"] == 1e-3
    assert "ipopt.warm_start_init_point" not in opts
    spral = ipopt_options(SolverSettings(linear_solver="spral"), warm=True)
    assert not any(k.startswith("ipopt.mumps_") for k in spral)
    assert spral["ipopt.warm_start_init_point"] == "yes" and spral["ipopt.mu_init"] == 1e-4
    own = ipopt_options(SolverSettings(extra_options={"mumps_pivot_order": 5, "mumps_pivtol": 1e-6}), warm=False)
    assert own["ipopt.mumps_pivot_order"] == 5 and own["ipopt.mumps_pivtol"] == 1e-6
