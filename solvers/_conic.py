"""The convex back-end's conic program, assembled directly as Clarabel's sparse data.

solvers/convex_clarabel.py builds the scaled rows (presolve, tangents, damage weights) into a
ConicModel; this module turns it into Clarabel's standard form A x + s = h, s in the cones,
and states the same model once more in cvxpy (as_cvxpy), as the readable form it is tested
against. All quantities are scaled (b and a by 1 / b_ref, time by T_original, damage by d_ref).

Variables x = [beta (N), alpha (n_accel), root (N), t, y (N-1; none with time points),
v (one per damage point), p (one per held interval), u (one per time point) and, in the
elastic form, e];
the first 2N + n_accel ("core": beta, alpha, root) are the ones the linear and damage rows act
on. alpha is one path acceleration per interval (constant acceleration, n_accel = N - 1) or
per node (linear acceleration, n_accel = N; problems/s_grid.py).
    minimise t subject to
    zero         beta_{i+1} - beta_i - 2 ds alpha_i = 0                 (constant)
                 beta_{i+1} - beta_i - ds (alpha_i + alpha_{i+1}) = 0    (linear)
                 beta, alpha = their pinned values at the pinned nodes (the boundary rule)
    nonnegative  beta >= 0, root >= 0, the linear rows L core <= l (limits, speed caps),
                 sum_i y_i <= cycle (or the time points' row), sum_{r in joint j} v_r + constant_j <= t
    SOC(3)       ||(beta_i - 1, 2 root_i)|| <= beta_i + 1      i.e. root_i^2 <= beta_i
    SOC(3)       ||(y_i - z_i, 2 sqrt(2 ds))|| <= y_i + z_i,  z_i = root_i + root_{i+1},
                 i.e. y_i z_i >= 2 ds: y_i bounds the interval's time 2 ds / (sd_i + sd_{i+1})
    power(1/c)   (v_r, 1, w_r^(1/c) tau_r): |w_r^(1/c) tau_r| <= v_r^(1/c) 1^(1-1/c),
                 i.e. v_r >= w_r |tau_r|^c, with tau_r = T_r core + g_r the scaled torque
    held         sigma (B - beta) >= 0 on the whole of interval i (linear acceleration,
                 held_intervals, held_bound B, held_side sigma: +1 holds beta <= B, -1 beta >=
                 B): there beta is the quadratic with Bernstein coefficients beta_i, c_i =
                 beta_i + ds alpha_i, beta_{i+1}, and sigma (B - beta) = u (1-th)^2 + 2 m th (1-th)
                 + w th^2 (u, m, w = sigma (B - beta_i), sigma (B - c_i), sigma (B - beta_{i+1}))
                 is >= 0 on [0, 1] exactly when u, w >= 0 and m >= -sqrt(u w): with p_i, the
                 SOC(3) ||(u - w, 2 p_i)|| <= u + w (which also gives u, w >= 0) and m + p_i >= 0
                 (nonnegative).
    product      rho_r^2 <= Q_r, rho_r and Q_r affine in the core variables (products): one
                 SOC(3) (Q_r + 1, Q_r - 1, 2 rho_r) each (the rate restriction's AM-GM rows,
                 solvers/convex_clarabel.py).
Folding the quadrature weight w_r into the cone keeps one cone per damage point and no
extra linear row per point.

Time points (linear acceleration): the chord sum is the motion time of the constant
acceleration only. With time_points, the time row is sum_q weight_q u_q <= cycle over a
quadrature of the integral of ds / sqrt(b) (SGrid.time_points), u_q >= beta_q^(-1/2) by one
power(2/3) cone (u_q, beta_q, 1) each: u^(2/3) beta^(1/3) >= 1, i.e. u^2 beta >= 1. beta_q is
linear in the core variables and 1 / sqrt convex, so this is the convex model of the motion
time itself, not a linearisation of it; y and its cones are then left out.

The elastic form (elastic_price > 0) lets the limit rows marked `stretchable` stretch by one
shared e >= 0 at the price elastic_price e in the objective (an exact penalty: where the
rows can be met and the price exceeds their multipliers, e = 0). It is the SCP's way on where
its restriction at an iterate is empty (solvers/convex_clarabel.py): the step then moves
towards the limits instead of stopping.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass
from functools import cached_property

import clarabel
import numpy as np
import scipy.sparse as sp

from .base import Deadline, SolverOptionError, Status

#: Clarabel's statuses in the back-ends' vocabulary; the rest (iteration or time limit,
#: numerical trouble) are errors.
_STATUS = {
    "Solved": Status.OPTIMAL,
    "AlmostSolved": Status.OPTIMAL_INACCURATE,
    "PrimalInfeasible": Status.INFEASIBLE,
    "AlmostPrimalInfeasible": Status.INFEASIBLE,
}
#: cvxpy's statuses in Clarabel's words (the cvxpy fallback, ConicModel._solve_through_cvxpy).
_CVXPY_STATUS = {"optimal": "Solved", "optimal_inaccurate": "AlmostSolved", "infeasible": "PrimalInfeasible",
                 "infeasible_inaccurate": "AlmostPrimalInfeasible", "user_limit": "MaxTime"}
#: Which of two answers to keep, best first.
_RANK = [Status.OPTIMAL, Status.OPTIMAL_INACCURATE, Status.INFEASIBLE, Status.ERROR]


@dataclass(frozen=True)
class DamageRows:
    """One life joint's damage terms: sum_r weight_r |torque_map_r core + offset_r|^exponent
    + constant (scaled by d_ref), torque_map (rows, 3N - 1) over the core variables."""

    torque_map: sp.csr_matrix
    offset: np.ndarray
    weight: np.ndarray
    exponent: float
    constant: float

    @cached_property
    def power_cone_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(rows, core columns, values, h) of the power cones' third rows, -w^(1/c) T core, and
        of every cone's h = (0, 1, w^(1/c) offset), three rows per point; the same in every SCP
        step, so gathered once. The first rows (-v_r) depend on the model's layout."""
        root_w = self.weight ** (1.0 / self.exponent)
        torque = self.torque_map.tocoo()
        h = np.column_stack([np.zeros(root_w.size), np.ones(root_w.size), root_w * self.offset]).ravel()
        return 3 * torque.row + 2, torque.col, -root_w[torque.row] * torque.data, h


@dataclass(frozen=True)
class ProductRows:
    """Rows rho_r^2 <= Q_r with rho = rho_map core + rho_0 and Q = q_map core + q_0 affine over the
    core variables (maps (rows, n_core)); in the elastic form Q_r gains stretch_r e. Each is one
    SOC(3), (Q + 1, Q - 1, 2 rho): (Q + 1)^2 - (Q - 1)^2 = 4 Q >= 4 rho^2."""

    rho_map: sp.csr_matrix
    rho_0: np.ndarray
    q_map: sp.csr_matrix
    q_0: np.ndarray
    stretch: np.ndarray

    def __len__(self) -> int:
        return self.rho_0.size

    def subset(self, keep: np.ndarray) -> ProductRows:
        return ProductRows(self.rho_map[keep], self.rho_0[keep], self.q_map[keep], self.q_0[keep],
                           self.stretch[keep])

    def excess(self, core: np.ndarray, stretch: float = 0.0) -> np.ndarray:
        """rho^2 - Q at the core variables (<= 0 where a row holds)."""
        rho = self.rho_map @ core + self.rho_0
        return rho ** 2 - (self.q_map @ core + self.q_0 + self.stretch * stretch)


@dataclass(frozen=True)
class ConicModel:
    """The scaled convex program on n_nodes nodes: linear rows limit_rows core <= limit_bound,
    the cycle-time budget `cycle` and the damage rows of every life joint; `linear` for the
    linear acceleration (alpha at the nodes), with alpha = 0 at pinned_accel_nodes."""

    n_nodes: int
    ds: float
    cycle: float
    limit_rows: sp.csr_matrix
    limit_bound: np.ndarray
    damage: tuple[DamageRows, ...]
    pinned_nodes: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=int))
    pinned_beta: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    linear: bool = False
    pinned_accel_nodes: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=int))
    stretchable: np.ndarray | None = None   # bool per limit row: may stretch in the elastic form
    elastic_price: float = 0.0              # > 0: the elastic form (module docstring)
    #: Coefficients over the core variables added to the cycle-time row, sum y + time_slope
    #: core <= cycle (the linear acceleration's first-order time correction); None: none.
    time_slope: np.ndarray | None = None
    #: The linear acceleration's model time (module docstring, "time points"): beta at each
    #: quadrature point as rows over the core variables, and the points' weights; the time row
    #: is then sum_q weight_q u_q + time_slope core <= cycle with u_q >= beta_q^(-1/2), and the
    #: chord cones (y) are left out. None: the chord sum.
    time_points: sp.csr_matrix | None = None
    time_weights: np.ndarray | None = None
    #: Intervals (linear acceleration) whose quadratic beta is held on one side of held_bound
    #: (scaled; held_side +1: below it, -1: above it) on the whole interval, not only at the
    #: check points (module docstring, "held").
    held_intervals: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=int))
    held_bound: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    held_side: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    #: Rows rho^2 <= Q over the core variables (module docstring, "product"); None: none.
    products: ProductRows | None = None

    @property
    def elastic(self) -> bool:
        return self.elastic_price > 0.0

    @property
    def _stretchable(self) -> np.ndarray:
        """Which limit rows may stretch in the elastic form (all of them if none are marked)."""
        return np.ones(self.limit_rows.shape[0], bool) if self.stretchable is None else self.stretchable

    @property
    def n_accel(self) -> int:
        return self.n_nodes if self.linear else self.n_nodes - 1

    @property
    def n_core(self) -> int:
        return 2 * self.n_nodes + self.n_accel

    @property
    def n_zero(self) -> int:
        """Rows of the zero cone: the steps between the nodes and the pins."""
        return self.n_nodes - 1 + len(self.pinned_nodes) + len(self.pinned_accel_nodes)

    @property
    def n_products(self) -> int:
        return 0 if self.products is None else len(self.products)

    # --- Clarabel's standard form --------------------------------------------------------
    def clarabel_data(self):
        """(P, q, A, h, cones) of Clarabel's DefaultSolver for this model. A is gathered as one
        list of triplets, each block's rows after the last (_Triplets), and converted once."""
        return self._assembled()[0]

    def _assembled(self):
        """(clarabel_data, rows): rows["limits"] and rows["products"] are the first rows in A
        of the limit rows and of the product cones, counted as A is gathered, so reading their
        multipliers out of Clarabel's z cannot drift from the assembly."""
        N, ds = self.n_nodes, self.ds
        n_v = sum(d.offset.size for d in self.damage)
        i_beta, i_alpha, i_root = 0, N, N + self.n_accel
        timed = self.time_points is not None
        n_y = 0 if timed else N - 1
        i_t, i_y = self.n_core, self.n_core + 1
        i_v = i_y + n_y
        held, bound = np.asarray(self.held_intervals, dtype=int), np.asarray(self.held_bound, dtype=float)
        side = np.asarray(self.held_side, dtype=float)
        n_held = held.size
        i_p = i_v + n_v   # the held intervals' p
        n_u = self.time_points.shape[0] if timed else 0
        i_u = i_p + n_held   # the time points' u
        i_e = i_u + n_u   # the stretch e (elastic form only), x's last
        n_x = i_e + int(self.elastic)
        nodes, ints = np.arange(N), np.arange(N - 1)
        a = _Triplets()
        # zero cone: beta_{i+1} - beta_i - 2 ds alpha_i = 0 (linear: - ds (alpha_i + alpha_{i+1}))
        cols = [i_beta + ints + 1, i_beta + ints, i_alpha + ints] + ([i_alpha + ints + 1] if self.linear else [])
        step = [np.full(2 * (N - 1), -ds)] if self.linear else [np.full(N - 1, -2.0 * ds)]
        a.add(np.tile(ints, len(cols)), np.concatenate(cols),
              np.concatenate([np.ones(N - 1), -np.ones(N - 1)] + step), N - 1, 0.0)
        # and beta_k = pinned_beta at the pinned nodes, alpha_k = 0 at the pinned accelerations
        pins = np.asarray(self.pinned_nodes, dtype=int)
        a.add(np.arange(pins.size), i_beta + pins, np.ones(pins.size), pins.size, self.pinned_beta)
        accel_pins = np.asarray(self.pinned_accel_nodes, dtype=int)
        a.add(np.arange(accel_pins.size), i_alpha + accel_pins, np.ones(accel_pins.size), accel_pins.size, 0.0)
        # nonnegative cone: -beta <= 0, -root <= 0, the linear rows (less e where elastic), the
        # time budget, the damage sums (and -e <= 0)
        a.add(nodes, i_beta + nodes, -np.ones(N), N, 0.0)
        a.add(nodes, i_root + nodes, -np.ones(N), N, 0.0)
        limits = self.limit_rows.tocoo()
        n_limits = limits.shape[0]
        first_rows = {"limits": a.n_rows}
        rows, cols, vals = [limits.row], [limits.col], [limits.data]
        if self.elastic:
            stretched = np.flatnonzero(self._stretchable)
            rows, cols = rows + [stretched], cols + [np.full(stretched.size, i_e)]
            vals = vals + [-np.ones(stretched.size)]
        a.add(np.concatenate(rows), np.concatenate(cols), np.concatenate(vals), n_limits, self.limit_bound)
        slope = np.zeros(0) if self.time_slope is None else self.time_slope
        sloped = np.flatnonzero(slope)
        time_cols, time_vals = ((i_u + np.arange(n_u), self.time_weights) if timed
                                else (i_y + ints, np.ones(N - 1)))
        a.add(np.zeros(time_cols.size + sloped.size, dtype=int), np.concatenate([time_cols, sloped]),
              np.concatenate([time_vals, slope[sloped]]), 1, self.cycle)
        start = i_v
        for d in self.damage:
            k = d.offset.size
            a.add(np.zeros(k + 1, dtype=int), np.concatenate([start + np.arange(k), [i_t]]),
                  np.concatenate([np.ones(k), [-1.0]]), 1, -d.constant)
            start += k
        if not self.damage:   # a feasibility model (the SCP's relaxation): t >= 0 bounds it
            a.add([0], [i_t], [-1.0], 1, 0.0)
        if self.elastic:
            a.add([0], [i_e], [-1.0], 1, 0.0)
        # the held intervals' middle coefficient, m + p >= 0: sigma (beta_i + ds alpha_i) - p_i <= sigma B
        held_rows = np.arange(n_held)
        a.add(np.tile(held_rows, 3), np.concatenate([i_beta + held, i_alpha + held, i_p + held_rows]),
              np.concatenate([side, side * ds, -np.ones(n_held)]), n_held, side * bound)
        n_nonneg = 2 * N + n_limits + 1 + max(len(self.damage), 1) + int(self.elastic) + n_held
        # SOC(3) per node: s = (beta_i + 1, beta_i - 1, 2 root_i)
        r3 = 3 * nodes
        a.add(np.concatenate([r3, r3 + 1, r3 + 2]), np.concatenate([i_beta + nodes, i_beta + nodes, i_root + nodes]),
              np.concatenate([-np.ones(N), -np.ones(N), np.full(N, -2.0)]), 3 * N, np.tile([1.0, -1.0, 0.0], N))
        # SOC(3) per interval: s = (y_i + z_i, y_i - z_i, 2 sqrt(2 ds)), z_i = root_i + root_{i+1}
        chords = np.arange(n_y)
        r3 = 3 * chords
        a.add(np.concatenate([r3, r3, r3, r3 + 1, r3 + 1, r3 + 1]),
              np.tile(np.concatenate([i_y + chords, i_root + chords, i_root + chords + 1]), 2),
              np.concatenate([-np.ones(3 * n_y), -np.ones(n_y), np.ones(2 * n_y)]),
              3 * n_y, np.tile([0.0, 0.0, 2.0 * np.sqrt(2.0 * ds)], n_y))
        # SOC(3) per held interval: s = (u + w, u - w, 2 p) = (sigma (2 B - beta_i - beta_{i+1}),
        # sigma (beta_{i+1} - beta_i), 2 p)
        r3 = 3 * held_rows
        a.add(np.concatenate([r3, r3, r3 + 1, r3 + 1, r3 + 2]),
              np.concatenate([i_beta + held, i_beta + held + 1, i_beta + held, i_beta + held + 1, i_p + held_rows]),
              np.concatenate([side, side, side, -side, np.full(n_held, -2.0)]),
              3 * n_held, np.column_stack([2.0 * side * bound, np.zeros(n_held), np.zeros(n_held)]).ravel())
        # SOC(3) per product row: s = (Q + 1, Q - 1, 2 rho) (+ stretch e in the first two where elastic)
        n_prod = self.n_products
        first_rows["products"] = a.n_rows
        if n_prod:
            pr = self.products
            q, rho = pr.q_map.tocoo(), pr.rho_map.tocoo()
            r3 = 3 * np.arange(n_prod)
            rows = [3 * q.row, 3 * q.row + 1, 3 * rho.row + 2]
            cols, vals = [q.col, q.col, rho.col], [-q.data, -q.data, -2.0 * rho.data]
            if self.elastic:
                rows, cols = rows + [r3, r3 + 1], cols + [np.full(n_prod, i_e)] * 2
                vals = vals + [-pr.stretch, -pr.stretch]
            a.add(np.concatenate(rows), np.concatenate(cols), np.concatenate(vals), 3 * n_prod,
                  np.column_stack([pr.q_0 + 1.0, pr.q_0 - 1.0, 2.0 * pr.rho_0]).ravel())
        # power cones per damage point: s = (v_r, 1, w_r^(1/c) tau_r)
        start, cones_pow = i_v, []
        for d in self.damage:
            k = d.offset.size
            rows, cols, vals, h = d.power_cone_rows
            a.add(np.concatenate([3 * np.arange(k), rows]), np.concatenate([start + np.arange(k), cols]),
                  np.concatenate([-np.ones(k), vals]), 3 * k, h)
            cones_pow += [clarabel.PowerConeT(1.0 / d.exponent)] * k
            start += k
        # power(2/3) cones per time point: s = (u_q, beta_q, 1)
        if timed:
            points = self.time_points.tocoo()
            a.add(np.concatenate([3 * np.arange(n_u), 3 * points.row + 1]),
                  np.concatenate([i_u + np.arange(n_u), points.col]),
                  np.concatenate([-np.ones(n_u), -points.data]), 3 * n_u, np.tile([0.0, 0.0, 1.0], n_u))
        A, h = a.matrix(n_x)
        cones = ([clarabel.ZeroConeT(self.n_zero), clarabel.NonnegativeConeT(n_nonneg)]
                 + [clarabel.SecondOrderConeT(3)] * (N + n_y + n_held + n_prod) + cones_pow
                 + [clarabel.PowerConeT(2.0 / 3.0)] * n_u)
        q = np.zeros(n_x)
        q[i_t] = 1.0
        if self.elastic:
            q[i_e] = self.elastic_price
        return (sp.csc_matrix((n_x, n_x)), q, A, h, cones), first_rows

    def solve(self, tries: tuple[clarabel.DefaultSettings, ...], deadline: Deadline | None = None,
              accept: tuple[Status, ...] = (Status.OPTIMAL,)) -> ConicSolution:
        """Clarabel on this model with the first settings of `tries`; while its answer's status
        is not in `accept`, again with the next ones, and where none gave such an answer
        (AlmostSolved included), through cvxpy (the best-ranked answer is returned, the total
        time and iterations counted). A caller that only needs a point to go on from, or that
        answers an empty model by solving another, accepts more (OPTIMAL_INACCURATE,
        INFEASIBLE): every further try is a whole solve for accuracy it does not use. Each try
        gets at most the time the deadline leaves (Clarabel's time_limit; its status is then
        MaxTime)."""
        (P, q, A, h, cones), first_rows = self._assembled()
        best, seconds, iterations = None, 0.0, 0
        for settings in tries:
            own_limit = settings.time_limit
            if deadline is not None:
                settings.time_limit = min(own_limit, deadline.remaining_s())
            try:
                solution = clarabel.DefaultSolver(P, q, A, h, cones, settings).solve()
            finally:
                settings.time_limit = own_limit
            seconds, iterations = seconds + solution.solve_time, iterations + solution.iterations
            start, p0 = first_rows["limits"], first_rows["products"]
            z, n_limits = np.asarray(solution.z), self.limit_rows.shape[0]
            answer = ConicSolution(self, str(solution.status), np.asarray(solution.x), seconds, iterations,
                                   settings, z[start:start + n_limits], float(z[start + n_limits]),
                                   z[p0:p0 + 3 * self.n_products].reshape(-1, 3))
            if best is None or _RANK.index(answer.status) < _RANK.index(best.status):
                best = answer
            if best.status in accept:
                break
        if best.status not in accept and (deadline is None or not deadline.expired()):
            answer = self._solve_through_cvxpy(deadline)
            seconds, iterations = seconds + answer.solve_time_s, iterations + answer.iterations
            if _RANK.index(answer.status) < _RANK.index(best.status):
                best = answer
        return dataclasses.replace(best, solve_time_s=seconds, iterations=iterations)

    def _solve_through_cvxpy(self, deadline: Deadline | None) -> ConicSolution:
        """The last resort where every try on the power-cone form stopped short: the same model
        through cvxpy (as_cvxpy: its exact SOC tower for |tau|^c), which Clarabel solves on models
        where its power cones stall (seen: InsufficientProgress on a multi-motion cycle whose
        lightly loaded joint has damage weights spanning many decades)."""
        import cvxpy as cp

        problem, beta, alpha, t, limits = self.as_cvxpy()
        limit = {} if deadline is None or not np.isfinite(deadline.remaining_s()) else {
            "time_limit": deadline.remaining_s()}
        try:
            with warnings.catch_warnings():   # 10/3 is rational: cvxpy's SOC tower is exact
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=cp.CLARABEL, **limit)
        except cp.error.SolverError:
            return ConicSolution(self, "cvxpy: solver error", np.zeros(0), 0.0, 0)
        stats = problem.solver_stats
        status = _CVXPY_STATUS.get(problem.status, "cvxpy: " + str(problem.status))
        x = np.zeros(self.n_core + 1)
        if beta.value is not None:
            x[:self.n_nodes], x[self.n_core] = beta.value, t.value
            x[self.n_nodes:self.n_nodes + self.n_accel] = alpha.value
        duals = None if limits.dual_value is None else np.asarray(limits.dual_value, dtype=float)
        return ConicSolution(self, status, x, float(stats.solve_time or 0.0), int(stats.num_iters or 0),
                             limit_duals=duals)

    # --- the same model in cvxpy (the readable statement; tests/test_convex.py) ---------------
    def as_cvxpy(self):
        """(cvxpy Problem, beta, alpha, t Variables, the limit rows' Constraint) of the same
        model, cvxpy's own canonicalisation (SOC for sqrt and 1/x, its exact SOC tower for
        |tau|^c with rational c)."""
        import cvxpy as cp

        N, ds = self.n_nodes, self.ds
        beta = cp.Variable(N, nonneg=True, name="b_scaled")
        alpha = cp.Variable(self.n_accel, name="a_scaled")
        root = cp.Variable(N, nonneg=True, name="sqrt_b_scaled")
        t = cp.Variable(name="worst_damage_scaled")
        core = cp.hstack([beta, alpha, root])
        step = ds * (alpha[:-1] + alpha[1:]) if self.linear else 2.0 * ds * alpha
        limits, objective = self.limit_rows @ core, t
        if self.elastic:
            stretch = cp.Variable(nonneg=True, name="stretch")
            limits = limits - self._stretchable.astype(float) * stretch
            objective = t + self.elastic_price * stretch
        limit_rows = limits <= self.limit_bound
        time = (self.time_weights @ cp.power(self.time_points @ core, -0.5) if self.time_points is not None
                else cp.sum(2.0 * ds * cp.inv_pos(root[:-1] + root[1:])))
        cons = [beta[1:] - beta[:-1] == step,
                root <= cp.sqrt(beta),
                time + (0.0 if self.time_slope is None else self.time_slope @ core) <= self.cycle,
                limit_rows]
        if len(self.pinned_nodes):
            cons.append(beta[self.pinned_nodes] == self.pinned_beta)
        if len(self.pinned_accel_nodes):
            cons.append(alpha[self.pinned_accel_nodes] == 0.0)
        if self.n_products:   # the module docstring's "product" rows
            pr = self.products
            q = pr.q_map @ core + pr.q_0 + (pr.stretch * stretch if self.elastic else 0.0)
            cons.append(cp.SOC(q + 1.0, cp.vstack([q - 1.0, 2.0 * (pr.rho_map @ core + pr.rho_0)]), axis=0))
        if len(self.held_intervals):   # the module docstring's "held" intervals
            i, bound = np.asarray(self.held_intervals, dtype=int), np.asarray(self.held_bound, dtype=float)
            side = np.asarray(self.held_side, dtype=float)
            p = cp.Variable(i.size, name="held_slack")
            u, w = cp.multiply(side, bound - beta[i]), cp.multiply(side, bound - beta[i + 1])
            m = cp.multiply(side, bound - beta[i] - ds * alpha[i])
            cons += [cp.SOC(u + w, cp.vstack([u - w, 2.0 * p]), axis=0), m + p >= 0.0]
        for d in self.damage:
            cons.append(d.weight @ cp.power(cp.abs(d.torque_map @ core + d.offset), d.exponent) + d.constant <= t)
        if not self.damage:
            cons.append(t >= 0.0)
        return cp.Problem(cp.Minimize(objective), cons), beta, alpha, t, limit_rows


class _Triplets:
    """Clarabel's A and h gathered block by block: each block's (row, column, value) entries
    with rows counted from its first, placed after the blocks before it."""

    def __init__(self):
        self._rows, self._cols, self._vals, self._h, self._n_rows = [], [], [], [], 0

    @property
    def n_rows(self) -> int:
        """Rows gathered so far: the first row of the next block."""
        return self._n_rows

    def add(self, rows, cols, vals, n_rows: int, h) -> None:
        self._rows.append(np.asarray(rows, dtype=np.int64) + self._n_rows)
        self._cols.append(np.asarray(cols, dtype=np.int64))
        self._vals.append(np.asarray(vals, dtype=float))
        self._h.append(np.broadcast_to(np.asarray(h, dtype=float), (n_rows,)))
        self._n_rows += n_rows

    def matrix(self, n_cols: int) -> tuple[sp.csc_matrix, np.ndarray]:
        """(A, h): A (rows, n_cols) in CSC, the entries of one place summed, zeros dropped (the
        row maps carry the zero coefficients of absent terms; Clarabel would factor them)."""
        A = sp.csc_matrix((np.concatenate(self._vals), (np.concatenate(self._rows), np.concatenate(self._cols))),
                          shape=(self._n_rows, n_cols))
        A.eliminate_zeros()
        return A, np.concatenate(self._h)


@dataclass(frozen=True)
class ConicSolution:
    """Clarabel's answer on a ConicModel: its status name, x, its own solve time [s] and
    iterations, and the settings of the try that gave it (None: the cvxpy fallback)."""

    model: ConicModel
    clarabel_status: str
    x: np.ndarray
    solve_time_s: float
    iterations: int
    settings: clarabel.DefaultSettings | None = dataclasses.field(default=None, repr=False, compare=False)
    #: The multiplier z_r >= 0 of each limit row: relaxing row r by d lowers the optimum by
    #: about z_r d (None: unknown, a solver error).
    limit_duals: np.ndarray | None = dataclasses.field(default=None, repr=False, compare=False)
    #: The cycle-time row's multiplier (None: unknown, the cvxpy fallback or a solver error).
    time_dual: float | None = dataclasses.field(default=None, repr=False, compare=False)
    #: Each product row's SOC multiplier (rows, 3): relaxing its Q by d lowers the optimum by
    #: about (z_0 + z_1) d (None: unknown).
    product_duals: np.ndarray | None = dataclasses.field(default=None, repr=False, compare=False)

    def time_alone_s(self) -> float:
        """Wall seconds of Clarabel alone on this answer's model with the settings that gave it,
        its set-up (equilibration, KKT factorisation) and solve, the data assembled beforehand
        and untimed: the back-end's floor (solvers/base.py, InnerSolve). For the cvxpy fallback,
        Clarabel's own time on cvxpy's data, that path once more."""
        if self.settings is None:
            return self.model._solve_through_cvxpy(None).solve_time_s
        data = self.model.clarabel_data()
        start = time.perf_counter()
        clarabel.DefaultSolver(*data, self.settings).solve()
        return time.perf_counter() - start

    @property
    def status(self) -> Status:
        return _STATUS.get(self.clarabel_status, Status.ERROR)

    @property
    def beta(self) -> np.ndarray:
        return self.x[:self.model.n_nodes]

    @property
    def alpha(self) -> np.ndarray:
        return self.x[self.model.n_nodes:self.model.n_nodes + self.model.n_accel]

    @property
    def objective(self) -> float:
        """The scaled worst damage t."""
        return float(self.x[self.model.n_core])

    @property
    def stretch(self) -> float:
        """The elastic form's stretch e of the limit rows (0 otherwise, and for the cvxpy
        fallback, which does not report it: taken as stretched where the form is elastic)."""
        if not self.model.elastic:
            return 0.0
        return float(self.x[-1]) if self.settings is not None else np.inf


#: Ruiz equilibration's widest scalings (Clarabel's own are 1e-4 to 1e4), for the strong tries.
WIDE_SCALINGS = {"equilibrate_min_scaling": 1e-8, "equilibrate_max_scaling": 1e8}
#: Clarabel's tries on each model, in order (each with the back-end's `clarabel` option on top);
#: each later try runs only where the earlier ones ended in a status the caller does not
#: accept (ConicModel.solve), and a try that solved goes first from then on
#: (ConvexClarabel._conic_solve).
#: Chosen on the models the convex back-end solved on the embedded problems (small to large
#: grids, with and without rate limits) and on a UR10 and a Panda (three motions each), by
#: the Clarabel time of the whole chain and the models it left to cvxpy, then checked on
#: further cases (docs/solvers.md, "Clarabel's tries", has the counts):
#: - a strong equilibration (wide scalings, many passes) without iterative refinement of the
#:   KKT solves: on these models the refinement cost a large share of each solve and saved no
#:   iterations. It comes first as it did before: on a UR10's moves it solved the first step
#:   where the others took several tries and a second step;
#: - Clarabel's own equilibration, and a step of at most 0.9 of the way to the cones'
#:   boundary (Clarabel's is 0.99), which solved most models the first stopped short on;
#: - without equilibration (the model is scaled by hand), which solved most of the rest;
#: - the wide scalings with few passes;
#: - without equilibration with the refinement, the last before cvxpy.
#: The second try before was the first with the refinement, which failed where the first had.
TRIES = ({**WIDE_SCALINGS, "equilibrate_max_iter": 50, "iterative_refinement_enable": False},
         {"iterative_refinement_enable": False, "max_step_fraction": 0.9},
         {"equilibrate_enable": False, "iterative_refinement_enable": False},
         {**WIDE_SCALINGS, "equilibrate_max_iter": 10, "iterative_refinement_enable": False},
         {"equilibrate_enable": False})


def _effect(settings: dict) -> dict:
    """A try's settings without those that do nothing in it: the equilibration's passes and
    scalings where the equilibration is off (so that tries differing only there run once)."""
    if settings.get("equilibrate_enable", True):
        return settings
    return {name: value for name, value in settings.items()
            if not name.startswith("equilibrate_") or name == "equilibrate_enable"}


def clarabel_settings(options: dict | None, verbose: bool) -> tuple[clarabel.DefaultSettings, ...]:
    """Clarabel's settings for each of TRIES with the back-end's `clarabel` option (setting
    name: value) applied on top; tries the option makes alike (_effect) run once."""
    options = dict(options or {})
    tries, effects = [], []
    for base in TRIES:
        merged = {**base, **options}
        if _effect(merged) in effects:
            continue
        settings = clarabel.DefaultSettings()
        settings.verbose = bool(verbose)
        for name, value in merged.items():
            if not hasattr(settings, name):
                raise SolverOptionError(f"convex: Clarabel has no setting {name!r} (option clarabel)")
            setattr(settings, name, value)
        tries.append(settings)
        effects.append(_effect(merged))
    return tuple(tries)
