"""The time-grid NLP, shared by the time-grid back-ends (sqp-sparse, sqp-dense, slsqp, ipopt).

NLP (problems/time_grid.py, scaled variables x; bounds 0 <= S <= 1, 0 <= V <= kappa T0 / min(T0, T)):
    objective "worst", form "paper":    minimise d_i(x) = D_i(x) / d_ref, i = argmax_i D_i at the
                                         current iterate (eq. 12)
    objective "worst", form "epigraph": minimise t  s.t.  d_i(x) <= t  for every life joint
    objective "sum" (paper form only):  minimise -sum_i (1 / d_i(x)) / sum_i (1 / d_i(x0)), i.e.
        maximise the sum of lives L_i = T / D_i relative to the start's; its Hessian keeps the
        block-diagonal part sum_i d_i^-2 Hess d_i / ref and drops the dense rank-one terms
        -2 d_i^-3 grad d_i grad d_i^T / ref (negative definite: the model stays convex)
    subject to E x = e (exact dynamics, s_0 = 0, s_K = 1) and c(x) <= 0: drive torque / limit
    - 1 (both signs) and speed / limit - 1 at every point; where the robot has them, joint
    acceleration / limit - 1, jerk / limit - 1 and drive-torque rate / limit - 1 (both signs;
    TimeGrid.kinematic_points, TimeGrid.torque_rate_values).
The NLP holds the bounds, the dynamics rows, the limit rows with their sparse Jacobians and the
one-step Hessian blocks of the Lagrangian (eq. 13); each back-end brings its own method.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..models.errors import SolverOptionError
from .problem import Problem
from .time_grid import TimeGrid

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
        #: the sum objective's scale, the start's sum of scaled lives (the worst life needs none:
        #: there a joint the start does not load has no finite life to sum)
        self.sum_ref = float(np.sum(self.d_ref / start_damage)) if problem.objective == "sum" else 1.0
        robot = problem.robot
        self.tau_max, self.speed_max = robot.torque_max_nm, robot.speed_max_rad_s
        self.accel_max = robot.accel_max_rad_s2[np.isfinite(robot.accel_max_rad_s2)]
        self.jerk_max = robot.jerk_max_rad_s3[np.isfinite(robot.jerk_max_rad_s3)]
        self.torque_rate_max = robot.torque_rate_max_nm_s[np.isfinite(robot.torque_rate_max_nm_s)]
        lb = np.full(self.n, -np.inf)
        ub = np.full(self.n, np.inf)
        lb[0:self.n_x:4], ub[0:self.n_x:4] = 0.0, 1.0
        lb[1:self.n_x:4], ub[1:self.n_x:4] = 0.0, problem.path_speed_max * problem.original_cycle_time_s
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
        """The (step, maps) of the acceleration rows and of the jerk rows (TimeGrid.kinematic_points);
        the torque-rate rows are at the jerk rows' points."""
        return self.grid.kinematic_points("accel"), self.grid.kinematic_points("jerk")

    def _optional_limits(self, x):
        """(points, limits, values, hessians) of each optional limit the robot has, in the row
        order: acceleration, jerk, drive-torque rate; values(points) gives (value, gradient),
        hessians(points) the second derivatives (TimeGrid)."""
        grid = self.grid
        accel_points, jerk_points = self.kinematic_blocks()
        kinds = ((accel_points, self.accel_max, lambda p: grid.kinematic_values(x, p)[0:2],
                  lambda p: grid.kinematic_hessians(x, p)[0]),
                 (jerk_points, self.jerk_max, lambda p: grid.kinematic_values(x, p)[2:4],
                  lambda p: grid.kinematic_hessians(x, p)[1]),
                 (jerk_points, self.torque_rate_max, lambda p: grid.torque_rate_values(x, p),
                  lambda p: grid.torque_rate_hessians(x, p)))
        return [kind for kind in kinds if kind[1].size]

    def inequalities(self, y, damages=None):
        """(c, sparse Jacobian J): c <= 0. Rows: torque up, torque down, speed (point-major), then
        the acceleration rows up and down, the jerk rows up and down and the drive-torque-rate
        rows up and down (joints with such limits, point-major), then the epigraph rows D_i - t
        (epigraph form only), then the linear path rows G y - h."""
        grid, x = self.grid, y[:self.n_x]
        pv = grid.point_values(x)
        d_tau = grid.chain_sparse(pv.dtau / self.tau_max[None, :, None])
        d_speed = grid.chain_sparse(pv.dspeed / self.speed_max[None, :, None])
        c = [(pv.tau_up / self.tau_max - 1.0).ravel(), (-pv.tau_lo / self.tau_max - 1.0).ravel(),
             (pv.speed / self.speed_max - 1.0).ravel()]
        J = [d_tau, -d_tau, d_speed]
        for points, limit, values, _ in self._optional_limits(x):
            value, grad = values(points)
            value, grad = value / limit, grad / limit[None, :, None]
            d_value = grid.chain_sparse(grad, points)
            c += [(value - 1.0).ravel(), (-value - 1.0).ravel()]
            J += [d_value, -d_value]
        if self.form == "epigraph":   # D_i - t: the damage gradients and -1 in t's column
            value, grad = damages if damages is not None else self.damages(y)
            c.append(value - y[-1])
            J.append(sp.csr_matrix(np.hstack([grad, -np.ones((grad.shape[0], 1))])))
        c.append(self.G @ y[:self.n_x] - self.h)
        J.append(self.G)
        return np.concatenate(c), sp.vstack([self._widened(part) for part in J], format="csr")

    def _widened(self, rows: sp.csr_matrix) -> sp.csr_matrix:
        """Rows in x's columns as rows in y's (t's column empty), sharing their arrays: stacking
        the Jacobian with t's column (sp.hstack) copied every entry once more per call."""
        if rows.shape[1] == self.n:
            return rows
        return sp.csr_matrix((rows.data, rows.indices, rows.indptr), shape=(rows.shape[0], self.n))

    def lagrangian_blocks(self, y, mu: np.ndarray, worst: int) -> np.ndarray:
        """The K one-step 4 x 4 Hessian blocks of the Lagrangian (eq. 13) for multipliers mu of
        the inequalities (and, in the epigraph form, of the damage rows)."""
        grid = self.grid
        x = y[:self.n_x]
        h_tau, h_speed = grid.limit_hessians(x)
        n_pts, n = h_tau.shape[:2]
        m_up, m_lo, m_sp = (mu[k * n_pts * n:(k + 1) * n_pts * n].reshape(n_pts, n) for k in range(3))
        per_point = (np.einsum("pj,pjab->pab", (m_up - m_lo) / self.tau_max, h_tau)
                     + np.einsum("pj,pjab->pab", m_sp / self.speed_max, h_speed))
        blocks = grid.step_blocks(per_point)
        offset = 3 * n_pts * n
        for points, limit, _, hessians in self._optional_limits(x):
            rows = points[0].size * limit.size
            m_kin_up, m_kin_lo = (mu[offset + k * rows:offset + (k + 1) * rows].reshape(-1, limit.size)
                                  for k in range(2))
            blocks += grid.step_blocks(np.einsum("pj,pjab->pab", (m_kin_up - m_kin_lo) / limit, hessians(points)),
                                       points=points)
            offset += 2 * rows
        h_density = grid.density_hessians(x)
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

