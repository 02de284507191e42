"""The convex global reference: the life-optimal problem on the s grid, solved by Clarabel.

With b = sd^2 and a = sdd (docs/design.md, the life) every torque on the s grid is affine in
(a, b) (problems/s_grid.py), |tau|^c is convex, and the cycle time
sum 2 ds / (sqrt b_i + sqrt b_{i+1}) is convex: for the `worst` objective the problem is
convex and its optimum is global.
    minimise   t
    subject to damage_j(a, b) / d_ref <= t                 (each life joint)
               -tau_max <= tau_drv(a, b) <= tau_max        (every check point of every interval)
               -acc_max <= f' a + f'' b <= acc_max         (joints with an acceleration limit)
               b_p <= b_max_p                              (speed limits, path-speed cap)
               b_{i+1} - b_i = 2 ds a_i,  sum_i 2 ds / (r_i + r_{i+1}) <= T,  r <= sqrt(b),  b >= 0
               b = 1 / T_original^2 at the nodes of an end interval where the original moves
               (the boundary rule, problems/boundaries.py: SGrid.pinned_nodes)
Scaling: b and a by 1 / T_original^2, each torque row by its limit, each joint's damage
terms by its peak |tau_out| on the original timing, damages by the original's worst.
Keeping a as a variable (instead of a = (b_{i+1} - b_i) / (2 ds) substituted into every row)
avoids 1/ds coefficients that made Clarabel stall from K = 500. Rows that no timing within
the path-speed cap can push to a limit are left out, and a damage term whose torque cannot
change is a constant: a near-empty (1e-12) row made Clarabel fail at K = 200.
The conic program is assembled directly as Clarabel's sparse data (solvers/_conic.py):
|tau|^c by one 3-D power cone per damage point with the quadrature weight folded in, SOCs for
r <= sqrt(b) and the interval times. The damage rows are built once in set-up; each SCP step
and refinement round rebuilds only the limit rows (sparse assembly, no canonicalisation).
ConicModel.as_cvxpy states the same model in cvxpy, the readable form a test holds it to.
Points per interval (option interior, by default interior_points(K)): chosen by the life the
1 kHz evaluator judges against the number of points, not by the quadrature's own error.
Viscous friction adds fv f' sqrt(b) to tau_drv: on the side of a limit where that term is
concave it is replaced by its tangent at the last iterate (an upper bound of sqrt), on the
other side by r (a lower bound): a conservative restriction, re-solved until the objective
stops falling or the next step could not gain (the rows' multipliers times their tangent's
excess, _tangent_gap; sequential convex programming; the iterations are reported as nit).
From COARSE_START_MIN_NODES the first tangent point is the optimum of a coarser grid.
After every SCP step, every interval is checked densely (SGrid.worst_violations); an
interval that breaks a limit between its check points gets its worst point added as a new
check point for the next step, so the points a settled SCP would have needed are mostly in
place by then (after it has settled, at most refine_rounds more times).
`sum` of lives is not concave: solve() refuses it (objectives = ("worst",)).

Jerk and drive-torque-rate limits need the linear acceleration (option acceleration;
problems/s_grid.py): a continuous in s, and each rate channel |sd R + V| <= T with R, V
affine in (a, b) (jerk: V = 0). That set is not convex. Each side is split at the last
iterate k on its own: sd R + V <= T into V <= w+ and sd R <= T - w+, and the lower side
-(sd R + V) <= T into -V <= w- and -sd R <= T - w-, with w+ = V_k + half the upper side's
slack T - sd R_k - V_k (w- likewise; 0 for the jerk), which the iterate meets. The split is
signed: where sd R and V cancel, sd |R| + |V| exceeds T at timings that meet the limit (seen:
a UR10's viscous torque rate against its dynamic one at the original timing), and a split of
|V| would exclude them. Then T' / sqrt(b), T' = T - w > 0, is convex in b, so its tangent at
the iterate's b_k is below it everywhere on b > 0:
    +-R <= T' / sqrt(b_k) - T' (b - b_k) / (2 b_k^1.5)
is linear and implies the limit (a conservative restriction, in the same SCP loop as viscous
friction). The tangent point is floored at RATE_TANGENT_FLOOR b_ref: any tangent point keeps
the bound below T' / sqrt(b), the floor only keeps the slope finite at a rest (b_k = 0). The
split caps b at 3 b_k at a rate row, so each step can at most triple b there.
The split freezes V at the iterate's where a side binds: a step cannot trade R against V
along the limit, a side where both bind moved halfway to its optimum per step, and the SCP
could settle where the limit's own tangent still had a better direction. A side of a channel
with a V and driven by R (sign R_k > 0) takes the AM-GM bound instead: with rho = sign R
sqrt(b_ref) / T and nu = sign V / T (affine in the core variables) and any c > 0,
sqrt(beta) rho <= c rho^2 / 2 + beta / (2 c), so
    c rho^2 / 2 + beta / (2 c) + nu <= 1
implies the limit. It is one SOC (ProductRows, solvers/_conic.py), convex in (rho, beta, nu)
together, and with c = sqrt(x) / rho_k it meets the limit at the iterate to first order in
every direction (_product_tangent has the c and why it is floored). The jerk (V = 0) and the
sides where R pulls away keep the split above.
Each step solves the rate rows as a working set (_screened_solve): the rows where the
iterate's rate comes near its limit, and any row a solve without it broke (then solved again);
the answer meets every row, so it is the whole restriction's optimum.
The linear acceleration's time is the integral of ds / sqrt(b) over the quadratic b, convex
in (b, a): the model imposes a coarse quadrature of it as cones (SGrid.time_points with
MODEL_TIME_PIECES and MODEL_TIME_POINTS; solvers/_conic.py, "time points"). The motion time
the retiming takes (SGrid.motion_time, a fine quadrature of the same integral) differs from
it by the coarse one's error, which each SCP step takes off the next step's budget, to first
order about the last iterate (_correct_time); the SCP stops only once the motion fits the
cycle time.
Without viscous friction the constant acceleration needs one step; the linear one iterates
until the objective settles or the next step could not gain: the priced gap (_tangent_gap)
then also counts what rebuilding the rate rows and the time row at the solution would relax.
The linear acceleration's b is quadratic on each interval: b >= 0 holds on the whole of
every interval, and the path-speed cap on the whole of each interval where the cap is the
speed bound all along, by one second-order cone each (solvers/_conic.py, "held" intervals);
the other limits hold at the check points and the dense check.
Default acceleration "auto": linear where the robot has jerk or torque-rate limits, else
constant, so that results without such limits stay those of the constant transcription (the
paper's, one conic solve without viscous friction); ask for "linear" to get continuous
torques without a rate limit.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import scipy.sparse as sp

from ..models.errors import ProblemError
from ..problems.boundaries import boundary_note, moving_ends
from ..problems.problem import Problem
from ..problems.retiming import Retiming
from ..problems.s_grid import ACCELERATIONS, CheckPoints, SGrid
from ._conic import ConicModel, ConicSolution, DamageRows, ProductRows, clarabel_settings
from .base import Backend, IterationRecord, RawResult, Rule, SolverOptionError, Status
from .time_optimal import time_optimal

#: A torque that cannot change by more than this share of its scale, over every timing the
#: path-speed cap allows, counts as constant: a joint that barely moves would otherwise hand
#: Clarabel near-empty rows, which it does not survive (seen: one 1e-12 row stalled K = 200).
NEGLIGIBLE = 1e-6
#: The viscous restriction's tangent point of sqrt is at least this share of b_ref (a finite
#: slope where the iterate rests, b_p = 0).
VISCOUS_TANGENT_FLOOR = 1e-6
#: The rate restriction's tangent point is at least this share of b_ref (finite slope at rests).
RATE_TANGENT_FLOOR = 1e-2
#: The rate restriction's split w stays this share below the limit T, so that T - w > 0 (the
#: tangent of T' / sqrt(b) is below it only for T' > 0) with a slope that stays finite.
RATE_SPLIT_MARGIN = 1e-3
#: The AM-GM rows' tangent (_product_tangent): exact at the iterate's R where that is at least this
#: share of the R at which the row would bind there, else at that share of it.
PRODUCT_TANGENT_SHARE = 0.5
#: The elastic form's price of a unit stretch of the (scaled) limit rows, against the scaled
#: worst damage (1 at the original timing). It only shapes the steps where the restriction
#: itself is empty; at 1e4 Clarabel stalled (InsufficientProgress) on such a step.
ELASTIC_PRICE = 1e2
#: The SCP gives up after this many elastic steps in a row (the restriction stayed empty).
ELASTIC_STEPS_MAX = 5
#: A stretch up to this is Clarabel's accuracy, not a broken row.
STRETCH_TOL = 1e-7
#: The rate rows are solved as a working set (_screened_solve): a channel's side at a check
#: point is in it where the step's iterate has a rate there of at least this share of its limit
#: on that side, or once a solve without it breaks its row (then the step is solved again).
#: Most rate rows never come near their limit (seen on m16ib-xz at its optimum with the
#: original's peak jerk and torque rate: about one channel-point in ten above a tenth of it).
RATE_SCREEN_SHARE = 0.1
#: Below this share of b_ref a node counts as a rest for the time correction's gradient
#: (_time_excess): there the quadratures of the motion time have no finite slope in b.
TIME_SLOPE_FLOOR = 1e-2
#: The linear acceleration's model time (solvers/_conic.py, "time points"): SGrid.time_points
#: with this many pieces per interval and Gauss points per half piece.
MODEL_TIME_PIECES = 1
MODEL_TIME_POINTS = 1
#: A left-out row broken by more than this (scaled; the rows' bounds are of order 1) at a
#: screened solve's answer joins the working set: above Clarabel's own feasibility tolerance.
SCREEN_TOL = 1e-7
#: Presolve box of the linear acceleration: a quadratic b within [0, b_max] on an interval has
#: |b'| <= 4 b_max / ds there (Markov's inequality), so |a| <= this times b_max / (2 ds).
LINEAR_ALPHA_FACTOR = 4.0


#: From this many nodes on, one interior point (Simpson on the start, middle and end of each
#: interval) gives the same judged life as finer rules to within the solver's own noise (about
#: 1e-4 relative, on m16ib-xz and planar2-swing), at a fraction of the cones; coarser grids
#: keep three interior points, where one point misjudged the life by percents. The same holds
#: with the linear acceleration under jerk and torque-rate limits (m16ib-xz at the original's
#: peaks, K = 100 and 200: the life of three points to 1e-5, planar2-swing to 1e-5), where the
#: rate rows at every check point made three points the larger cost.
FINE_GRID_NODES = 100


#: From this many nodes on (constant acceleration), the SCP starts at the optimum of a grid
#: COARSE_START_FACTOR times coarser (_start_b): a tangent point that close to the optimum
#: settles the viscous restriction in one step, where the start at the original timing took
#: a second solve of the full model. Below it, the coarse solve costs more than the step it
#: saves (on small grids the SCP's own overhead dominates).
COARSE_START_MIN_NODES = 500
COARSE_START_FACTOR = 10


def interior_points(n_nodes: int) -> int:
    """The default number of interior points per interval on a grid of n_nodes nodes."""
    return 1 if n_nodes >= FINE_GRID_NODES else 3


def _rate_split(limit, sign, sd_r, v):
    """The rate restriction's split w of side `sign` (module docstring) at rates sd R and V:
    sign V plus half the side's slack T - sign (sd R + V), capped RATE_SPLIT_MARGIN below T.
    One formula for the rows (_rate_rows) and for what rebuilding them relaxes
    (_rate_relaxation), which must agree."""
    slack = np.maximum(limit - sign * (sd_r + v), 0.0)
    return np.minimum(sign * v + 0.5 * slack, (1.0 - RATE_SPLIT_MARGIN) * limit)


def _product_tangent(rho, nu, x):
    """The AM-GM row's c (module docstring) of a rate side at its scaled parts rho = sign R
    sqrt(b_ref) / T and nu = sign V / T and tangent point x (b / b_ref, floored): sqrt(x) /
    max(rho, PRODUCT_TANGENT_SHARE rho*), rho* = (1 - nu) / sqrt(x) the rho at which the side
    would bind at x with V as it is. The floor leaves R room to grow on a side far below its
    limit: with the tangent at the iterate's own rho_k alone, a step at the same b could raise
    rho only to about sqrt(2 rho_k rho*); with it, to sqrt(s (2 - s)) rho* (s the share), while
    b stays below 2 x / s where rho = 0. The iterate meets the row either way. NaN where the
    side keeps the split: rho <= 0, where no c > 0 makes the bound tangent and the row, which
    bounds |rho|, would also cut away the R that pulls away from this side; or V alone within
    RATE_SPLIT_MARGIN of the limit. One formula for the rows (_rate_rows), what rebuilding them
    relaxes (_product_relaxation) and whether a split side becomes one (_rate_relaxation)."""
    room = 1.0 - nu
    usable = (rho > 0.0) & (room > RATE_SPLIT_MARGIN)
    rho_c = np.maximum(rho, PRODUCT_TANGENT_SHARE * room / np.sqrt(x))
    return np.where(usable, np.sqrt(x) / np.where(usable, rho_c, 1.0), np.nan)


def _product_value(c, rho, nu, beta):
    """The AM-GM row's left side less 1 (<= 0 where it holds): c rho^2 / 2 + beta / (2 c) + nu - 1."""
    return 0.5 * c * rho ** 2 + 0.5 * beta / c + nu - 1.0


class _Rows:
    """Sparse maps of the variables (alpha, beta) at points s_i + theta ds, rows r = (i[r], theta[r]).
    Constant acceleration: b at the point is (1 - theta) b_i + theta b_{i+1}; a is the interval's
    a_i. Linear: b_i + ds ((2 theta - theta^2) a_i + theta^2 a_{i+1}), a = (1 - theta) a_i
    + theta a_{i+1} and a' = (a_{i+1} - a_i) / ds (problems/s_grid.py)."""

    def __init__(self, grid: SGrid, intervals: np.ndarray, theta: np.ndarray):
        self.i, self.theta, self.n_nodes = intervals, theta, grid.n_nodes
        self.linear, self.ds, self.n_accel = grid.linear, grid.ds, grid.n_accel
        self._r = np.arange(intervals.size)

    def core(self, b=None, a=None, root=None, da=None) -> sp.csr_matrix:
        """Rows b b_p + a a_p + da a'_p + root sqrt-root_p over ConicModel's core variables
        [beta, alpha, root] (per-row scales; None: absent). `root` (the node roots interpolated
        like b) and the constant acceleration go together; `da` needs the linear one. Gathered
        as one set of triplets: a model has a block per joint and rate channel and side, and a
        sparse matrix stacked per term cost more than the rows themselves (docs/solvers.md)."""
        n, N, i, th, r = self.i.size, self.n_nodes, self.i, self.theta, self._r
        zero = np.zeros(n)
        b, a, root, da = (np.broadcast_to(zero if x is None else x, (n,)) for x in (b, a, root, da))
        if self.linear:
            ds = self.ds
            cols = [i, N + i, N + i + 1]
            vals = [b, b * ds * (2.0 * th - th ** 2) + a * (1.0 - th) - da / ds, b * ds * th ** 2 + a * th + da / ds]
        else:
            i_root = N + self.n_accel
            cols = [i, i + 1, N + i, i_root + i, i_root + i + 1]
            vals = [b * (1.0 - th), b * th, a, root * (1.0 - th), root * th]
        vals, rows, cols = np.concatenate(vals), np.tile(r, len(cols)), np.concatenate(cols)
        kept = vals != 0.0   # absent terms
        return sp.csr_matrix((vals[kept], (rows[kept], cols[kept])), shape=(n, 2 * N + self.n_accel))


class ConvexClarabel(Backend):
    name = "convex"
    description = "convex s-grid reference (Clarabel, power cones; SCP for viscous friction)"
    transcription = "s grid"
    imposes_jerk_limits = True          # with the linear acceleration (option acceleration)
    imposes_torque_rate_limits = True   # likewise
    default_options = {"interior": None, "acceleration": "auto", "scp_max_iter": 30, "scp_tol": 1e-6,
                       "refine_rounds": 6, "time_margin": 1e-7, "clarabel": None, "verbose": False}
    option_rules = {"interior": Rule("int", low=1, odd=True, none=True),
                    "acceleration": Rule("str", choices=("auto",) + ACCELERATIONS), "scp_max_iter": Rule("int", low=1),
                    "scp_tol": Rule("float", low=0), "refine_rounds": Rule("int", low=0),
                    "time_margin": Rule("float", low=0, high=0.5),
                    "clarabel": Rule("table", none=True, table_of="Clarabel settings"), "verbose": Rule("bool")}

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        acceleration = self.options["acceleration"]
        rates = problem.robot.has_jerk_limits or problem.robot.has_torque_rate_limits
        if acceleration == "auto":
            acceleration = "linear" if rates else "constant"
        if acceleration == "constant" and rates:
            raise SolverOptionError("solver 'convex': the robot has jerk or torque-rate limits, which the constant "
                                    "acceleration cannot impose (its sdd jumps at every node): use "
                                    "acceleration='linear' or 'auto'")
        self.grid = SGrid(problem, K, self.options["interior"] or interior_points(K),
                          acceleration)
        self.b_ref = 1.0 / problem.original_cycle_time_s ** 2
        self.checks = self._setup_checks = self.grid.regular_points()
        _ = self.grid.dense_points   # gathered in the set-up (cached): every SCP step checks on them
        self._held = self._held_intervals()   # the same in every model of this grid
        self._model_time = self._model_time_points()   # likewise: (rows, weights)
        self._b_tangent, self._a_tangent = self.grid.original_b(), None
        self._time_offset, self._time_slope = 0.0, None   # the time correction (_correct_time)
        self.static_violation = self._static_violation()
        self._set_cycle(problem.cycle_time_s)
        self._damage = self._damage_rows()
        self._settings = self._setup_settings = clarabel_settings(self.options["clarabel"], self.options["verbose"])
        self._last_solution: ConicSolution | None = None   # the last conic solve (the floor, RawResult)
        self._coarse = self._coarse_backend()

    def _held_intervals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ConicModel's held intervals as (intervals, scaled bounds, sides): with the linear
        acceleration, b >= 0 on every interval, and b below the path-speed cap on each interval
        whose speed bound is the cap at every dense point; none for the constant acceleration,
        whose b is the chord of its nodes. Between the check points an interval's quadratic b
        could dip below 0, where the motion would stop (seen: m16ib-xz at K = 10, whose SCP then
        had no motion time to correct), or bulge over the cap, and each refinement round's
        point only moved the bulge (seen on m16ib-xz near its rests, round after round)."""
        grid = self.grid
        if not grid.linear:
            return np.zeros(0, dtype=int), np.zeros(0), np.zeros(0)
        theta, points = grid.dense_points
        cap_sq = self.problem.path_speed_max ** 2
        capped = np.flatnonzero((points.b_max >= cap_sq * (1.0 - 1e-12)).reshape(-1, theta.size).all(axis=1))
        every = np.arange(grid.n_nodes - 1)
        return (np.concatenate([every, capped]),
                np.concatenate([np.zeros(every.size), np.full(capped.size, cap_sq / self.b_ref)]),
                np.concatenate([-np.ones(every.size), np.ones(capped.size)]))

    def _model_time_points(self) -> tuple[sp.csr_matrix | None, np.ndarray | None]:
        """ConicModel's time points and weights of the linear acceleration (its quadrature of
        the motion time, MODEL_TIME_PIECES and MODEL_TIME_POINTS); none for the constant one,
        whose chord sum is its motion time."""
        if not self.grid.linear:
            return None, None
        interval, theta, weight = self.grid.time_points(MODEL_TIME_PIECES, MODEL_TIME_POINTS)
        return _Rows(self.grid, interval, theta).core(b=1.0), weight

    def _static_violation(self) -> str:
        """A torque limit broken at some point whatever the timing (rows that do not move)."""
        grid, ch = self.grid, self.checks
        frozen = np.maximum.reduce([np.abs(ch.m), np.abs(ch.c), np.abs(ch.viscous)]) * self.b_ref \
            <= NEGLIGIBLE * grid.limits
        over = frozen & ((ch.g + ch.coulomb_hi > grid.limits) | (ch.g + ch.coulomb_lo < -grid.limits))
        if not over.any():
            return ""
        r, j = np.argwhere(over)[0]
        s = grid.s[ch.interval[r]] + ch.theta[r] * grid.ds
        return (f"{grid.channel_names[j]} exceeds its limit at s = {s:.4f} whatever the timing "
                f"(static load {ch.g[r, j]:.1f} N m, limit {grid.limits[j]:.1f} N m)")

    def _damage_rows(self) -> tuple[DamageRows, ...]:
        """Each life joint's damage terms at the grid's regular points, scaled by its peak
        |tau_out| on the original timing and by the original's worst damage d_ref (set here).
        A point where the joint stands still takes no damage; one whose torque cannot change
        by more than NEGLIGIBLE over the box is a constant."""
        grid, robot, b_ref = self.grid, self.problem.robot, self.b_ref
        N = grid.n_nodes
        beta_max = (self.problem.path_speed_max ** 2) / b_ref
        alpha_max = self._alpha_box(beta_max)
        b0 = grid.original_b()
        tau0 = grid.tau_out(b0)
        self.d_ref = grid.damage_ref
        n_int, P = N - 1, grid.n_points
        regular = _Rows(grid, np.repeat(np.arange(n_int), P), np.tile(grid.theta, n_int))
        rows_of_joints = []
        weights = grid.damage_weights
        for k, (j, exponent) in enumerate(zip(self.problem.life_joints, self.problem.life_exponents, strict=True)):
            tau_ref = float(np.abs(tau0[:, :, j]).max()) or robot.torque_max_nm[j]
            weight = (weights[:, :, k] * tau_ref ** exponent / self.d_ref).ravel()
            m = grid.m_out[:, :, j].ravel() * b_ref / tau_ref
            c = grid.c_out[:, :, j].ravel() * b_ref / tau_ref
            g = grid.G[:, :, j].ravel() / tau_ref
            swing = np.abs(m) * alpha_max + np.abs(c) * beta_max
            moving = swing > NEGLIGIBLE * np.maximum(np.abs(g), 1.0)
            r = np.flatnonzero((weight > 0) & moving)
            fixed = (weight > 0) & ~moving
            constant = float(np.sum(weight[fixed] * np.abs(g[fixed]) ** exponent))
            rows = _Rows(grid, regular.i[r], regular.theta[r])
            rows_of_joints.append(DamageRows(rows.core(b=c[r], a=m[r]), g[r],
                                             weight[r], float(exponent), constant))
        return tuple(rows_of_joints)

    def _alpha_box(self, beta_max: float) -> float:
        """The largest scaled |a| any b within [0, beta_max] allows (the presolve's box)."""
        return beta_max / (2.0 * self.grid.ds) * (LINEAR_ALPHA_FACTOR if self.grid.linear else 1.0)

    def _at_checks(self, b: np.ndarray, a: np.ndarray | None = None) -> np.ndarray:
        """b / b_ref at each check point of node values b: the chord between the nodes (the
        constant acceleration, and any start point), or with the linear acceleration's node
        values a its quadratic (SGrid.state_at)."""
        ch = self.checks
        if a is None:
            return ((1.0 - ch.theta) * b[ch.interval] + ch.theta * b[ch.interval + 1]) / self.b_ref
        return self.grid.state_at(b, a, ch.interval, ch.theta)[0] / self.b_ref

    def _tangent_b(self) -> np.ndarray:
        """b / b_ref of the SCP iterate at each check point."""
        return self._at_checks(self._b_tangent, self._a_tangent)

    def conic_model(self) -> ConicModel:
        """The scaled conic model on the current check points and SCP tangent point."""
        grid, ch, b_ref = self.grid, self.checks, self.b_ref
        N = grid.n_nodes
        # tangent of sqrt at each check point's b_p / b_ref of the SCP iterate (floored: finite slope)
        x_point = self._tangent_b()
        x = np.maximum(x_point, VISCOUS_TANGENT_FLOOR)
        tan_offset, tan_slope = 0.5 * np.sqrt(x), 0.5 / np.sqrt(x)
        # speed limits and path-speed cap, on the points where they bind at all
        bound = ch.b_max / b_ref
        finite = np.flatnonzero(np.isfinite(bound))
        speed = _Rows(grid, ch.interval[finite], ch.theta[finite])
        rows, bounds = [speed.core(b=1.0)], [bound[finite]]
        # per limit row: its check point and the share |fv f'| of the viscous tangent in it (_tangent_gap)
        points, shares = [finite], [np.zeros(finite.size)]
        # a chord of sqrt below it on [0, b_max]: sqrt(b_p) >= b_p / sqrt(b_max) (linear acceleration,
        # whose b between nodes is not the chord of the node roots)
        chord = np.where(np.isfinite(bound), 1.0 / np.sqrt(bound), 0.0)
        # drive-torque (and acceleration) limits, each scaled by its limit; rows that do not move are
        # left out. Upper side: sqrt(b_p) by the tangent (above it) where fv f' > 0, by the root rows
        # (below it) where fv f' < 0; the lower side the other way round.
        beta_max = (self.problem.path_speed_max ** 2) / b_ref   # the cap bounds every b ...
        alpha_max = self._alpha_box(beta_max)                   # ... and so every a
        for j, lim in enumerate(grid.limits):
            m, c = ch.m[:, j] * b_ref / lim, ch.c[:, j] * b_ref / lim
            v = ch.viscous[:, j] * np.sqrt(b_ref) / lim
            # presolve: a row that no (a, b) in the box can push to its limit is left out
            swing = np.abs(m) * alpha_max + np.abs(c) * beta_max + np.abs(v) * np.sqrt(beta_max)
            slack = 1.0 - np.maximum(np.abs(ch.g[:, j] + ch.coulomb_hi[:, j]),
                                     np.abs(ch.g[:, j] + ch.coulomb_lo[:, j])) / lim
            r = np.flatnonzero(swing >= slack)
            if r.size == 0:
                continue
            sub = _Rows(grid, ch.interval[r], ch.theta[r])
            v_pos, v_neg = np.maximum(v[r], 0.0), np.minimum(v[r], 0.0)
            g = ch.g[r, j] / lim
            if grid.linear:   # the lower bound of sqrt(b_p) is the chord, not the root rows
                rows.append(sub.core(b=c[r] + v_pos * tan_slope[r] + v_neg * chord[r], a=m[r]))
                rows.append(-sub.core(b=c[r] + v_neg * tan_slope[r] + v_pos * chord[r], a=m[r]))
            else:
                rows.append(sub.core(b=c[r] + v_pos * tan_slope[r], a=m[r], root=v_neg))
                rows.append(-sub.core(b=c[r] + v_neg * tan_slope[r], a=m[r], root=v_pos))
            bounds += [1.0 - g - ch.coulomb_hi[r, j] / lim - v_pos * tan_offset[r],
                       1.0 + g + ch.coulomb_lo[r, j] / lim + v_neg * tan_offset[r]]
            points += [r, r]
            shares += [v_pos, -v_neg]
        n_before_rates = sum(r.shape[0] for r in rows)
        rows, bounds = self._rate_rows(x_point, rows, bounds)
        n_rates = sum(r.shape[0] for r in rows) - n_before_rates
        self._row_points = np.concatenate(points + [np.zeros(n_rates, int)])
        self._row_shares = np.concatenate(shares + [np.zeros(n_rates)])
        pinned = grid.pinned_nodes()   # the boundary rule: b fixed where the original moves at an end
        moving = moving_ends(self.problem)
        accel_pins = np.array([0] * moving[0] + [N - 1] * moving[1], dtype=int) if grid.linear else np.zeros(0, int)
        # every limit row may stretch in the elastic form (b >= 0 between the linear acceleration's
        # nodes, a sqrt's domain, is in the held intervals' cones, which never stretch)
        stretchable = np.ones(sum(r.shape[0] for r in rows), bool)
        self._n_exact_rows = rows[0].shape[0]   # the speed rows
        held, bound, side = self._held
        return ConicModel(N, grid.ds, self._cycle - self._time_offset, sp.vstack(rows, format="csr"),
                          np.concatenate(bounds), self._damage, pinned, np.full(pinned.size, grid.pinned_b / b_ref),
                          grid.linear, accel_pins, stretchable, time_slope=self._time_slope,
                          time_points=self._model_time[0], time_weights=self._model_time[1],
                          held_intervals=held, held_bound=bound, held_side=side, products=self._products)

    def _rate_rows(self, x_point: np.ndarray, rows: list, bounds: list) -> tuple[list, list]:
        """rows, bounds with the rate restriction appended (module docstring): for each rate
        channel k, side sign = +-1 (slot 2 k + 0 or 1: _rate_slot) and check point (_rate_point),
        with x = max(b_k / b_ref, RATE_TANGENT_FLOOR) the tangent point,
            sign R / U + beta_p / (2 x^1.5) <= 1.5 / sqrt(x),  U = (T - w_sign) / sqrt(b_ref),
        and, for a channel with a V, sign V <= w_sign. w_sign is capped below T by
        RATE_SPLIT_MARGIN (T' > 0); only an iterate whose V alone, of the other sign than the
        rate, exceeds that is left out of its restriction. Those are the split sides; a side of a
        channel with a V that _product_tangent admits takes its AM-GM row instead (self._products,
        _product_rows; its check point and slot in _product_point, _product_slot)."""
        grid, ch, b_ref = self.grid, self.checks, self.b_ref
        points, slots, rows_of, products, products_of = [], [], [], [], []
        self._products = None
        if grid.rate_limits.size == 0:
            self._rate_point, self._rate_slot = np.zeros(0, int), np.zeros(0, int)
            self._product_point, self._product_slot = np.zeros(0, int), np.zeros(0, int)
            self._rate_meta = ()
            return rows, bounds
        x = np.maximum(x_point, RATE_TANGENT_FLOOR)
        r_it, v, b_p = self._rates_at(self._b_tangent, self._a_tangent)
        sd_r = np.sqrt(b_p)[:, None] * r_it
        self._start_working_set((sd_r + v) / grid.rate_limits)
        cap = 0.5 / x ** 1.5
        for k, limit in enumerate(grid.rate_limits):
            has_v = bool(np.any(ch.rate_qa[:, k]) or np.any(ch.rate_qb[:, k]))
            qa, qb = ch.rate_qa[:, k] * b_ref / limit, ch.rate_qb[:, k] * b_ref / limit
            for side, sign in enumerate((1.0, -1.0)):
                c = (_product_tangent(*self._scaled_parts(sign, r_it[:, k], v[:, k], limit), x)
                     if has_v else np.full(len(ch), np.nan))
                split = np.flatnonzero(~np.isfinite(c))
                if split.size:
                    split_rows, split_bounds, w = self._split_rows(k, sign, split, x, sd_r, v, cap, has_v)
                    rows, bounds = rows + split_rows, bounds + split_bounds
                    points += [split] * (1 + has_v)
                    slots += [np.full(split.size, 2 * k + side)] * (1 + has_v)
                    n = split.size
                    rows_of += [(np.full(n, is_r), x[split], w, np.full(n, limit), np.full(n, sign),
                                 np.full(n, has_v)) for is_r in (True, False)[:1 + has_v]]
                product = np.flatnonzero(np.isfinite(c))
                if product.size:
                    products.append(self._product_rows(k, sign, product, c[product], qa, qb))
                    products_of.append((product, np.full(product.size, 2 * k + side), c[product]))
        self._rate_point, self._rate_slot = (np.concatenate(points), np.concatenate(slots)) if points else (
            np.zeros(0, int), np.zeros(0, int))
        #: per rate row (is it an R row, tangent point x, split w, limit T, sign, has the channel a V)
        self._rate_meta = tuple(np.concatenate(column) for column in zip(*rows_of, strict=True))
        if products:
            self._products = ProductRows(*(sp.vstack(m, format="csr") if i in (0, 2) else np.concatenate(m)
                                           for i, m in enumerate(zip(*products, strict=True))))
        #: per product row: its check point, slot 2 k + side and c
        self._product_point, self._product_slot, self._product_c = (
            tuple(np.concatenate(column) for column in zip(*products_of, strict=True)) if products_of
            else (np.zeros(0, int), np.zeros(0, int), np.zeros(0)))
        return rows, bounds

    def _split_rows(self, k, sign, at, x, sd_r, v, cap, has_v) -> tuple[list, list, np.ndarray]:
        """The split restriction of rate channel k's side `sign` at the check points `at`
        (module docstring): ([R rows, V rows where the channel has a V], their bounds, the
        split w at each point)."""
        grid, ch, b_ref = self.grid, self.checks, self.b_ref
        limit = grid.rate_limits[k]
        sub = _Rows(grid, ch.interval[at], ch.theta[at])
        w = _rate_split(limit, sign, sd_r[at, k], v[at, k]) if has_v else np.zeros(at.size)
        scale = sign * np.sqrt(b_ref) / (limit - w)
        da, a, b = (getattr(ch, f"rate_{n}")[at, k] * b_ref * scale for n in ("da", "a", "b"))
        rows, bounds = [sub.core(b=b + cap[at], a=a, da=da)], [1.5 / np.sqrt(x[at]) - ch.rate_0[at, k] * scale]
        if has_v:
            qa, qb = ch.rate_qa[at, k] * b_ref / limit, ch.rate_qb[at, k] * b_ref / limit
            rows.append(sign * sub.core(b=qb, a=qa))
            bounds.append(w / limit)
        return rows, bounds, w

    def _product_rows(self, k, sign, at, c, qa, qb) -> tuple:
        """ProductRows' fields for rate channel k's side `sign` at the check points `at` (module
        docstring, the AM-GM rows): rho = sign R sqrt(b_ref) / T, nu = sign V / T, and
        c rho^2 / 2 + beta / (2 c) + nu <= 1 as rho^2 <= Q = (2 / c) (1 - nu) - beta / c^2."""
        grid, ch, b_ref = self.grid, self.checks, self.b_ref
        sub = _Rows(grid, ch.interval[at], ch.theta[at])
        scale = sign * np.sqrt(b_ref) / grid.rate_limits[k]
        da, a, b = (getattr(ch, f"rate_{n}")[at, k] * b_ref * scale for n in ("da", "a", "b"))
        rho = sub.core(b=b, a=a, da=da)
        nu = sign * sub.core(b=qb[at], a=qa[at])
        q = -sp.diags(2.0 / c) @ nu - sp.diags(1.0 / c ** 2) @ sub.core(b=1.0)
        return rho, ch.rate_0[at, k] * scale, q.tocsr(), 2.0 / c, 2.0 / c

    def _rates_at(self, b: np.ndarray, a: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(R, V, b_p) of every rate channel at the check points for node values (b, a)
        (SGrid.rate_parts; a None, the SCP's start point without node accelerations: the
        constant acceleration's chord), b_p floored at 0."""
        grid, ch = self.grid, self.checks
        if a is None:
            b_p = (1.0 - ch.theta) * b[ch.interval] + ch.theta * b[ch.interval + 1]
            a, da = ((b[1:] - b[:-1]) / (2.0 * grid.ds))[ch.interval], np.zeros(len(ch))
        else:
            b_p, a, da = grid.state_at(b, a, ch.interval, ch.theta)
        b_p = np.maximum(b_p, 0.0)
        return (*grid.rate_parts(ch, a, da, b_p), b_p)

    def _scaled_parts(self, sign, r, v, limit) -> tuple[np.ndarray, np.ndarray]:
        """The AM-GM rows' (rho, nu) = (sign R sqrt(b_ref) / T, sign V / T) of a rate side."""
        return sign * r * np.sqrt(self.b_ref) / limit, sign * v / limit

    def _set_cycle(self, cycle_time_s: float) -> None:
        margin = 1.0 - self.options["time_margin"]
        self._cycle = cycle_time_s * margin / self.problem.original_cycle_time_s

    def _coarse_backend(self) -> ConvexClarabel | None:
        """The same back-end on a COARSE_START_FACTOR times coarser grid, whose optimum starts
        the SCP (_start_b); None where the SCP takes one step anyway (no viscous friction),
        where the linear acceleration needs node accelerations too, or below
        COARSE_START_MIN_NODES."""
        if (self.grid.n_nodes < COARSE_START_MIN_NODES or self.grid.linear
                or not np.any(self.grid.viscous)):
            return None
        options = dict(self.options, interior=None)   # the coarse grid's own default points
        return ConvexClarabel(self.problem, self.grid.n_nodes // COARSE_START_FACTOR, **options)

    def _start_b(self, x0: Retiming | None) -> np.ndarray:
        """The first SCP tangent point. From x0 if given; else the coarse grid's optimum
        (_coarse_backend) interpolated, where there is one and it succeeds; else the original
        timing when the cycle time allows it, else the blend lam b_original + (1 - lam)
        b_time_optimal that fits the cycle time (time is convex in b), so that the first
        restriction is not needlessly empty."""
        grid, problem = self.grid, self.problem
        if x0 is not None:
            t = np.linspace(0.0, x0.duration_s, max(2001, 4 * grid.n_nodes))
            s, sd, _ = x0.sample(t)
            return np.interp(grid.s, s, sd ** 2)
        if self._coarse is not None:
            coarse = self._coarse.solve(deadline=self.deadline.child("the coarse grid"))
            self._clarabel_s += coarse.extras.get("clarabel_solve_s", 0.0)
            if coarse.status.success:
                self._start_note = (f"; started at the optimum on {self._coarse.grid.n_nodes} nodes "
                                    f"({coarse.nit} step(s))")
                return np.interp(grid.s, self._coarse.grid.s, coarse.extras["b"])
        original = grid.original_b()
        fastest = time_optimal(problem) if problem.cycle_time_s < problem.original_cycle_time_s else None
        if fastest is None:
            return original
        s, sd, _ = fastest.retiming.sample(np.linspace(0.0, fastest.cycle_time_s, 4 * grid.n_nodes + 1))
        b_fast = np.interp(grid.s, s, sd ** 2)
        span = problem.original_cycle_time_s - fastest.cycle_time_s
        lam = float(np.clip((problem.cycle_time_s - fastest.cycle_time_s) / span, 0.0, 1.0))
        return lam * original + (1.0 - lam) * b_fast

    def _solve(self, x0: Retiming | None) -> RawResult:
        """Sequential convex programming (SCP) with the dense check after every step: each step
        solves the restriction at the last iterate on the current check points, and an interval
        whose solution breaks a limit between its check points gets its worst point added
        before the next step. Those points ride on the SCP's own steps instead of each costing a
        solve after it has settled; only points added after a converged step count against
        refine_rounds. Done when a step has converged (_converged) and passes the
        dense check. Each solve starts on the set-up's check points."""
        if self.static_violation:
            return RawResult(Status.INFEASIBLE, None, message=self.static_violation)
        self.checks, self._settings = self._setup_checks, self._setup_settings
        self._clarabel_s = 0.0  # Clarabel's own time over this solve's conic solves
        self._elastic_steps = self._empty_run = 0  # steps solved in the elastic form, and in a row (_step)
        self._time_offset, self._time_slope, self._start_note = 0.0, None, ""
        self._screen_resolves = 0   # solves again with a larger working set (_screened_solve)
        b, a = self._start_b(x0), None
        history: list[IterationRecord] = []
        previous, rounds, steps = np.inf, 0, 0   # steps: since check points were last added
        lazy = False   # whether the last step's answer was AlmostSolved, taken without the later tries
        added = 0   # rounds of added points, counting those while the SCP moved
        # points added on the way to convergence do not count against refine_rounds; this bounds the steps
        max_steps = self.options["scp_max_iter"] * (self.options["refine_rounds"] + 1)
        for nit in itertools.count(1):
            steps += 1
            # a step with no yardstick on these check points cannot end the SCP unless its
            # answer is fully solved (_converged): it may stop at an AlmostSolved one, unless the
            # step before did (that objective is no yardstick either, and the SCP must not go on
            # from such answers only)
            settles = np.isfinite(previous) or lazy
            status, b_next, a_next, message = self._step(b, a, settles=settles)
            if not status.success:
                return RawResult(status, None, nit=nit, message=message, history=tuple(history))
            value = self._last_solution.objective
            try:
                converged = self._converged(status, b_next, a_next, previous, value) and not self._stretched
            except ProblemError as exc:   # b touched 0 inside an interval (to Clarabel's accuracy)
                return RawResult(Status.ERROR, None, nit=nit, history=tuple(history),
                                 message=f"the SCP's step {nit} has no motion time ({exc}); raise K")
            b, a = b_next, a_next
            bad, theta, worst_ratio = self.grid.worst_violations(b, a=a)
            history.append(IterationRecord(value, max(worst_ratio - 1.0, 0.0)))
            self.deadline.tick(f"SCP step {nit}: objective {value:.6g}, worst dense limit ratio {worst_ratio:.5f}")
            if bad.size == 0 and converged:
                break
            if bad.size and converged:   # a refinement round: the SCP settled on too few points
                if rounds == self.options["refine_rounds"]:
                    return RawResult(Status.MAX_ITER, None, nit=nit, history=tuple(history),
                                     message=f"limits still exceeded between check points after {rounds} refinement "
                                             f"rounds (worst ratio {worst_ratio:.5f}); raise K or refine_rounds",
                                     last_retiming=self.grid.retiming(b, a), refine_rounds=rounds)
                rounds += 1
            if bad.size:   # a model on fewer points is no yardstick for the settling test
                self.checks = CheckPoints.concatenate([self.checks, self.grid.check_points(bad, theta)])
                previous, steps, added = np.inf, 0, added + 1
            # an AlmostSolved answer taken without the later tries is off by up to Clarabel's
            # reduced tolerances: no yardstick (one that every try left AlmostSolved is the best
            # there is, and settling on it ends OPTIMAL_INACCURATE)
            lazy = status is Status.OPTIMAL_INACCURATE and not settles
            if not bad.size:
                previous = np.inf if self._stretched or lazy else value
            if steps == self.options["scp_max_iter"] or nit == max_steps:
                return RawResult(Status.MAX_ITER, None, nit=nit, history=tuple(history),
                                 message=f"SCP did not settle in {nit} iterations" + (
                                     " (its last step stretched the limits: no timing found that meets them)"
                                     if self._stretched else ""), refine_rounds=rounds)
        elastic = f" ({self._elastic_steps} elastic: the restriction was empty at their iterates)" \
            if self._elastic_steps else ""
        return RawResult(
            status, self.grid.retiming(b, a), objective=value * self.d_ref, nit=nit,
            message=f"SCP converged in {nit} iteration(s){elastic}; {added} refinement "
                    f"round(s) ({rounds} after it had "
                    f"settled), {len(self.checks)} check points, worst dense limit ratio {worst_ratio:.5f}"
                    f"{self._start_note}" + (f"; {self._screen_resolves} step(s) solved again for rate rows "
                                             "outside the working set" if self._screen_resolves else ""),
            history=tuple(history), refine_rounds=added, floor_solve=self._last_solution,
            extras={"b": b, "a": a, "grid_damage": self.grid.damage(b, a),
                    "clarabel_solve_s": self._clarabel_s, "screen_resolves": self._screen_resolves,
                    "check_points": len(self.checks), "dense_limit_ratio": worst_ratio})

    @property
    def _iterates(self) -> bool:
        """Whether the SCP takes more than one step: only the constant acceleration without
        viscous friction has an exact restriction."""
        return bool(np.any(self.grid.viscous)) or self.grid.linear

    @property
    def _stretched(self) -> bool:
        """Whether the last step's solution stretched the limit rows (its elastic form, _step)."""
        return self._last_solution is not None and self._last_solution.stretch > STRETCH_TOL

    def _step(self, b: np.ndarray, a: np.ndarray | None, settles: bool = True
              ) -> tuple[Status, np.ndarray, np.ndarray | None, str]:
        """One SCP step: the restriction at the iterate (b, a; a None: the chord of b) on the
        current check points, solved; (status, b, a of its solution, message on a failure).
        Where the step cannot end the SCP by settling (`settles` False: no earlier objective on
        these check points) and the restriction is not exact, Clarabel's first AlmostSolved
        answer is taken as it is (OPTIMAL_INACCURATE): it is only the next tangent point, the
        SCP never stops on it (_converged), and each further try would be a whole solve for
        accuracy the next step does not use (docs/solvers.md). Likewise its first
        PrimalInfeasible answer: an empty restriction only sends the step to the elastic form,
        which is the same step where the restriction was not empty after all (a later try
        would have solved it). An elastic answer that stretches nothing is such a step and does
        not count as elastic.
        A restriction (_iterates) that admits no timing is a statement about the iterate, not
        the problem: the step is solved again in the elastic form (solvers/_conic.py), which
        moves towards the limits; while its stretch is above STRETCH_TOL the SCP cannot stop
        (self._stretched). After ELASTIC_STEPS_MAX such steps in a row the SCP gives up (ERROR,
        with that reason). INFEASIBLE is reported only from an exact model or, for an empty
        restriction, from its exact relaxation (_relaxation), which proves it."""
        self._b_tangent, self._a_tangent = b, a
        model = self.conic_model()
        accept = ((Status.OPTIMAL, Status.INFEASIBLE) + (() if settles else (Status.OPTIMAL_INACCURATE,))
                  if self._iterates else (Status.OPTIMAL,))
        solution = self._screened_solve(model, accept)
        if solution.status is Status.INFEASIBLE and self._iterates:
            if self._conic_solve(self._relaxation(model)).status is Status.INFEASIBLE:
                return Status.INFEASIBLE, b, a, (
                    "no timing meets the speed limits and the path-speed cap"
                    + ("" if self.grid.linear else f" within the cycle time {self.problem.cycle_time_s:.4f} s")
                    + boundary_note(self.problem))
            self._empty_run += 1
            if self._empty_run <= ELASTIC_STEPS_MAX:
                # the elastic form is empty only through rows that never stretch: every try on it
                elastic_accept = tuple(s for s in accept if s is not Status.INFEASIBLE)
                solution = self._screened_solve(dataclasses.replace(model, elastic_price=ELASTIC_PRICE), elastic_accept)
                if solution.status.success and not self._stretched:   # Clarabel called it empty wrongly
                    self._empty_run = 0
                else:
                    self._elastic_steps += 1
            if solution.status is Status.INFEASIBLE:
                return Status.ERROR, b, a, (
                    f"the SCP's convex restriction admitted no timing at {self._empty_run} iterate(s) in a row "
                    "(a restriction is only a part of the feasible set: this does not show that no timing meets "
                    "the limits); try another back-end (sqp-sparse)")
        else:
            self._empty_run = 0
        status = solution.status
        if not status.success:
            message = (f"no timing meets the limits within the cycle time {self.problem.cycle_time_s:.4f} s"
                       f"{boundary_note(self.problem)}" if status is Status.INFEASIBLE
                       else f"Clarabel status '{solution.clarabel_status}'")
            return status, b, a, message
        b_next, a_next = np.maximum(solution.beta, 0.0) * self.b_ref, a
        if self.grid.linear:
            a_next = solution.alpha * self.b_ref
        return status, b_next, a_next, ""

    def _start_working_set(self, share: np.ndarray) -> None:
        """The rate rows' working set (_screened_solve) of a model's first solve, set where the
        model's rate rows are built (_rate_rows) from the iterate's rates there, share = (sd R +
        V) / T (check points, channels): each channel's side at each check point where the share
        reaches RATE_SCREEN_SHARE on that side (slot 2 k + 0 upper, + 1 lower). Rows a step had
        to add are not carried to the next: a row that one long step broke is usually far from
        its limit after it (kept, they grew the model by half again on m16ib-xz)."""
        self._rate_working = np.zeros((share.shape[0], 2 * share.shape[1]), bool)
        self._rate_working[:, 0::2] = share >= RATE_SCREEN_SHARE
        self._rate_working[:, 1::2] = -share >= RATE_SCREEN_SHARE

    def _screened_solve(self, model: ConicModel, accept: tuple[Status, ...] = (Status.OPTIMAL,)) -> ConicSolution:
        """`model` solved with only the rate rows of the working set, until its answer meets the
        rest as well: a row left out and broken (by more than SCREEN_TOL) joins the set and the
        model is solved again. The answer is the whole model's: it is optimal on a relaxation
        of it and feasible for it; a relaxation that admits no timing proves the whole model
        empty. Rows of the other limits are always kept (_kept_rows: which of model's rows the
        solved model has). `accept`: as ConicModel.solve's."""
        n_other = model.limit_rows.shape[0] - self._rate_point.size
        self._kept_rows = self._kept_products = None
        if self._rate_point.size == 0 and self._product_point.size == 0:
            return self._conic_solve(model, accept)
        rate_rows, rate_bound = model.limit_rows[n_other:], model.limit_bound[n_other:]
        while True:
            kept = self._rate_working[self._rate_point, self._rate_slot]
            kept_products = self._rate_working[self._product_point, self._product_slot]
            keep = np.concatenate([np.ones(n_other, bool), kept])
            self._kept_rows, self._kept_products = keep, kept_products
            solution = self._conic_solve(dataclasses.replace(
                model, limit_rows=model.limit_rows[keep], limit_bound=model.limit_bound[keep],
                stretchable=None if model.stretchable is None else model.stretchable[keep],
                products=model.products.subset(kept_products) if kept_products.any() else None), accept)
            if not solution.status.success:
                return solution
            core = solution.x[:model.n_core]
            broken = ~kept & (rate_rows @ core - rate_bound - solution.stretch > SCREEN_TOL)
            # a product row's rho^2 - Q in the scale of the others (its value less 1): times c / 2
            broken_products = ~kept_products & (
                0.5 * self._product_c * model.products.excess(core, solution.stretch) > SCREEN_TOL
                if model.products is not None else False)
            if not (broken.any() or np.any(broken_products)):
                return solution
            self._rate_working[self._rate_point[broken], self._rate_slot[broken]] = True
            self._rate_working[self._product_point[broken_products], self._product_slot[broken_products]] = True
            self._screen_resolves += 1

    def _relaxation(self, model: ConicModel) -> ConicModel:
        """The rows of `model` that are exact whatever the iterate, and only those: the speed
        limits and the path-speed cap, b >= 0, the pins of the boundary rule and, with the
        constant acceleration (whose chord time is the motion's), the cycle time without the
        time margin. Every timing that meets the limits meets these, so where they admit none,
        no timing exists. The linear acceleration's model time is a quadrature of its motion's,
        neither above nor below it for sure: no time row.
        Only whether a timing exists is asked, so the damage terms are left out: their power
        cones made it the hardest model of a solve (docs/solvers.md)."""
        n = self._n_exact_rows
        cycle = np.inf if self.grid.linear else self.problem.cycle_time_s / self.problem.original_cycle_time_s
        return dataclasses.replace(model, limit_rows=model.limit_rows[:n], limit_bound=model.limit_bound[:n],
                                   stretchable=None, cycle=cycle, time_slope=None, time_points=None,
                                   time_weights=None, damage=(), products=None)

    def _conic_solve(self, model: ConicModel, accept: tuple[Status, ...] = (Status.OPTIMAL,)) -> ConicSolution:
        """Clarabel on `model` with the back-end's tries, within the deadline. A try that solved
        a model where the first stopped short goes first from then on: the next step's model is
        a neighbour of this one (seen with rate limits: the former first try ended
        InsufficientProgress at most steps, a wasted solve each time). `accept`: as
        ConicModel.solve's."""
        self.deadline.check()
        solution = model.solve(self._settings, self.deadline, accept)
        self._clarabel_s += solution.solve_time_s
        self._last_solution = solution
        if solution.status is Status.OPTIMAL and solution.settings is not None:
            self._settings = (solution.settings,) + tuple(s for s in self._settings if s is not solution.settings)
        if solution.clarabel_status == "MaxTime":   # Clarabel stopped at the time left
            self.deadline.check()
        return solution

    def _converged(self, status: Status, b: np.ndarray, a: np.ndarray | None, previous: float, value: float) -> bool:
        """Whether the SCP may stop at the step from its iterate to its solution (b, a) of
        objective value (previous: the step before's on the same check points, inf if none).
        Without viscous friction the constant acceleration's restriction is exact: one step.
        Else, where the motion fits the cycle time (the linear acceleration's time correction
        is set here): what the next step could gain over its solution is below scp_tol of
        the objective (_tangent_gap; trusted on a fully solved step only), or the
        objective changed by less than scp_tol. Every iterate meets the limits and,
        without the linear acceleration's time correction, the objective never rises. The gap
        is taken before _correct_time moves the time row to the new iterate."""
        if not self._iterates:
            return True
        tol = self.options["scp_tol"]
        gap = self._tangent_gap(b, a) if status is Status.OPTIMAL else np.inf
        fits = self._correct_time(b, a) if self.grid.linear else True
        return fits and (gap <= tol * abs(value) or abs(previous - value) <= tol * abs(value))

    def _tangent_gap(self, b: np.ndarray, a: np.ndarray | None) -> float:
        """What the next SCP step could gain at most, to first order, over this one's solution
        (b, a) (the restriction built at the iterate self._b_tangent, self._a_tangent), in
        scaled damage: sum over the rows r of z_r d_r, z_r Clarabel's multiplier of row r and
        d_r >= 0 how much the next step's restriction (built at the solution) relaxes row r
        there. The viscous rows: d_r = |fv f'| sqrt(b_ref) / limit * (sqrt x - sqrt x_bar)^2 /
        (2 sqrt x_bar), the tangent's excess over sqrt at x = b_p / b_ref, the tangent at x_bar;
        the rate rows: _rate_relaxation, and the AM-GM rows _product_relaxation priced by their
        SOC multipliers; the linear acceleration's time row: _time_relaxation.
        Relaxing row r by d lowers the optimum by about z_r d; a row that does not bind (z_r =
        0) gains nothing however loose its restriction, so a start far from the optimum where
        no limit binds costs no step. Infinite where the duals are unknown."""
        solution = self._last_solution
        if solution.limit_duals is None:
            return np.inf
        x_bar = np.maximum(self._tangent_b(), VISCOUS_TANGENT_FLOOR)   # as conic_model's
        excess = (np.sqrt(np.maximum(self._at_checks(b, a), 0.0)) - np.sqrt(x_bar)) ** 2 / (2.0 * np.sqrt(x_bar))
        relaxation = self._row_shares * excess[self._row_points]
        parts = self._rates_at(b, a) if self.grid.rate_limits.size else None   # (R, V, b_p) at the solution
        if self._rate_point.size:
            rate_relaxation, to_product = self._rate_relaxation(parts)
            relaxation[-self._rate_point.size:] = np.maximum(rate_relaxation, 0.0)
        kept = slice(None) if self._kept_rows is None else self._kept_rows
        duals = np.maximum(solution.limit_duals, 0.0)
        if self._rate_point.size:
            # a binding split row whose side the next step makes an AM-GM row: the split's own
            # relaxation does not price that change (at a fixed point of the split it is about 0
            # where the AM-GM row still moves), so the gap is unknown. Binding: a multiplier that
            # a relaxation of the row's whole scale (its bound is of order 1) would make count
            kept_rate = (np.ones(self._rate_point.size, bool) if self._kept_rows is None
                         else self._kept_rows[-self._rate_point.size:])
            priced = self.options["scp_tol"] * abs(solution.objective)
            binding = duals[duals.size - int(kept_rate.sum()):] > priced   # the kept rate rows come last
            if np.any(binding & to_product[kept_rate]):
                return np.inf
        gap = float(np.dot(duals, relaxation[kept]))
        if self._kept_products is not None and self._kept_products.any():
            if solution.product_duals is None:
                return np.inf
            kept_products = self._kept_products
            # relaxing a row's value by d relaxes its Q by 2 d / c: the gain (z_0 + z_1) 2 d / c
            price = 2.0 / self._product_c[kept_products] * (solution.product_duals[:, 0] + solution.product_duals[:, 1])
            relaxed = np.maximum(self._product_relaxation(parts)[kept_products], 0.0)
            gap += float(np.dot(np.maximum(price, 0.0), relaxed))
        if self.grid.linear:
            if solution.time_dual is None:
                return np.inf
            gap += max(solution.time_dual, 0.0) * max(self._time_relaxation(b, a), 0.0)
        return gap

    def _rate_relaxation(self, parts: tuple) -> tuple[np.ndarray, np.ndarray]:
        """How much each split rate row of the last model (_rate_rows) relaxes at the solution,
        whose rates `parts` (_rates_at) are, when built again there, in the row's own scale.
        With y = b_p / b_ref at its check point, x its tangent point, w its split and w' the
        split the solution gives (as _rate_rows sets it), an R row's bound goes from the tangent
        at x, 1.5 / sqrt(x) - y / (2 x^1.5), to (T - w') / (T - w) times the tangent at
        max(y, RATE_TANGENT_FLOOR) (1 / sqrt(y) above the floor), and a V row's from w / T to
        w' / T. Also, per row, whether its side becomes an AM-GM row there (_product_tangent
        finite at the solution), which this does not price."""
        is_r, x, w, limit, sign, has_v = self._rate_meta
        r, v, b_p = parts
        point, channel = self._rate_point, self._rate_slot // 2
        r, v, y = r[point, channel], v[point, channel], b_p[point] / self.b_ref
        sd_r = np.sqrt(b_p[point]) * r
        w_next = np.where(has_v, _rate_split(limit, sign, sd_r, v), 0.0)
        x_next = np.maximum(y, RATE_TANGENT_FLOOR)
        tangent_next = 1.5 / np.sqrt(x_next) - y / (2.0 * x_next ** 1.5)
        tangent = 1.5 / np.sqrt(x) - y / (2.0 * x ** 1.5)
        to_product = has_v & np.isfinite(_product_tangent(*self._scaled_parts(sign, r, v, limit), x_next))
        return np.where(is_r, (limit - w_next) / (limit - w) * tangent_next - tangent, (w_next - w) / limit), to_product

    def _product_relaxation(self, parts: tuple) -> np.ndarray:
        """How much each AM-GM row of the last model relaxes at the solution, whose rates `parts`
        (_rates_at) are, when built again there (_product_tangent at the solution), in the row's
        own scale: its value with the last model's c less its value with the next one's (the
        exact sqrt(beta) rho + nu - 1 where the next would be a split)."""
        r, v, b_p = parts
        point, channel = self._product_point, self._product_slot // 2
        sign = np.where(self._product_slot % 2 == 0, 1.0, -1.0)
        rho, nu = self._scaled_parts(sign, r[point, channel], v[point, channel], self.grid.rate_limits[channel])
        beta = b_p[point] / self.b_ref
        c_next = _product_tangent(rho, nu, np.maximum(beta, RATE_TANGENT_FLOOR))
        usable = np.isfinite(c_next)
        value_next = np.where(usable, _product_value(np.where(usable, c_next, 1.0), rho, nu, beta),
                              np.sqrt(beta) * rho + nu - 1.0)
        return _product_value(self._product_c, rho, nu, beta) - value_next

    def _time_excess(self, b: np.ndarray, a: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """(e, de/db, de/da) at node values (b, a): the excess e of the motion time (SGrid's
        fine quadrature, the one the retiming takes) over the model's coarse one
        (MODEL_TIME_PIECES, MODEL_TIME_POINTS), scaled by T_original; the gradients are left
        at zero at rest nodes (below TIME_SLOPE_FLOOR b_ref), where neither has a finite slope."""
        grid, t_ref = self.grid, self.problem.original_cycle_time_s
        fine, fine_b, fine_a = grid.quadrature_time(b, a)
        coarse, coarse_b, coarse_a = grid.quadrature_time(b, a, MODEL_TIME_PIECES, MODEL_TIME_POINTS)
        moving = b > TIME_SLOPE_FLOOR * self.b_ref
        return ((fine - coarse) / t_ref, np.where(moving, fine_b - coarse_b, 0.0) / t_ref,
                (fine_a - coarse_a) / t_ref)

    def _time_relaxation(self, b: np.ndarray, a: np.ndarray) -> float:
        """How much the linear acceleration's time row relaxes at the solution (b, a) when the
        next step's time correction is taken there (_correct_time): the excess this model
        budgets for it, to first order about the last iterate, less its own excess (scaled by
        T_original; < 0 where the next row is tighter)."""
        grid, b_ref = self.grid, self.b_ref
        excess = self._time_excess(b, a)[0]
        budgeted = self._time_offset
        if self._time_slope is not None:
            budgeted += float(self._time_slope[:2 * grid.n_nodes] @ np.concatenate([b, a])) / b_ref
        return budgeted - excess

    def _correct_time(self, b: np.ndarray, a: np.ndarray) -> bool:
        """Set the next step's time correction (linear acceleration): the excess e of the motion
        time over the model's (_time_excess) and its gradient g over the core variables at x =
        (b, a), so that the next model's time row is model time + g x' <= cycle - (e - g x),
        the offset e - g x and the slope g kept for it. The model's time is a coarse quadrature
        of the same convex integral, so e is that quadrature's error: small, and as smooth as
        b. (A correction of the chord sum instead carried the whole curvature of the motion
        time in b and a to first order only, and on coarse grids its steps swung a from node
        to node with a growing amplitude; seen: m16ib-xz at K = 10, which never fitted its
        cycle.) True if the motion fits the cycle."""
        grid, b_ref = self.grid, self.b_ref
        excess, d_b, d_a = self._time_excess(b, a)
        # over the core [beta, alpha, root] = [b, a, sqrt b] / (b_ref, b_ref, sqrt b_ref); no root term
        self._time_slope = np.concatenate([d_b, d_a, np.zeros(grid.n_nodes)]) * b_ref
        self._time_offset = excess - float(d_b @ b + d_a @ a)
        return grid.motion_time(b, a) <= self.problem.cycle_time_s
