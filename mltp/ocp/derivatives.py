"""Exact constraint Jacobian and Hessian of the Lagrangian, assembled block by block.

The NLP is separable: every nonlinear constraint belongs to one interval or one node function of
the transcription; the other constraints (periodicity) are linear with a constant Jacobian, the lap
time is linear and the control-rate penalty a constant quadratic Q. Hence

    jac_g = sum_b E_b^T jac_v r_b(v_b) P_b + J_lin,
    H     = lam_f Q + sum_b P_b^T hess_v(lam_b^T r_b(v_b)) P_b,

with v_b the block's variables (selected by P_b) and E_b its constraint rows. One small SX
Jacobian / Hessian per block type is generated and mapped over the mesh; a constant 0/1 matrix
scatters the nonzeros into the global sparse pattern (upper triangle for H). The numbers equal
casadi's automatic derivatives (tested) but build in a second for the paper-sized problem, because
no colouring of the whole NLP is needed. The residuals themselves are assembled the same way,
g = a(w) + sum_b E_b r_b(v_b) with a the transcription's affine part, so that the blocks r_b can be
compiled too: g is evaluated with every Jacobian, and casadi's virtual machine made it a sizeable
share of IPOPT's function time (docs/performance.md, `mltp/ocp/compiled.py`).
"""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from mltp.ocp.compiled import compile_all, compile_function
from mltp.ocp.transcription import Transcription, map_over_mesh


@functools.lru_cache(maxsize=16)  # each block's two derivatives, built once per transcription
def _block_derivative(F: ca.Function, n_data: int, kind: str):
    """SX Function (v, data..., p[, lam]) -> nonzeros of jac_v F or hess_v(lam^T F), with (rows, cols)."""
    n_var = F.n_in() - n_data - 1
    syms = [ca.SX.sym(F.name_in(i), F.sparsity_in(i)) for i in range(F.n_in())]
    v = ca.vertcat(*[ca.vec(s) for s in syms[:n_var]])
    extra = []
    if kind == "jac":
        D = ca.jacobian(F(*syms), v)
    else:
        lam = ca.SX.sym("lam", F.size1_out(0))
        extra = [lam]
        D = ca.hessian(ca.dot(lam, F(*syms)), v)[0]
    sp = D.sparsity()
    rows, cols = sp.get_triplet()
    nz = ca.sparsity_cast(D, ca.Sparsity.dense(sp.nnz(), 1))
    fn = ca.Function(f"{kind}_{F.name()}", [v, *syms[n_var:], *extra], [nz])
    return fn, np.array(rows, dtype=int), np.array(cols, dtype=int)


def _gather(w: ca.MX, idx: np.ndarray) -> ca.MX:
    return ca.reshape(w[idx.ravel(order="F").tolist()], idx.shape[0], idx.shape[1])


def _assemble(n_rows: int, n_cols: int, contributions, rows, cols, keep_upper: bool):
    """Sum contributions (MX nonzero vectors at global (rows, cols)) into one sparse MX matrix."""
    I, J = np.concatenate(rows), np.concatenate(cols)
    keep = np.flatnonzero(I <= J) if keep_upper else np.arange(len(I))
    keys, position = np.unique(J[keep] * n_rows + I[keep], return_inverse=True)
    scatter = ca.DM(ca.Sparsity.triplet(len(keys), len(I), position.tolist(), keep.tolist()), 1.0)
    values = ca.mtimes(scatter, ca.vertcat(*contributions))
    pattern = ca.Sparsity.triplet(n_rows, n_cols, (keys % n_rows).tolist(), (keys // n_rows).tolist())
    return ca.sparsity_cast(values, pattern)


Loaded = dict[tuple[int, str], ca.Function]  # (block index, "res" | "jac" | "hess") -> external


def compile_blocks(tr: Transcription) -> Loaded:
    """The compiled residual, Jacobian and Hessian Functions of every block of `tr`, their
    libraries compiled side by side (`mltp.ocp.compiled.compile_all`)."""
    keys, functions = [], []
    for i, (F, data, _, _) in enumerate(tr.blocks):
        keys.append((i, "res"))
        functions.append((F, True))
        for kind in ("jac", "hess"):
            keys.append((i, kind))
            functions.append((_block_derivative(F, len(data), kind)[0], False))
    return dict(zip(keys, compile_all(functions)))


def _block_function(i: int, F: ca.Function, n_data: int, kind: str, compiled: bool,
                    loaded: Loaded | None) -> ca.Function:
    """Block i's residual ("res") or derivative Function: SX, or compiled (from `loaded` when given)."""
    fn = F if kind == "res" else _block_derivative(F, n_data, kind)[0]
    if not compiled:
        return fn
    return loaded[(i, kind)] if loaded is not None else compile_function(fn, reverse=kind == "res")


def constraint_residuals(tr: Transcription, threads: int = 1, compiled: bool = False,
                         loaded: Loaded | None = None) -> ca.MX:
    """g(w, p) of `tr` (the same numbers as tr.nlp["g"]) from its affine part and its blocks, the
    blocks compiled when `compiled` (`loaded`: from `compile_blocks`)."""
    w, p = tr.nlp["x"], tr.nlp["p"]
    values, rows = [], []
    for i, (F, data, vidx, lidx) in enumerate(tr.blocks):
        fn = _block_function(i, F, len(data), "res", compiled, loaded)
        n_var, n_blocks = F.n_in() - len(data) - 1, vidx.shape[1]
        offsets = np.cumsum([0] + [F.numel_in(i) for i in range(n_var)]).tolist()
        args = [*ca.vertsplit(_gather(w, vidx), offsets), *data, ca.repmat(p, 1, n_blocks)]
        values.append(ca.vec(map_over_mesh(fn, n_blocks, threads)(*args)))
        rows.append(lidx.ravel(order="F"))
    rows = np.concatenate(rows)
    scatter = ca.DM(ca.Sparsity.triplet(tr.n_constraints, len(rows), rows.tolist(), list(range(len(rows)))), 1.0)
    return tr.affine_residuals + ca.mtimes(scatter, ca.vertcat(*values))


def _mapped_blocks(tr: Transcription, kind: str, lam_g: ca.MX | None, threads: int, compiled: bool,
                   loaded: Loaded | None):
    w, p = tr.nlp["x"], tr.nlp["p"]
    contributions, rows, cols = [], [], []
    for i, (F, data, vidx, lidx) in enumerate(tr.blocks):
        _, r, c = _block_derivative(F, len(data), kind)
        fn = _block_function(i, F, len(data), kind, compiled, loaded)
        n_blocks = vidx.shape[1]
        args = [_gather(w, vidx), *data, ca.repmat(p, 1, n_blocks)]
        if kind == "hess":
            args.append(_gather(lam_g, lidx))
        mapped = map_over_mesh(fn, n_blocks, threads)
        contributions.append(ca.vec(mapped(*args)))
        rows.append((lidx if kind == "jac" else vidx)[r, :].ravel(order="F"))
        cols.append(vidx[c, :].ravel(order="F"))
    return contributions, rows, cols


def constraint_jacobian(tr: Transcription, threads: int = 1, compiled: bool = False,
                        g: ca.MX | None = None, loaded: Loaded | None = None) -> ca.Function:
    """The `jac_g` Function for nlpsol: (x, p) -> (g, jac_g_x), with g the given expression of
    tr.nlp["x"] and tr.nlp["p"] (default: `constraint_residuals` with the same `compiled`)."""
    if g is None:
        g = constraint_residuals(tr, threads, compiled, loaded)
    contributions, rows, cols = _mapped_blocks(tr, "jac", None, threads, compiled, loaded)
    l_rows, l_cols, l_vals = tr.linear_jacobian
    contributions.append(ca.DM(l_vals))
    rows.append(l_rows)
    cols.append(l_cols)
    J = _assemble(tr.n_constraints, tr.n_variables, contributions, rows, cols, keep_upper=False)
    return ca.Function("nlp_jac_g", [tr.nlp["x"], tr.nlp["p"]], [g, J],
                       ["x", "p"], ["g", "jac_g_x"])


def lagrangian_hessian(tr: Transcription, threads: int = 1, compiled: bool = False,
                       loaded: Loaded | None = None) -> ca.Function:
    """The `hess_lag` Function for nlpsol: (x, p, lam_f, lam_g) -> upper triangle of H."""
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", tr.n_constraints)
    contributions, rows, cols = _mapped_blocks(tr, "hess", lam_g, threads, compiled, loaded)
    q_rows, q_cols, q_vals = tr.objective_hessian
    contributions.append(lam_f * ca.DM(q_vals))
    rows.append(q_rows)
    cols.append(q_cols)
    H = _assemble(tr.n_variables, tr.n_variables, contributions, rows, cols, keep_upper=True)
    return ca.Function("nlp_hess_l", [tr.nlp["x"], tr.nlp["p"], lam_f, lam_g], [H],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
