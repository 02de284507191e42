"""The SQP's screened elastic QP subproblem, solved by Clarabel straight from scipy.sparse.

    min g.d + 1/2 d^T H d  s.t.  E d = e - E x,  c + J d <= 0,  bounds,  |d|_inf <= radius
elastic (slacks on what is violated at the current iterate, so it is always solvable), given at
first only the rows near their limits (`solve_qp`). No cvxpy: it would re-canonicalise every
iteration. `_solve_qp_rows` assembles P, q, A, b and the cones, and Clarabel is called in one
place (`clarabel_solve`).
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import numpy as np
import scipy.sparse as sp

from ..problems.time_grid_nlp import TimeGridNLP


@dataclass
class QPResult:
    step: np.ndarray | None
    multipliers: np.ndarray | None   # of the inequality rows (0 for rows left out)
    status: str
    elastic_rows: np.ndarray | None = None   # the inequality rows that had a slack


#: Clarabel's Ruiz equilibration: first longer and wider than its defaults (50 passes,
#: scalings in [1e-8, 1e8]), then, if Clarabel fails on the QP that way, its defaults (10
#: passes, [1e-4, 1e4]). The limit rows' gradients span many decades (a joint that barely moves
#: next to one at its torque limit), and with the defaults Clarabel calls some box-bounded QPs
#: of the embedded cases DualInfeasible. The strong one solves those, but alone it fails on
#: others (InsufficientProgress, with acceleration limits), which the defaults solve. The
#: other order loses the gains: the QPs the defaults do solve lead the iteration elsewhere.
QP_EQUILIBRATIONS = ({"equilibrate_max_iter": 50, "equilibrate_min_scaling": 1e-8,
                      "equilibrate_max_scaling": 1e8}, {})


#: Rows further than this inside their limit (c < -SCREEN_MARGIN; the limit rows are ratios minus
#: one) start outside the QP's working set; the rows the step then breaks, or comes within
#: SCREEN_MARGIN of, join it and the QP is solved again (`solve_qp`).
SCREEN_MARGIN = 0.2
#: Solves with a grown working set before the QP is solved with every reachable row.
MAX_SCREEN_ROUNDS = 4


def solve_qp(nlp: TimeGridNLP, y, H, g, c, J, radius: float, penalty: float) -> QPResult:
    """min g.d + 1/2 d^T H d + penalty * sum(slacks)
    s.t. E d + p - n = e - E y,  c + J d <= w  (for rows violated now),  J d <= -c (the others),
         max(lb - y, -radius) <= d <= min(ub - y, radius),  p, n, w >= 0   (Clarabel).
    The slacks (elastic mode) make the QP solvable from a start that breaks the constraints,
    e.g. a timing taken from another back-end; they are only there while something is violated.
    A row that no step within the trust region can make active is left out (multiplier 0). Of
    the others, only those within SCREEN_MARGIN of their limit are passed to Clarabel at first;
    a step that meets every left-out row's linearisation as well solves the whole QP (its
    feasible set lies inside the relaxed one), and one that does not is solved again with the
    rows it breaks or nears added. Only a small share of the rows is ever near its limit, and
    Clarabel's cost follows the rows it is given."""
    reachable = c + np.asarray(abs(J).sum(axis=1)).ravel() * radius > 0.0
    working = reachable & (c > -SCREEN_MARGIN)
    for _ in range(MAX_SCREEN_ROUNDS):
        qp = _solve_qp_rows(nlp, y, H, g, c, J, radius, penalty, np.flatnonzero(working))
        if qp.step is None:
            return qp
        linearised = c + J @ qp.step
        joining = reachable & ~working & (linearised > -SCREEN_MARGIN)
        if not np.any(joining & (linearised > 0.0)):
            return qp
        working |= joining
    return _solve_qp_rows(nlp, y, H, g, c, J, radius, penalty, np.flatnonzero(reachable))


def _solve_qp_rows(nlp: TimeGridNLP, y, H, g, c, J, radius: float, penalty: float, keep: np.ndarray) -> QPResult:
    """solve_qp's QP with only the inequality rows `keep` (multipliers 0 for the others)."""
    n = nlp.n
    violated = np.flatnonzero(c[keep] > 0.0)
    eq_residual = nlp.e - nlp.E @ y
    n_eq = nlp.E.shape[0]
    elastic_eq = bool(np.abs(eq_residual).max() > 1e-12)
    n_slack = (2 * n_eq if elastic_eq else 0) + violated.size
    # A in one COO assembly; columns (d, eq slacks p and n if elastic, w), rows (E, kept J rows,
    # -d, d, -slacks); stacking blocks with scipy.sparse took a fifth of an iteration
    E, rows_in = nlp.E.tocoo(), J[keep].tocoo()
    eq_cols = np.arange(n_eq) + n
    w_cols = np.arange(violated.size) + n + (2 * n_eq if elastic_eq else 0)
    slacks, d_cols = np.arange(n_slack), np.arange(n)
    n_rows = n_eq + keep.size + 2 * n + n_slack
    first_bound, first_slack = n_eq + keep.size, n_eq + keep.size + 2 * n
    parts = [(E.row, E.col, E.data), (rows_in.row + n_eq, rows_in.col, rows_in.data),
             (violated + n_eq, w_cols, -np.ones(violated.size)),
             (first_bound + d_cols, d_cols, -np.ones(n)), (first_bound + n + d_cols, d_cols, np.ones(n)),
             (first_slack + slacks, n + slacks, -np.ones(n_slack))]
    if elastic_eq:
        parts += [(np.arange(n_eq), eq_cols, np.ones(n_eq)), (np.arange(n_eq), eq_cols + n_eq, -np.ones(n_eq))]
    rows, cols, data = (np.concatenate(column) for column in zip(*parts, strict=False))
    A = sp.csc_matrix((data, (rows, cols)), shape=(n_rows, n + n_slack))
    b = np.concatenate([eq_residual, -c[keep], -np.maximum(nlp.lb - y, -radius), np.minimum(nlp.ub - y, radius),
                        np.zeros(n_slack)])
    H = sp.csc_matrix(H)
    P = sp.triu(sp.csc_matrix((H.data, H.indices, np.append(H.indptr, np.full(n_slack, H.indptr[-1]))),
                              shape=(n + n_slack, n + n_slack))).tocsc()
    q = np.concatenate([g, np.full(n_slack, penalty)])
    cones = [clarabel.ZeroConeT(n_eq), clarabel.NonnegativeConeT(A.shape[0] - n_eq)]
    solution, status = clarabel_solve(P, q, A, b, cones)
    if solution is None:
        return QPResult(None, None, status)
    z = np.asarray(solution.z)
    multipliers = np.zeros(J.shape[0])
    multipliers[keep] = z[n_eq:n_eq + keep.size]
    return QPResult(np.asarray(solution.x)[:n], np.maximum(multipliers, 0.0), status, keep[violated])


def clarabel_solve(P: sp.csc_matrix, q: np.ndarray, A: sp.csc_matrix, b: np.ndarray, cones: list):
    """(Clarabel's solution, its status) of min 1/2 x^T P x + q.x s.t. b - A x in cones (a zero
    cone of the equality rows first, then a nonnegative one), or (None, the last status) when
    it solves under none of QP_EQUILIBRATIONS. An iterate Clarabel stopped on for lack of
    progress counts when it meets the QP's constraints (`_feasible`)."""
    n_eq = cones[0].dim   # the equality rows
    for equilibration in QP_EQUILIBRATIONS:
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        for name, value in equilibration.items():
            setattr(settings, name, value)
        solution = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        status = str(solution.status)
        if status == "InsufficientProgress" and _feasible(A, b, n_eq, np.asarray(solution.x)):
            status = "InsufficientProgress (feasible iterate used)"
        if status in ("Solved", "AlmostSolved") or status.startswith("InsufficientProgress ("):
            return solution, status
    return None, status


#: A QP iterate Clarabel stopped on for lack of progress is still used as a step when it
#: meets the QP's own constraints to this accuracy (the line search then judges the step).
QP_FEASIBILITY_TOL = 1e-8


def _feasible(A: sp.csc_matrix, b: np.ndarray, n_eq: int, x: np.ndarray) -> bool:
    """Whether x meets A x = b (first n_eq rows) and A x <= b (the rest) to QP_FEASIBILITY_TOL."""
    if not np.all(np.isfinite(x)):
        return False
    residual = A @ x - b
    return bool(np.abs(residual[:n_eq]).max(initial=0.0) <= QP_FEASIBILITY_TOL
                and residual[n_eq:].max(initial=0.0) <= QP_FEASIBILITY_TOL)
