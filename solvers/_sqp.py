"""One SQP loop on the time-grid NLP, for sqp_sparse (the paper's method) and any later variant.

NLP (problems/time_grid.py, scaled variables x; bounds 0 <= S <= 1, 0 <= V <= kappa):
    objective "worst", form "paper":    minimise d_i(x) = D_i(x) / d_ref, i = argmax_i D_i at the
                                         current iterate (eq. 12)
    objective "worst", form "epigraph": minimise t  s.t.  d_i(x) <= t  for every life joint
    objective "sum" (paper form only):  minimise -sum_i (1 / d_i(x)) / sum_i (1 / d_i(x0)), i.e.
        maximise the sum of lives L_i = T / D_i relative to the start's; its Hessian keeps the
        block-diagonal part sum_i d_i^-2 Hess d_i / ref and drops the dense rank-one terms
        -2 d_i^-3 grad d_i grad d_i^T / ref (negative definite: the model stays convex)
    subject to E x = e (exact dynamics, s_0 = 0, s_K = 1) and c(x) <= 0: drive torque / limit
    - 1 (both signs) and speed / limit - 1 at every point; where the robot has them, joint
    acceleration / limit - 1 and jerk / limit - 1 (both signs; TimeGrid.kinematic_points).
Each iteration solves the QP
    min g.d + 1/2 d^T H d  s.t.  E d = e - E x,  c + J d <= 0,  bounds
(elastic: with slacks on what is violated at the current iterate, so it is always solvable)
with Clarabel straight from scipy.sparse matrices (no cvxpy: it would re-canonicalise every
iteration), given at first only the rows near their limits (`solve_qp`), inside a trust region
|d|_inf <= radius (grown after a full step, shrunk to the accepted step otherwise: the path's
rest ends leave directions the objective barely sees, in which unbounded QP steps were hundreds
of times too long), then a backtracking line search on
the l1 merit f + rho (|E x - e|_1 + sum max(c, 0)) (each row's breach beyond a dead zone,
`breach`) with rho at least twice the largest multiplier of the rows the QP held without a
slack (`updated_penalty`). H comes from the back-end: for sqp_sparse the paper's K blocks of
4 x 4 Hessians of the one-step Lagrangians made positive definite. A feasible iterate that
rests at the start or the end of the cycle moves to its motion stretched over the whole cycle
when that is no worse (`stretched_rest`), and a solution that still rests is solved again
from it (`restarted_without_rests`). Converged when the constraint violation is below tolerance
and either the step or the objective's change over the last three iterations is, and a QP at
radius 1 predicts no decrease (OPTIMAL); OPTIMAL_INACCURATE if the objective stays settled but
that QP keeps predicting one; at the iteration limit MAX_ITER; a QP Clarabel cannot solve, even
in a smaller region, is ERROR.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..problems.problem import Problem
from ..problems.retiming import REST_TOLERANCE
from ..problems.time_grid import TimeGrid
from ._qp_solvers import QP_SOLVERS
from .base import Deadline, IterationRecord, RawResult, SolverOptionError, Status

#: "auto": the epigraph form for the worst life, the paper form for the sum of lives (smooth).
FORMS = ("auto", "paper", "epigraph")


def resolved_form(objective: str, form: str) -> str:
    """The form an NLP is built in: "auto" resolved for the objective (see FORMS)."""
    if form not in FORMS:
        raise SolverOptionError(f"form must be one of {FORMS}, got {form!r}")
    if form == "auto":
        return "paper" if objective == "sum" else "epigraph"
    return form


class TimeGridNLP:
    """The time-grid NLP in y = x (paper form) or y = (x, t) (epigraph form)."""

    def __init__(self, problem: Problem, K: int, interior: int, form: str):
        form = resolved_form(problem.objective, form)
        if problem.objective == "sum" and form != "paper":
            raise SolverOptionError(f"the {form} form is for the worst life; the sum of lives is smooth and "
                                    f"needs none (form='paper')")
        self.grid = TimeGrid(problem, K, interior)
        self.form = form
        self.problem = problem
        self.E_x, self.e = self.grid.dynamics()
        self.n_x = self.grid.n_x
        self.n = self.n_x + (1 if form == "epigraph" else 0)
        self.E = sp.hstack([self.E_x, sp.csr_matrix((self.E_x.shape[0], self.n - self.n_x))], format="csr")
        x0 = self.grid.initial_guess()
        start_damage = self.grid.damage(x0)[0]
        self.d_ref = float(start_damage.max())
        if problem.objective == "sum" and not np.all(start_damage > 0.0):
            idle = [problem.robot.joint_names[j]
                    for j, d in zip(problem.life_joints, start_damage, strict=True) if d <= 0.0]
            raise SolverOptionError(f"the sum of lives is infinite: life joint(s) {', '.join(idle)} do not move "
                                    f"under load on this path; use objective 'worst' or drop them from life_joints")
        self.sum_ref = float(np.sum(self.d_ref / start_damage))
        robot = problem.robot
        self.tau_max, self.speed_max = robot.torque_max_nm, robot.speed_max_rad_s
        self.accel_max = robot.accel_max_rad_s2[np.isfinite(robot.accel_max_rad_s2)]
        self.jerk_max = robot.jerk_max_rad_s3[np.isfinite(robot.jerk_max_rad_s3)]
        lb = np.full(self.n, -np.inf)
        ub = np.full(self.n, np.inf)
        lb[0:self.n_x:4], ub[0:self.n_x:4] = 0.0, 1.0
        lb[1:self.n_x:4], ub[1:self.n_x:4] = 0.0, problem.path_speed_cap
        pinned, value = self.grid.pinned_states()   # the boundary rule (problems/boundaries.py)
        lb[pinned], ub[pinned] = value, value
        self.lb, self.ub = lb, ub
        self.refresh()

    def refresh(self) -> None:
        """Rebuild what depends on the grid's points (after TimeGrid.add_points)."""
        G, h = self.grid.path_rows()
        self.G, self.h = G, h

    def drop_added_points(self) -> None:
        """Forget the points a refinement added (`verified`): each solve starts on the same grid."""
        self.grid.drop_added_points()
        self.refresh()

    def start(self, x: np.ndarray | None = None) -> np.ndarray:
        """The start in y: the original timing, or x projected onto the dynamics E x = e
        (least squares: a timing sampled from elsewhere, e.g. the DP's, is not an exact
        third-order motion, and no step inside the trust region could repair that)."""
        if x is None:
            x = self.grid.initial_guess()
        else:
            E = self.E_x
            x = x - E.T @ spla.spsolve((E @ E.T).tocsc(), E @ x - self.e)
            x = np.clip(x, self.lb[:self.n_x], self.ub[:self.n_x])
        if self.form == "paper":
            return x
        return np.append(x, self.grid.damage(x)[0].max() / self.d_ref)

    # objective and constraints ---------------------------------------------------------------
    def damages(self, y):
        value, grad = self.grid.damage(y[:self.n_x])
        return value / self.d_ref, grad / self.d_ref

    def objective(self, y, damages=None):
        """(f, gradient, index of the worst joint) of the NLP's objective (see the module doc)."""
        value, grad = damages if damages is not None else self.damages(y)
        worst = int(np.argmax(value))
        if self.problem.objective == "sum":
            inverse = 1.0 / value
            return float(-inverse.sum() / self.sum_ref), inverse ** 2 @ grad / self.sum_ref, worst
        if self.form == "paper":
            return float(value[worst]), grad[worst], worst
        g = np.zeros(self.n)
        g[-1] = 1.0
        return float(y[-1]), g, worst

    def goal(self, y, damages=None) -> float:
        """What a result must not be worse than (lower is better): the worst scaled damage
        max_i d_i, or for the sum objective the objective itself."""
        damages = damages if damages is not None else self.damages(y)
        if self.problem.objective == "sum":
            return self.objective(y, damages)[0]
        return float(damages[0].max())

    def trial_objective(self, y, damages, worst: int) -> float:
        """The objective the line search compares: in the paper form of the worst life that of
        the iteration's fixed worst joint (eq. 12), else the objective."""
        if self.problem.objective == "worst" and self.form == "paper":
            return float(damages[0][worst])
        return self.objective(y, damages)[0]

    def reported(self, goal: float) -> float:
        """The back-end's own objective number: the worst damage [s/h], or the scaled negative
        sum of lives."""
        return goal * self.d_ref if self.problem.objective == "worst" else goal

    def kinematic_blocks(self) -> tuple[tuple, tuple]:
        """The (step, maps) of the acceleration rows and of the jerk rows (TimeGrid.kinematic_points)."""
        return self.grid.kinematic_points("accel"), self.grid.kinematic_points("jerk")

    def inequalities(self, y, damages=None):
        """(c, sparse Jacobian J): c <= 0. Rows: torque up, torque down, speed (point-major), then
        the acceleration rows up and down and the jerk rows up and down (joints with such limits),
        then the epigraph rows D_i - t (epigraph form only), then the linear path rows G y - h."""
        grid, x = self.grid, y[:self.n_x]
        pv = grid.point_values(x)
        d_tau = grid.chain_sparse(pv.dtau / self.tau_max[None, :, None])
        d_speed = grid.chain_sparse(pv.dspeed / self.speed_max[None, :, None])
        c = [(pv.tau_up / self.tau_max - 1.0).ravel(), (-pv.tau_lo / self.tau_max - 1.0).ravel(),
             (pv.speed / self.speed_max - 1.0).ravel()]
        J = [d_tau, -d_tau, d_speed]
        accel_points, jerk_points = self.kinematic_blocks()
        for points, limit, pick in ((accel_points, self.accel_max, 0), (jerk_points, self.jerk_max, 2)):
            if limit.size:
                values = grid.kinematic_values(x, points)
                value, grad = values[pick] / limit, values[pick + 1] / limit[None, :, None]
                d_value = grid.chain_sparse(grad, points)
                c += [(value - 1.0).ravel(), (-value - 1.0).ravel()]
                J += [d_value, -d_value]
        n_limit_rows = sum(part.size for part in c)
        if self.form == "epigraph":
            value, grad = damages if damages is not None else self.damages(y)
            c.append(value - y[-1])
            J.append(sp.csr_matrix(grad))
        c.append(self.G @ y[:self.n_x] - self.h)
        J.append(self.G)
        J = sp.vstack(J, format="csr")
        if self.n > self.n_x:  # the epigraph's t: -1 in the damage rows
            t_col = np.zeros(J.shape[0])
            t_col[n_limit_rows:n_limit_rows + len(self.problem.life_joints)] = -1.0
            J = sp.hstack([J, sp.csr_matrix(t_col[:, None])], format="csr")
        return np.concatenate(c), J

    def lagrangian_blocks(self, y, mu: np.ndarray, worst: int) -> np.ndarray:
        """The K one-step 4 x 4 Hessian blocks of the Lagrangian (eq. 13) for multipliers mu of
        the inequalities (and, in the epigraph form, of the damage rows)."""
        grid = self.grid
        x = y[:self.n_x]
        h_tau, h_speed, _ = grid.point_hessians(x)
        n_pts, n = h_tau.shape[:2]
        m_up, m_lo, m_sp = (mu[k * n_pts * n:(k + 1) * n_pts * n].reshape(n_pts, n) for k in range(3))
        per_point = (np.einsum("pj,pjab->pab", (m_up - m_lo) / self.tau_max, h_tau)
                     + np.einsum("pj,pjab->pab", m_sp / self.speed_max, h_speed))
        blocks = grid.step_blocks(per_point)
        offset = 3 * n_pts * n
        accel_points, jerk_points = self.kinematic_blocks()
        for points, limit, pick in ((accel_points, self.accel_max, 0), (jerk_points, self.jerk_max, 1)):
            if limit.size:
                rows = points[0].size * limit.size
                m_kin_up, m_kin_lo = (mu[offset + k * rows:offset + (k + 1) * rows].reshape(-1, limit.size)
                                      for k in range(2))
                hess = grid.kinematic_hessians(x, points)[pick]
                blocks += grid.step_blocks(np.einsum("pj,pjab->pab", (m_kin_up - m_kin_lo) / limit, hess),
                                           points=points)
                offset += 2 * rows
        _, _, h_density = grid.point_hessians(x, quadrature=True)
        if self.problem.objective == "sum":
            joint_weight = 1.0 / self.damages(y)[0] ** 2 / self.sum_ref
        elif self.form == "paper":
            joint_weight = np.zeros(len(self.problem.life_joints))
            joint_weight[worst] = 1.0
        else:
            joint_weight = mu[offset:offset + len(self.problem.life_joints)]
        w = grid.q_weight * grid.T0 / self.d_ref
        blocks += grid.step_blocks(np.einsum("p,j,pjab->pab", w, joint_weight, h_density), quadrature=True)
        return blocks

    def violation(self, y, c=None) -> float:
        """Largest breach of the dynamics or of an inequality at y (0 when feasible)."""
        c = self.inequalities(y)[0] if c is None else c
        return float(max(np.abs(self.E @ y - self.e).max(), max(0.0, c.max()), 0.0))


def positive_definite(blocks: np.ndarray, floor: float) -> np.ndarray:
    """Each symmetric block with its eigenvalues raised to at least `floor`."""
    vals, vecs = np.linalg.eigh(0.5 * (blocks + np.swapaxes(blocks, 1, 2)))
    return np.einsum("kij,kj,klj->kil", vecs, np.maximum(vals, floor), vecs)


def block_diagonal(nlp: TimeGridNLP, blocks: np.ndarray, floor: float) -> sp.csc_matrix:
    """The sparse Hessian: the step blocks on x, a small floor on the final knot (and t)."""
    K = blocks.shape[0]
    first = 4 * np.arange(K)[:, None, None]
    rows = np.broadcast_to(first + np.arange(4)[None, :, None], blocks.shape).ravel()
    cols = np.broadcast_to(first + np.arange(4)[None, None, :], blocks.shape).ravel()
    tail = np.arange(4 * K, nlp.n)
    return sp.csc_matrix((np.concatenate([blocks.ravel(), np.full(tail.size, floor)]),
                          (np.concatenate([rows, tail]), np.concatenate([cols, tail]))), shape=(nlp.n, nlp.n))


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


def solve_qp(nlp: TimeGridNLP, y, H, g, c, J, radius: float, penalty: float,
             qp_solver: str = "clarabel") -> QPResult:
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
    outcome = QP_SOLVERS[qp_solver](P, q, A, b, n_eq)
    if not outcome.usable:
        return QPResult(None, None, outcome.status)
    z = outcome.z
    multipliers = np.zeros(J.shape[0])
    multipliers[keep] = z[n_eq:n_eq + keep.size]
    return QPResult(outcome.x[:n], np.maximum(multipliers, 0.0), outcome.status, keep[violated])


#: How often a QP breakdown at the smallest trust region restarts the region at its initial size.
MAX_QP_BREAKDOWNS = 3
#: Iterations at a collapsed trust region (1e-8) after which it starts again at its initial size.
COLLAPSED_ITERATIONS = 3
#: Restarts of the trust region at a feasible iterate whose objective has settled (to
#: tol_objective) while a QP at radius 1 still predicts a decrease; after this many the solve
#: ends OPTIMAL_INACCURATE (planar2-swing K = 50 with tol_objective 1e-6: the loop restarted
#: at every third iteration until the iteration limit).
MAX_PROBE_STALLS = 5
#: The largest multiplier the merit's penalty and the Hessian take from a QP. The rows are limit
#: ratios minus one and the objective is O(1), so a genuine multiplier is O(1) to O(100); QPs at
#: degenerate points (rows nearly dependent at a rest end) returned 1e12, whose curvature terms
#: then swamped the Hessian (eigenvalues to 1.6e12, m16ib-xz K = 50) until Clarabel broke down.
MAX_MULTIPLIER = 1e6


@dataclass
class LoopOptions:
    maxiter: int = 200
    tol_step: float = 1e-6
    tol_violation: float = 1e-7
    tol_objective: float = 1e-9
    initial_radius: float = 1.0
    max_radius: float = 10.0
    min_stop_radius: float = 1e-3
    stop_on_step_alone: bool = True   # False: a small step must come with a settled objective
    tol_stationary: float = 1e-6      # the probe QP may predict at most this relative decrease
    merit_dead_zone: float = 1e-9     # a row's violation below this is not counted by the merit
    rest_escapes: int = 3             # iterates resting at a cycle end stretched at most this often
    qp_solver: str = "clarabel"       # the QP solver (solvers/_qp_solvers.QP_SOLVERS)


def breach(nlp: TimeGridNLP, y: np.ndarray, c: np.ndarray, dead_zone: float) -> float:
    """The l1 violation of the merit function, |E y - e|_1 + sum max(c, 0), counting only what
    exceeds dead_zone per row: the limit rows are ratios minus one and the dynamics rows O(1),
    so their rounding is ~1e-15 a row; with thousands of rows times a penalty of 1e8 (which the
    penalty reached when a path row repeated a knot's equality, see TimeGrid.path_rows) the merit
    followed the rounding noise instead of the objective, and the line search stalled."""
    return float(np.maximum(np.abs(nlp.E @ y - nlp.e) - dead_zone, 0.0).sum()
                 + np.maximum(c - dead_zone, 0.0).sum())


def stretched_rest(nlp: TimeGridNLP, y: np.ndarray, damages, tol_violation: float) -> tuple[np.ndarray, tuple] | None:
    """(y', damages at y') of the iterate's motion without its rests (Retiming.without_rests:
    stretched over the whole cycle), if the iterate rests at the start or the end of the cycle and
    the stretched motion is feasible and no worse; else None. A rest costs time and saves no
    damage, yet the SQP cannot leave one: leaving moves every step at once, against the active
    bounds sd >= 0 of the resting steps, and it crawls instead, by a tiny decrease an
    iteration, for hundreds of iterations."""
    x = y[:nlp.n_x]
    if REST_TOLERANCE < x[4] < 1.0 - REST_TOLERANCE and REST_TOLERANCE < x[-7] < 1.0 - REST_TOLERANCE:
        return None   # s has left 0 by the end of the first step and not reached 1 by the last's start
    stretched = nlp.grid.retiming(x).without_rests(nlp.problem.cycle_time_s)
    if stretched is None:
        return None
    y_new = nlp.start(nlp.grid.states_of(stretched))
    damages_new = nlp.damages(y_new)
    if nlp.goal(y_new, damages_new) > nlp.goal(y, damages) or nlp.violation(y_new) > tol_violation:
        return None
    return y_new, damages_new


def updated_penalty(rho: float, qp: QPResult) -> float:
    """The merit's penalty: at least twice the largest QP multiplier of the rows the QP held
    without a slack. A row violated at the iterate has a slack in the elastic QP, and its
    multiplier is bounded only by the slack's price, the QP's own penalty 10 rho: counting it
    multiplied rho by 20 every iteration at a breach the linearisation could not remove (to 1e14
    on m16ib-xz K = 50, where Clarabel then broke down). At most MAX_MULTIPLIER."""
    held = np.ones(qp.multipliers.size, dtype=bool)
    held[qp.elastic_rows] = False
    return min(max(rho, 2.0 * float(qp.multipliers[held].max(initial=0.0))), MAX_MULTIPLIER)


def sqp_loop(nlp: TimeGridNLP, y0: np.ndarray, hessian, options: LoopOptions,
             reference: tuple[float, float] | None = None, deadline: Deadline | None = None) -> RawResult:
    """The shared SQP iteration. hessian(y, mu, worst) -> H (sparse or dense). reference =
    (worst damage, violation) the result must not be worse than (default: those of y0).
    deadline (the back-end's time limit) is checked before every iteration."""
    deadline = deadline or Deadline(None)
    y = y0.copy()
    damages = nlp.damages(y)
    f, g, worst = nlp.objective(y, damages)
    c, J = nlp.inequalities(y, damages)
    mu = np.zeros(c.size)
    rho = 1.0
    start_f, start_violation = (nlp.goal(y, damages), nlp.violation(y, c)) if reference is None else reference
    history = [IterationRecord(f, nlp.violation(y, c))]
    switches, last_worst = 0, worst
    corrections, stalls, qp_retries, breakdowns, collapsed, probe_stalls, escapes = 0, 0, 0, 0, 0, 0, 0
    radius = options.initial_radius
    for it in range(1, options.maxiter + 1):
        deadline.check()
        H = hessian(y, mu, worst)
        penalty = max(10.0, 10.0 * rho)
        qp = solve_qp(nlp, y, H, g, c, J, radius, penalty, options.qp_solver)
        # the elastic QP in a box is never truly infeasible or unbounded: a failure is Clarabel
        # breaking down. A smaller region is better conditioned; one collapsed by failed line
        # searches (1e-8: m16ib-xz K = 50 ended DualInfeasible there) starts again at its initial size
        if qp.step is None and (radius > 1e-6 or breakdowns < MAX_QP_BREAKDOWNS):
            if radius > 1e-6:
                radius *= 0.1
            else:
                radius, breakdowns = options.initial_radius, breakdowns + 1
            qp_retries += 1
            continue
        if qp.step is None:
            return RawResult(Status.ERROR, None, nit=it, history=tuple(history),
                             message=f"QP subproblem {qp.status} at iteration {it} (Clarabel broke down "
                                     f"{breakdowns + 1} times at the smallest trust region)",
                             extras={"x": y[:nlp.n_x], "grid_damage": nlp.damages(y)[0] * nlp.d_ref,
                                     "last_retiming": nlp.grid.retiming(y[:nlp.n_x])})
        d, mu_qp = qp.step, np.minimum(qp.multipliers, MAX_MULTIPLIER)
        rho = updated_penalty(rho, qp)
        penalty = max(10.0, 10.0 * rho)     # for the correction and the probe QPs

        def merit(yy, ff, cc, rho=rho):   # this iteration's penalty
            return ff + rho * breach(nlp, yy, cc, options.merit_dead_zone)

        phi0 = merit(y, f, c)
        # predicted merit change: the model's objective change and the linearised violation the
        # step leaves (the elastic QP need not remove all of it)
        violation_now = breach(nlp, y, c, options.merit_dead_zone)
        violation_model = breach(nlp, y + d, c + J @ d, options.merit_dead_zone)
        slope = g @ d - rho * (violation_now - violation_model)

        def trial(step, y=y, worst=worst):   # from this iteration's point
            yy = np.clip(y + step, nlp.lb, nlp.ub)
            dd = nlp.damages(yy)
            ff = nlp.trial_objective(yy, dd, worst)
            cc, JJ = nlp.inequalities(yy, dd)
            return yy, dd, ff, cc, JJ

        alpha = 1.0
        y_new, dmg_new, f_new, c_new, J_new = trial(d)
        if merit(y_new, f_new, c_new) > phi0 + 1e-4 * min(slope, 0.0):
            # second-order correction (Nocedal & Wright 18.3): the full step was rejected, perhaps
            # only for the curvature of the active limits (the Maratos effect); re-solve the QP
            # with the constraints' values at y + d, c(y + d) + J (d' - d) <= 0, and try y + d'
            corrected = solve_qp(nlp, y, H, g, c_new - J @ d, J, radius, penalty, options.qp_solver)
            if corrected.step is not None:
                candidate = trial(corrected.step)
                if merit(candidate[0], candidate[2], candidate[3]) <= phi0 + 1e-4 * min(slope, 0.0):
                    d = corrected.step
                    y_new, dmg_new, f_new, c_new, J_new = candidate
                    corrections += 1
        while merit(y_new, f_new, c_new) > phi0 + 1e-4 * alpha * min(slope, 0.0) and alpha >= 1e-8:
            alpha *= 0.5
            y_new, dmg_new, f_new, c_new, J_new = trial(alpha * d)
        # trust region: grow after a full step, else shrink to the step that was accepted
        radius_used = radius
        radius = min(2.0 * radius, options.max_radius) if alpha == 1.0 else max(alpha * np.abs(d).max(), 1e-8)
        y = y_new
        damages = dmg_new
        f, g, worst = nlp.objective(y, damages)
        c, J = c_new, J_new
        mu = mu + alpha * (mu_qp - mu)
        if worst != last_worst:
            switches += 1
            last_worst = worst
        violation = nlp.violation(y, c)
        if escapes < options.rest_escapes and violation <= options.tol_violation:
            # a resting iterate jumps to its motion stretched over the cycle, when that is no
            # worse (a move the merit accepts); the loop goes on from there afresh
            moved = stretched_rest(nlp, y, damages, options.tol_violation)
            if moved is not None:
                y, damages = moved
                f, g, worst = nlp.objective(y, damages)
                c, J = nlp.inequalities(y, damages)
                violation = nlp.violation(y, c)
                mu = np.zeros_like(mu)
                radius = options.initial_radius
                escapes += 1
        history.append(IterationRecord(f, violation))
        # a region collapsed by line searches that fail even at 1e-8 steps while a limit is still
        # broken would stay collapsed (the stationarity probe below needs a feasible iterate):
        # after COLLAPSED_ITERATIONS such iterations it starts again at its initial size
        broken_and_stuck = radius_used <= 1e-7 and alpha < 1.0 and violation > options.tol_violation
        collapsed = collapsed + 1 if broken_and_stuck else 0
        if collapsed >= COLLAPSED_ITERATIONS:
            radius, collapsed, stalls = options.initial_radius, 0, stalls + 1
        recent = [h.objective for h in history[-4:]]
        settled = len(recent) == 4 and max(recent) - min(recent) <= options.tol_objective * abs(recent[-1])
        # stationary: a small QP step not cut by a collapsed trust region (failed line searches
        # shrink it to ~1e-8 at an optimum and at a stall alike)
        inside = np.abs(d).max() < 0.5 * radius_used or radius_used >= options.min_stop_radius
        stationary = options.stop_on_step_alone and inside and np.abs(d).max() <= options.tol_step
        if violation <= options.tol_violation and settled and not stationary:
            # the objective stopped moving: an optimum, or a stall of the line search; a fresh
            # QP at radius 1 tells them apart (an optimum predicts no decrease there)
            H_here = hessian(y, mu, worst)
            probe = solve_qp(nlp, y, H_here, g, c, J, 1.0, penalty, options.qp_solver)
            if probe.step is not None:
                predicted = -(g @ probe.step + 0.5 * probe.step @ (H_here @ probe.step))
                stationary = predicted <= options.tol_stationary * abs(f)
                if not stationary:
                    radius = options.initial_radius
                    stalls, probe_stalls = stalls + 1, probe_stalls + 1
                if not stationary and probe_stalls > MAX_PROBE_STALLS:
                    return _finish(nlp, y, Status.OPTIMAL_INACCURATE, it, history, switches, start_f,
                                   start_violation,
                                   f"the objective settled (change {max(recent) - min(recent):.1e} over the last 3 "
                                   f"iterations) but a QP still predicts a relative decrease of "
                                   f"{predicted / abs(f):.1e} after {MAX_PROBE_STALLS} restarts of the trust region "
                                   f"({stalls} stalls restarted, {qp_retries} QPs retried, "
                                   f"{escapes} rest(s) stretched)")
        if violation <= options.tol_violation and stationary:
            return _finish(nlp, y, Status.OPTIMAL, it, history, switches, start_f, start_violation,
                           f"converged in {it} iterations (QP step {np.abs(d).max():.1e}, objective "
                           f"change {max(recent) - min(recent):.1e} over the last 3; {corrections} "
                           f"second-order corrections, {stalls} stalls restarted, {qp_retries} QPs retried, "
                           f"{escapes} rest(s) stretched)")
    return _finish(nlp, y, Status.MAX_ITER, options.maxiter, history, switches, start_f, start_violation,
                   f"stopped at the iteration limit {options.maxiter} ({corrections} second-order corrections, "
                   f"{stalls} stalls restarted, {qp_retries} QPs retried, "
                   f"{escapes} rest(s) stretched)")


def worse(goal: float, reference: float) -> bool:
    """Whether a result's goal (NLP.goal, lower is better) is worse than the start's."""
    return goal > reference + 1e-9 * abs(reference)


def _finish(nlp, y, status, it, history, switches, start_f, start_violation, message) -> RawResult:
    damages = nlp.damages(y)
    damage, goal = damages[0], nlp.goal(y, damages)
    violation = nlp.violation(y)
    extras = {"x": y[:nlp.n_x], "worst_joint_switches": switches, "max_violation": violation,
              "grid_damage": damage * nlp.d_ref}
    if status.success and (violation > max(1e-6, start_violation) or worse(goal, start_f)):
        return RawResult(Status.ERROR, None, nit=it, history=tuple(history),
                         extras={**extras, "last_retiming": nlp.grid.retiming(y[:nlp.n_x])},
                         message=message + f"; but the result is worse or less feasible than the start "
                                           f"(violation {violation:.1e}, objective {goal:.6f} vs {start_f:.6f})")
    retiming = nlp.grid.retiming(y[:nlp.n_x]) if status.success else None
    if not status.success:
        extras["last_retiming"] = nlp.grid.retiming(y[:nlp.n_x])
    return RawResult(status, retiming, objective=nlp.reported(goal), nit=it, history=tuple(history),
                     message=message + f"; the worst joint changed {switches} time(s)", extras=extras)


def add_time_points(nlp: TimeGridNLP, x: np.ndarray, steps: np.ndarray, taus: np.ndarray) -> None:
    """The default refinement: impose the limits also at (step, tau)."""
    nlp.grid.add_points(steps, taus)
    nlp.refresh()


def verified(nlp: TimeGridNLP, y0: np.ndarray, run, rounds: int, add_points=add_time_points) -> RawResult:
    """run(y, reference) until its result passes the dense check of every step; the worst point of
    every gap that breaks a limit is handed to add_points(nlp, x, steps, taus) and the solve continues
    from the last iterate."""
    y, total_it, added = y0, 0, 0
    reference = (nlp.goal(y0), nlp.violation(y0))
    for round_ in range(rounds + 1):
        raw = run(y, reference)
        total_it += raw.nit
        if not raw.status.success:
            return RawResult(raw.status, None, nit=total_it, message=raw.message, history=raw.history,
                             extras=raw.extras)
        x = raw.extras["x"]
        bad, taus, worst_ratio = nlp.grid.worst_violations(x)
        if bad.size == 0:
            return RawResult(raw.status, raw.retiming, objective=raw.objective, nit=total_it, history=raw.history,
                             message=raw.message + f"; {round_} refinement round(s), {added} points added, "
                                                   f"worst dense limit ratio {worst_ratio:.5f}",
                             extras={**raw.extras, "refine_rounds": round_, "dense_limit_ratio": worst_ratio})
        if round_ == rounds:  # no solve follows: the grid stays as this result was solved on
            break
        add_points(nlp, x, bad, taus)
        added += bad.size
        y = np.concatenate([x, y0[nlp.n_x:]]) if nlp.n > nlp.n_x else x
        if nlp.n > nlp.n_x:
            y[-1] = nlp.damages(y)[0].max()
    return RawResult(Status.MAX_ITER, None, nit=total_it, history=raw.history,
                     extras={**raw.extras, "last_retiming": nlp.grid.retiming(x)},
                     message=f"limits still exceeded between points after {rounds} refinement rounds "
                             f"(worst ratio {worst_ratio:.5f}); raise K or interior")


def restarted_without_rests(nlp: TimeGridNLP, y0: np.ndarray, run, rounds: int, restarts: int) -> RawResult:
    """verified(nlp, y0, run, rounds), then up to `restarts` times: if the solution (or, after a
    failure, the last iterate) rests at the start or the end of the cycle (s stays at 0 or 1 over
    whole steps), verified again from the same motion stretched over the whole cycle
    (Retiming.without_rests), keeping the new solution if it succeeds and the first did not or
    did worse. A rest costs
    time and saves no damage, so such a point is not the optimum, yet the SQP cannot leave it:
    leaving a rest moves every step at once, against the active bounds sd >= 0 of the resting
    steps. The loop's stretched_rest leaves a rest only when the stretched motion is no worse;
    this restart takes the worse start too and keeps what it converges to only if that is better
    (a stretch can be worse at every rest while the restart from it still ends higher).
    It starts on the grid's own points: those an earlier solve added are dropped."""
    nlp.drop_added_points()
    raw = verified(nlp, y0, run, rounds)
    best, total_it, done = raw, raw.nit, 0
    cycle_time_s = nlp.problem.cycle_time_s
    for _ in range(restarts):
        timing = best.retiming if best.status.success else best.extras.get("last_retiming")
        stretched = timing.without_rests(cycle_time_s) if timing is not None else None
        if stretched is None:
            break
        again = verified(nlp, nlp.start(nlp.grid.states_of(stretched)), run, rounds)
        total_it += again.nit
        done += 1
        if not again.status.success or (best.status.success and not worse(best.objective, again.objective)):
            break
        best = again
    if done == 0:
        return raw
    return replace(best, nit=total_it, message=best.message + f"; {done} restart(s) from the motion without its rests")
