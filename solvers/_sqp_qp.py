"""The SQP's screened elastic QP subproblem, assembled straight as scipy.sparse matrices.

    min g.d + 1/2 d^T H d  s.t.  E d = e - E x,  c + J d <= 0,  bounds,  |d|_inf <= radius
elastic (slacks on what is violated at the current iterate, so it is always solvable), given at
first only the rows near their limits (`solve_qp`). No cvxpy: it would re-canonicalise every
iteration. `_solve_qp_rows` assembles P, q, A, b and hands them to the QP solver its caller
names (solvers/_qp_solvers.py: Clarabel by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..problems.time_grid_nlp import TimeGridNLP
from ._qp_solvers import QP_FEASIBILITY_TOL, QP_SOLVERS


@dataclass
class QPResult:
    step: np.ndarray | None
    multipliers: np.ndarray | None   # of the inequality rows (0 for rows left out)
    status: str
    elastic_rows: np.ndarray | None = None   # the inequality rows that had a slack


#: Rows further than this inside their limit (c < -SCREEN_MARGIN; the limit rows are ratios minus
#: one) start outside the QP's working set; the rows the step then breaks, or comes within
#: SCREEN_MARGIN of, join it and the QP is solved again (`solve_qp`).
SCREEN_MARGIN = 0.2
#: Solves with a grown working set before the QP is solved with every reachable row.
MAX_SCREEN_ROUNDS = 4
#: A dynamics row E_i y = e_i missed by at most this has no slacks in the QP: the QP solvers meet
#: its equalities only to their own accuracy (QP_FEASIBILITY_TOL), so such a residual is what
#: the last QP step left, not a breach a step could fail to repair. Slacks on every row as soon
#: as any residual exceeded rounding gave the QPs after such steps 2 (3K + 2) extra columns
#: and rows for nothing (docs/sqp.md).
ELASTIC_EQUALITY_TOL = QP_FEASIBILITY_TOL


def solve_qp(nlp: TimeGridNLP, y, H, g, c, J, radius: float, penalty: float,
             qp_solver: str = "clarabel") -> QPResult:
    """min g.d + 1/2 d^T H d + penalty * sum(slacks)
    s.t. E d + p - n = e - E y  (p, n on the rows E y = e misses by more than
         ELASTIC_EQUALITY_TOL, none on the others),  c + J d <= w  (for rows violated now),
         J d <= -c (the others),  max(lb - y, -radius) <= d <= min(ub - y, radius),  p, n, w >= 0.
    The slacks (elastic mode) make the QP solvable from a start that breaks the constraints,
    e.g. a timing taken from another back-end; they are only on the rows violated now.
    A row that no step within the trust region can make active is left out (multiplier 0). Of
    the others, only those within SCREEN_MARGIN of their limit are passed to Clarabel at first;
    a step that meets every left-out row's linearisation as well solves the whole QP (its
    feasible set lies inside the relaxed one), and one that does not is solved again with the
    rows it breaks or nears added. Only a small share of the rows is ever near its limit, and
    Clarabel's cost follows the rows it is given."""
    reachable = c + np.asarray(abs(J).sum(axis=1)).ravel() * radius > 0.0
    working = reachable & (c > -SCREEN_MARGIN)
    for _ in range(MAX_SCREEN_ROUNDS):
        qp = _solve_qp_rows(nlp, y, H, g, c, J, radius, penalty, np.flatnonzero(working), qp_solver)
        if qp.step is None:
            return qp
        linearised = c + J @ qp.step
        joining = reachable & ~working & (linearised > -SCREEN_MARGIN)
        if not np.any(joining & (linearised > 0.0)):
            return qp
        working |= joining
    return _solve_qp_rows(nlp, y, H, g, c, J, radius, penalty, np.flatnonzero(reachable), qp_solver)


def _solve_qp_rows(nlp: TimeGridNLP, y, H, g, c, J, radius: float, penalty: float, keep: np.ndarray,
                   qp_solver: str = "clarabel") -> QPResult:
    """solve_qp's QP with only the inequality rows `keep` (multipliers 0 for the others), by the
    QP solver named `qp_solver` (solvers/_qp_solvers.py)."""
    n = nlp.n
    violated = np.flatnonzero(c[keep] > 0.0)
    eq_residual = nlp.e - nlp.E @ y
    n_eq = nlp.E.shape[0]
    elastic_eq = np.flatnonzero(np.abs(eq_residual) > ELASTIC_EQUALITY_TOL)
    n_slack = 2 * elastic_eq.size + violated.size
    # A in one COO assembly; columns (d, slacks p and n of the elastic equalities, w), rows (E,
    # kept J rows, -d, d, -slacks); stacking blocks with scipy.sparse took a fifth of an iteration
    E, rows_in = nlp.E.tocoo(), J[keep].tocoo()
    eq_cols = np.arange(elastic_eq.size) + n
    w_cols = np.arange(violated.size) + n + 2 * elastic_eq.size
    slacks, d_cols = np.arange(n_slack), np.arange(n)
    n_rows = n_eq + keep.size + 2 * n + n_slack
    first_bound, first_slack = n_eq + keep.size, n_eq + keep.size + 2 * n
    parts = [(E.row, E.col, E.data), (rows_in.row + n_eq, rows_in.col, rows_in.data),
             (violated + n_eq, w_cols, -np.ones(violated.size)),
             (first_bound + d_cols, d_cols, -np.ones(n)), (first_bound + n + d_cols, d_cols, np.ones(n)),
             (first_slack + slacks, n + slacks, -np.ones(n_slack)),
             (elastic_eq, eq_cols, np.ones(elastic_eq.size)),
             (elastic_eq, eq_cols + elastic_eq.size, -np.ones(elastic_eq.size))]
    rows, cols, data = (np.concatenate(column) for column in zip(*parts, strict=False))
    A = sp.csc_matrix((data, (rows, cols)), shape=(n_rows, n + n_slack))
    b = np.concatenate([eq_residual, -c[keep], -np.maximum(nlp.lb - y, -radius), np.minimum(nlp.ub - y, radius),
                        np.zeros(n_slack)])
    H = sp.csc_matrix(H)
    P = sp.triu(sp.csc_matrix((H.data, H.indices, np.append(H.indptr, np.full(n_slack, H.indptr[-1]))),
                              shape=(n + n_slack, n + n_slack))).tocsc()
    q = np.concatenate([g, np.full(n_slack, penalty)])
    outcome = QP_SOLVERS[qp_solver](P, q, A, b, n_eq)
    if not outcome.usable:
        return QPResult(None, None, outcome.status)
    multipliers = np.zeros(J.shape[0])
    multipliers[keep] = outcome.z[n_eq:n_eq + keep.size]
    return QPResult(outcome.x[:n], np.maximum(multipliers, 0.0), outcome.status, keep[violated])
