"""The IPOPT options a run config may set (`solver.ipopt_options`): numerical options only.

Options that read or write files (`output_file`, `option_file_name`, ...), load libraries or pick
the linear solver (`linear_solver`: `solver.linear_solver` does, among the ones mltp supports) are
not offered. Names and kinds follow IPOPT's option reference (coin-or.github.io/Ipopt/OPTIONS).
"""
from __future__ import annotations

#: real-valued options
REAL = frozenset({
    "tol", "dual_inf_tol", "constr_viol_tol", "compl_inf_tol", "acceptable_tol", "acceptable_dual_inf_tol",
    "acceptable_constr_viol_tol", "acceptable_compl_inf_tol", "acceptable_obj_change_tol", "max_wall_time",
    "max_cpu_time", "diverging_iterates_tol", "mu_init", "mu_max", "mu_min", "mu_target", "mu_max_fact",
    "barrier_tol_factor", "mu_linear_decrease_factor", "mu_superlinear_decrease_power", "bound_push",
    "bound_frac", "slack_bound_push", "slack_bound_frac", "bound_relax_factor", "constr_mult_init_max",
    "bound_mult_init_val", "obj_scaling_factor", "nlp_scaling_max_gradient", "nlp_scaling_min_value",
    "warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
    "warm_start_slack_bound_frac", "warm_start_mult_bound_push", "warm_start_mult_init_max", "kappa_d",
    "alpha_for_y_tol", "required_infeasibility_reduction", "first_hessian_perturbation",
    "max_hessian_perturbation", "min_hessian_perturbation", "perturb_inc_fact", "perturb_dec_fact",
    "jacobian_regularization_value", "mumps_pivtol", "mumps_pivtolmax", "tiny_step_tol", "tau_min",
})
#: integer-valued options
INTEGER = frozenset({
    "max_iter", "acceptable_iter", "max_soc", "max_resto_iter", "watchdog_shortened_iter_trigger",
    "watchdog_trial_iter_max", "limited_memory_max_history", "mumps_mem_percent", "mumps_permuting_scaling",
    "mumps_pivot_order", "mumps_scaling", "print_level", "print_frequency_iter",
})
#: options with a fixed set of string values
CHOICES = {
    "mu_strategy": ("monotone", "adaptive"),
    "mu_oracle": ("probing", "loqo", "quality-function"),
    "fixed_mu_oracle": ("probing", "loqo", "quality-function", "average_compl"),
    "nlp_scaling_method": ("none", "user-scaling", "gradient-based", "equilibration-based"),
    "hessian_approximation": ("exact", "limited-memory"),
    "line_search_method": ("filter", "cg-penalty", "penalty"),
    "alpha_for_y": ("primal", "bound-mult", "min", "max", "full", "min-dual-infeas", "safer-min-dual-infeas",
                    "primal-and-full", "dual-and-full", "acceptor"),
    "bound_mult_init_method": ("constant", "mu-based"),
    "fixed_variable_treatment": ("make_parameter", "make_constraint", "relax_bounds"),
    "honor_original_bounds": ("yes", "no"), "warm_start_init_point": ("yes", "no"),
    "expect_infeasible_problem": ("yes", "no"), "start_with_resto": ("yes", "no"),
    "accept_every_trial_step": ("yes", "no"), "recalc_y": ("yes", "no"), "mehrotra_algorithm": ("yes", "no"),
    "least_square_init_primal": ("yes", "no"), "least_square_init_duals": ("yes", "no"),
    "jac_c_constant": ("yes", "no"), "jac_d_constant": ("yes", "no"), "hessian_constant": ("yes", "no"),
    "perturb_always_cd": ("yes", "no"), "check_derivatives_for_naninf": ("yes", "no"),
}


def option_problem(name: str, value) -> str | None:
    """What is wrong with `name: value` as an IPOPT option, None when it may be passed on."""
    if name in REAL:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return None if ok else "a number"
    if name in INTEGER:
        return None if isinstance(value, int) and not isinstance(value, bool) else "an integer"
    if name in CHOICES:
        allowed = CHOICES[name]
        return None if value in allowed else f"one of {', '.join(allowed)}"
    return ("a numerical IPOPT option (files, libraries and the linear solver are not offered; "
            "the linear solver is solver.linear_solver)")
