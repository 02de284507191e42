"""Gridded approximate dynamic programming over (s, sd), compiled with numba.

The phase-plane DP of Shin and McKay on the shared s grid (problems/s_grid.py): at every node
s_j the path speed takes one of M levels between 0 and the maximum-velocity curve (the highest
sd the speed limits, the torque limits at zero acceleration and the path-speed cap allow).
A transition from level m at node j to level m' at node j + 1 has constant sdd over the
interval, a = (b' - b) / (2 ds) with b = sd^2; it is admissible only if the drive-torque,
speed and acceleration limits hold at the interval's check points (start, mid, end, plus any added by the dense
check), with Coulomb friction for the extreme signs of f' and the exact viscous fv f' sqrt(b).
Its cost is its time 2 ds / (sd + sd') and, per life joint, its Simpson damage.
At an end where the original moves, every level of both nodes of the end interval is the
original's path speed (the boundary rule, problems/boundaries.py: SGrid.pinned_nodes).

The worst-case objective and the cycle time are handled by Lagrangian relaxation: for joint
weights w (on the simplex) and a time price mu the DP minimises sum_k w_k D_k + mu T exactly
on the grid; mu is bisected (on a log scale) to the least price whose optimum meets the cycle
time, in a bracket walked out from the previous weights' price in growing steps (the price
moves little between weight updates), and w is moved towards the joints with the largest
damage (multiplicative weights).
Every evaluated (w, mu) gives a lower bound w.D(x) + mu (T(x) - T) on the grid's min-max
optimum; the best time-feasible max_k D_k found is the upper bound; their relative difference
is reported as extras["duality_gap"]. The level discretisation adds a grid gap on top, which
the optional refinement (a second pass on refine_levels levels, default M / 4, in a band of
+- refine_band coarse level spacings around the first solution) shrinks.
Transitions are tabulated once per grid (in setup for the first pass) in the band of reachable
levels of every (node, level), stored ragged (Tables: only the band, its rows one after
another); a refinement round computes again only the intervals it gave new check points.
The DP passes then only add w.D + mu T. Inner loops are numba (@njit, cache=True).
Threads: only the tabulation (_band, _tabulate: every transition's check points, a few calls
per solve) runs parallel over intervals, one thread region per call. The sweeps are serial:
a parallel sweep needs a region per node (the backward recursion orders the nodes), and
under a second busy process each region waits for a descheduled thread, which made a solve
many times slower than on one thread. The thread count and the threading layer are left
to numba (all cores; its first available of TBB, OpenMP and its workqueue): with the sweeps serial, one
or two threads and either layer took the same time under a competing busy process (a few
large regions per solve lose at most a time slice each to a descheduled thread), and
pinning one layer would impose it on every numba user in the process. A sweep reads, per
(node, level), only its band's contiguous entries, and w.D summed once per joint weights
(_weighted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from ..problems.boundaries import boundary_note
from ..problems.problem import Problem
from ..problems.retiming import Retiming
from ..problems.s_grid import CheckPoints, SGrid
from .base import Backend, IterationRecord, RawResult, Rule, SolverOptionError, Status


# --- numba kernels --------------------------------------------------------------------------
@dataclass(frozen=True)
class Tables:
    """The transitions of one level grid, ragged: for every (node j, level m) only its band
    of levels m' = lo[j, m] .. lo[j, m] + count[j, m] - 1 at j + 1 (from its first to its last
    admissible one) is stored, at entries offset[j M + m] .. offset[j M + m + 1] of time
    [s] (inf where a transition inside the band is inadmissible) and damage (per life joint,
    relative to d_ref; one contiguous row per joint, so that _weighted streams each). Rows
    (j, m) follow each other, so a sweep reads one contiguous run."""

    lo: np.ndarray       # (n_int, M) int64
    count: np.ndarray    # (n_int, M) int64, 0: no admissible transition
    offset: np.ndarray   # (n_int M + 1,) int64
    time: np.ndarray     # (entries,) float32: the sweeps are memory-bound, sums stay float64
    damage: np.ndarray   # (L, entries) float32

    @property
    def band_width(self) -> int:
        return int(self.count.max())

    def band(self, j: int, m: int) -> slice:
        """The entries of the band of (j, m) in time and damage."""
        row = j * self.lo.shape[1] + m
        return slice(int(self.offset[row]), int(self.offset[row + 1]))


@numba.njit(cache=True)
def _admissible(b0, b1, ds, r0, r1, theta, coef_a, coef_b, g, visc, c_hi, c_lo, b_max, limit, n):
    a = (b1 - b0) / (2.0 * ds)
    for r in range(r0, r1):
        bp = (1.0 - theta[r]) * b0 + theta[r] * b1
        if bp > b_max[r]:
            return False
        root = np.sqrt(bp)
        for k in range(n):
            base = coef_a[r, k] * a + coef_b[r, k] * bp + g[r, k] + visc[r, k] * root
            if base + c_hi[r, k] > limit[k] or base + c_lo[r, k] < -limit[k]:
                return False
    return True


@numba.njit(cache=True)
def _moves(levels, j, m, mp, ds, starts, theta, coef_a, coef_b, g, visc, c_hi, c_lo, b_max, limit):
    """Whether the transition from level m at node j to level mp at j + 1 moves (sd + sd' > 0)
    and is admissible at the interval's check points rows starts[j]:starts[j+1]."""
    if levels[j, m] + levels[j + 1, mp] <= 0.0:
        return False
    return _admissible(levels[j, m] ** 2, levels[j + 1, mp] ** 2, ds, starts[j], starts[j + 1], theta, coef_a,
                       coef_b, g, visc, c_hi, c_lo, b_max, limit, limit.size)


@numba.njit(cache=True, parallel=True)
def _band(levels, ds, todo, starts, theta, coef_a, coef_b, g, visc, c_hi, c_lo, b_max, limit):
    """For every interval j with todo[j] and level m: the first and last admissible level m'
    at j + 1 (lo > hi when none; the other intervals keep lo = M, hi = -1). The first is
    searched upwards and the last downwards, each stopping at its first admissible level,
    so the levels inside the band are not checked here (_tabulate checks them)."""
    n_int = levels.shape[0] - 1
    M = levels.shape[1]
    lo = np.full((n_int, M), M, dtype=np.int64)
    hi = np.full((n_int, M), -1, dtype=np.int64)
    for j in numba.prange(n_int):
        if todo[j]:
            for m in range(M):
                for mp in range(M):
                    if _moves(levels, j, m, mp, ds, starts, theta, coef_a, coef_b, g, visc, c_hi, c_lo, b_max,
                              limit):
                        lo[j, m] = mp
                        break
                for mp in range(M - 1, lo[j, m] - 1, -1):
                    if _moves(levels, j, m, mp, ds, starts, theta, coef_a, coef_b, g, visc, c_hi, c_lo, b_max,
                              limit):
                        hi[j, m] = mp
                        break
    return lo, hi


@numba.njit(cache=True, parallel=True)
def _tabulate(levels, ds, lo, offset, todo, kept_offset, kept_time, kept_damage, starts, theta, coef_a, coef_b, g,
              visc, c_hi, c_lo, b_max, limit, theta_reg, out_m, out_c, out_g, weight, exponent):
    """Time and per-life-joint damage of every band entry (Tables), inadmissible ones
    time = inf. Intervals with todo[j] False keep their entries from the kept tables
    (kept_offset, kept_time, kept_damage: same levels, same band): a refinement round adds
    check points to a few intervals only."""
    n_int, M = lo.shape
    L = weight.shape[2]
    P = weight.shape[1]
    time = np.empty(offset[-1], dtype=np.float32)
    damage = np.empty((L, offset[-1]), dtype=np.float32)
    for j in numba.prange(n_int):
        if not todo[j]:
            src, dst = kept_offset[j * M], offset[j * M]
            for e in range(offset[(j + 1) * M] - dst):
                time[dst + e] = kept_time[src + e]
                for k in range(L):
                    damage[k, dst + e] = kept_damage[k, src + e]
        else:
            for m in range(M):
                b0 = levels[j, m] ** 2
                first = offset[j * M + m]
                for w in range(offset[j * M + m + 1] - first):
                    e, mp = first + w, lo[j, m] + w
                    time[e] = np.inf
                    damage[:, e] = 0.0
                    if _moves(levels, j, m, mp, ds, starts, theta, coef_a, coef_b, g, visc, c_hi, c_lo, b_max,
                              limit):
                        b1 = levels[j + 1, mp] ** 2
                        time[e] = 2.0 * ds / (levels[j, m] + levels[j + 1, mp])
                        a = (b1 - b0) / (2.0 * ds)
                        for k in range(L):
                            total = 0.0
                            for p in range(P):
                                bp = (1.0 - theta_reg[p]) * b0 + theta_reg[p] * b1
                                tau = out_m[j, p, k] * a + out_c[j, p, k] * bp + out_g[j, p, k]
                                total += weight[j, p, k] * np.abs(tau) ** exponent[k]
                            damage[k, e] = total
    return time, damage


@numba.njit(cache=True)
def _weighted(damage, w_joint, out):
    """out[e] = w.D of every band entry, float32 as the damage it sums; computed once per
    joint weights, so the sweeps of the time-price search read one number per transition
    instead of one per life joint. Summed joint by joint over each joint's contiguous row, in
    float32: loops that vectorise, where a float64 sum per entry over the joints did not and
    cost several sweeps' time. Serial: one pass costs less than a sweep, too little for a
    thread region to pay when the cores are shared."""
    weight = w_joint.astype(np.float32)
    for e in range(damage.shape[1]):
        out[e] = weight[0] * damage[0, e]
    for k in range(1, weight.size):
        for e in range(damage.shape[1]):
            out[e] += weight[k] * damage[k, e]


@numba.njit(cache=True)
def _sweep(time, weighted, damage, lo, offset, mu):
    """Backward DP: value[j, m] = min over the band of w.D + mu T + value[j + 1, m'], with
    w.D from _weighted (Tables' ragged layout: the band of (j, m) is the entries offset[j M +
    m] .. offset[j M + m + 1], a contiguous run). Returns the optimal level sequence, its
    time and its per-joint damage.
    Serial: node j needs node j + 1 done, so a parallel sweep opens one thread region per
    node, whose start-up and barrier cost more than the node's work, and far more when
    another process holds a core (every node waits for the slowest thread)."""
    n_int, M = lo.shape
    L = damage.shape[0]
    value = np.zeros((n_int + 1, M))
    choice = np.full((n_int, M), -1, dtype=np.int64)
    for j in range(n_int - 1, -1, -1):
        ahead = value[j + 1]
        for m in range(M):
            first, base = offset[j * M + m], lo[j, m]
            best = np.inf
            for w in range(offset[j * M + m + 1] - first):  # inadmissible: time inf, so cost inf (mu > 0)
                cost = mu * time[first + w] + ahead[base + w] + weighted[first + w]
                if cost < best:
                    best = cost
                    choice[j, m] = w
            value[j, m] = best
    m = 0
    for k in range(M):
        if value[0, k] < value[0, m]:
            m = k
    path = np.empty(n_int + 1, dtype=np.int64)
    total_time = 0.0
    total_damage = np.zeros(L)
    if value[0, m] == np.inf:
        path[:] = -1
        return path, np.inf, total_damage
    path[0] = m
    for j in range(n_int):
        e = offset[j * M + m] + choice[j, m]
        total_time += np.float64(time[e])
        for k in range(L):
            total_damage[k] += np.float64(damage[k, e])
        m = lo[j, m] + choice[j, m]
        path[j + 1] = m
    return path, total_time, total_damage


# --- the back-end ---------------------------------------------------------------------------
def _points_by_interval(checks: CheckPoints, n_int: int):
    """Check points sorted by interval, with row offsets (starts[j] .. starts[j + 1])."""
    order = np.argsort(checks.interval, kind="stable")
    fields = {f: np.ascontiguousarray(getattr(checks, f)[order]) for f in CheckPoints.__dataclass_fields__}
    starts = np.searchsorted(fields["interval"], np.arange(n_int + 1)).astype(np.int64)
    return starts, fields


#: The time-price search (GriddedDP._least_feasible_price): its first bracket step (a factor),
#: and the prices beyond which no price meets the cycle time (above) or every one does (below).
PRICE_STEP = 1.05
MAX_PRICE, MIN_PRICE = 1e12, 1e-12


class GriddedDP(Backend):
    name = "dp"
    description = "phase-plane dynamic programming on the s grid (numba), Lagrangian time and joint weights"
    transcription = "s grid"
    imposes_jerk_limits = False
    rate_limit_refusal = ("its stages are the s nodes, between which sdd is constant, so sdd jumps at every "
                          "node and the jerk and torque rate there are unbounded")
    default_options = {"levels": 100, "refine": True, "refine_band": 3.0, "refine_levels": None,
                       "weight_iters": 16, "mu_rtol": 1e-3, "refine_rounds": 4}
    option_rules = {"levels": Rule("int", low=3), "refine": Rule("bool"), "refine_band": Rule("float", low=0),
                    "refine_levels": Rule("int", low=3, none=True), "weight_iters": Rule("int", low=1),
                    "mu_rtol": Rule("float", low=0), "refine_rounds": Rule("int", low=0)}

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        M = self.options["levels"]
        if not isinstance(M, (int, np.integer)) or M < 3:
            raise SolverOptionError(f"dp: levels must be an integer >= 3, got {M!r}")
        self.grid = grid = SGrid(problem, K, interior=1)
        self.checks = grid.regular_points()
        joints = list(problem.life_joints)
        self.d_ref = grid.damage_ref
        self._damage_data = (
            np.ascontiguousarray(grid.theta), np.ascontiguousarray(grid.m_out[:, :, joints]),
            np.ascontiguousarray(grid.c_out[:, :, joints]), np.ascontiguousarray(grid.G[:, :, joints]),
            np.ascontiguousarray(grid.damage_weights / self.d_ref), problem.life_exponents)
        self.mvc = self._maximum_velocity_curve()
        self.levels = self._pinned(np.linspace(0.0, 1.0, M)[None, :] * self.mvc[:, None])
        self._tables = self._tabulate(self.levels, self.checks)  # the first call also compiles (or loads) the kernels
        t = self._tables   # one sweep compiles (or loads) the sweep's kernels in setup, not in the timed solve
        weighted = np.empty(t.time.shape, dtype=np.float32)
        _weighted(t.damage, np.full(len(joints), 1.0 / len(joints)), weighted)
        _sweep(t.time, weighted, t.damage, t.lo, t.offset, 1.0)

    def _pinned(self, levels: np.ndarray) -> np.ndarray:
        """levels with the boundary rule's nodes at the original's path speed (all their levels)."""
        levels[self.grid.pinned_nodes()] = np.sqrt(self.grid.pinned_b)
        return levels

    def _maximum_velocity_curve(self) -> np.ndarray:
        """Highest sd at every node with a = 0: speed limits, cap, and drive torque (bisection in b,
        over the check points at that node from both adjacent intervals)."""
        grid, ch = self.grid, self.checks
        node = ch.interval + (ch.theta >= 1.0)
        at_node = (ch.theta == 0.0) | (ch.theta == 1.0)
        b_hi = np.full(grid.n_nodes, self.problem.path_speed_max ** 2)
        np.minimum.at(b_hi, node[at_node], ch.b_max[at_node])

        def feasible(b):  # per node: all its points within the torque (and acceleration) limits at a = 0
            bp = b[node[at_node]][:, None]
            base = ch.c[at_node] * bp + ch.g[at_node] + ch.viscous[at_node] * np.sqrt(bp)
            ok_rows = np.all((base + ch.coulomb_hi[at_node] <= grid.limits)
                             & (base + ch.coulomb_lo[at_node] >= -grid.limits), axis=1)
            ok = np.ones(grid.n_nodes, dtype=bool)
            np.logical_and.at(ok, node[at_node], ok_rows)
            return ok

        lo, hi = np.zeros(grid.n_nodes), b_hi.copy()
        top_ok = feasible(hi)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            ok = feasible(mid)
            lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        return np.sqrt(np.where(top_ok, b_hi, lo))

    def _tabulate(self, levels: np.ndarray, checks: CheckPoints, kept: Tables | None = None,
                  changed: np.ndarray | None = None) -> Tables:
        """The Tables of `levels` under `checks`. With `kept` (the tables of the same levels
        under fewer check points) only the intervals `changed` (those given new points) are
        computed again; the others' points, and so their transitions, are the same."""
        grid = self.grid
        n_int, M = grid.n_nodes - 1, levels.shape[1]
        starts, f = _points_by_interval(checks, n_int)
        args = (f["theta"], f["m"], f["c"], f["g"], f["viscous"], f["coulomb_hi"], f["coulomb_lo"],
                f["b_max"], grid.limits)
        todo = np.ones(n_int, dtype=bool)
        if kept is not None:
            todo[:] = False
            todo[changed] = True
        lo, hi = _band(levels, grid.ds, todo, starts, *args)
        count = np.maximum(hi - lo + 1, 0)   # admissible band of each (j, m); 0: none
        lo = np.minimum(lo, M - 1)
        if kept is None:
            kept = Tables(lo, count, np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.float32),
                          np.zeros((self._damage_data[1].shape[2], 0), dtype=np.float32))
        else:
            lo, count = np.where(todo[:, None], lo, kept.lo), np.where(todo[:, None], count, kept.count)
        offset = np.zeros(n_int * M + 1, dtype=np.int64)
        np.cumsum(count, out=offset[1:])
        time, damage = _tabulate(levels, grid.ds, lo, offset, todo, kept.offset, kept.time, kept.damage, starts,
                                 *args, *self._damage_data)
        return Tables(lo, count, offset, time, damage)

    # --- the Lagrangian outer loop ------------------------------------------------------------
    def _optimise(self, tables: Tables, cycle_s: float, weights: np.ndarray, mu: float, iterations: int,
                  first_step: float):
        """(best levels path or None, upper bound, lower bound, passes, mu, weights), starting
        from joint weights `weights` and time price `mu`."""
        weighted = np.empty(tables.time.shape, dtype=np.float32)
        best_path, upper, lower, passes = None, np.inf, -np.inf, 0

        def sweep(price):
            return _sweep(tables.time, weighted, tables.damage, tables.lo, tables.offset, price)

        for it in range(iterations):
            self.deadline.check()   # between weight updates (a sweep takes milliseconds)
            _weighted(tables.damage, weights, weighted)
            found = self._least_feasible_price(sweep, cycle_s, mu)
            passes += found[4]
            if found[0] is None:
                return None, np.inf, np.inf, passes, mu, weights
            path, t, d, mu = found[:4]
            lower = max(lower, float(weights @ d + mu * (t - cycle_s)))
            worst = float(d.max())
            if worst < upper:
                upper, best_path = worst, path.copy()
            # move weight towards the joints with the largest damage
            step = first_step / np.sqrt(it + 1.0)
            weights = weights * np.exp(step * (d / max(worst, 1e-300) - 1.0))
            weights /= weights.sum()
            self.deadline.tick(f"DP weight update {it + 1}: worst damage between {lower:.6g} and {upper:.6g}")
        return best_path, upper, lower, passes, mu, weights

    def _least_feasible_price(self, sweep, cycle_s: float, mu: float):
        """(path, time, damage, price, sweeps) of the optimum at the least time price, within
        a factor 1 + mu_rtol, whose optimum meets the cycle time, searched from mu; path None
        when no price up to MAX_PRICE does (or no level sequence meets the limits). The time
        of the optimum falls as the price rises. The bracket is walked from mu in factors that
        start at PRICE_STEP and square at every step (the price moves little between two
        weight updates, but far from the first guess), then bisected on a log scale."""
        path, t, d = sweep(mu)
        passes, factor = 1, PRICE_STEP
        if path[0] < 0:
            return None, None, None, mu, passes
        mu_lo = mu_hi = mu
        while t > cycle_s:
            mu_lo, mu_hi = mu_hi, mu_hi * factor
            if mu_hi > MAX_PRICE:
                return None, None, None, mu, passes
            path, t, d = sweep(mu_hi)
            passes, factor = passes + 1, factor * factor
        feasible = (path, t, d)
        if mu_lo == mu_hi:  # mu already feasible: walk down to find a bracket
            while mu_lo > MIN_PRICE:
                mu_lo /= factor
                p2, t2, d2 = sweep(mu_lo)
                passes, factor = passes + 1, factor * factor
                if t2 > cycle_s:
                    break
                feasible, mu_hi = (p2, t2, d2), mu_lo
            else:
                mu_lo = 0.0   # every price down to MIN_PRICE meets the cycle time
        while mu_hi > mu_lo * (1.0 + self.options["mu_rtol"]) and mu_lo > 0.0:
            mid = np.sqrt(mu_lo * mu_hi)
            p2, t2, d2 = sweep(mid)
            passes += 1
            if t2 <= cycle_s:
                feasible, mu_hi = (p2, t2, d2), mid
            else:
                mu_lo = mid
        return (*feasible, mu_hi, passes)

    def _b_of(self, levels: np.ndarray, path: np.ndarray) -> np.ndarray:
        return levels[np.arange(levels.shape[0]), path] ** 2

    def _solve(self, x0: Retiming | None) -> RawResult:
        cycle = self.problem.cycle_time_s
        # the set-up's levels, check points and tables: a solve adds points for itself only
        levels, checks, tables = self.levels, self.checks, self._tables
        history, passes, rounds = [], 0, 0
        n_life = len(self.problem.life_joints)
        weights, mu = np.full(n_life, 1.0 / n_life), 1.0
        iterations, first_step = self.options["weight_iters"], 2.0
        stages = ["coarse"] + (["refined"] if self.options["refine"] else [])
        for stage in stages:
            while True:
                path, upper, lower, n_pass, mu, weights = self._optimise(tables, cycle, weights, mu,
                                                                         iterations, first_step)
                passes += n_pass
                if path is None:
                    # a statement about the level grid, not a proof that no timing exists
                    return RawResult(Status.ERROR, None, nit=passes, history=tuple(history),
                                     message=f"no sequence of the {levels.shape[1]} speed levels meets the limits "
                                             f"within the cycle time {cycle:.4f} s{boundary_note(self.problem)} "
                                             f"({stage} grid; not a proof that no timing does); "
                                             f"raise levels or K")
                b = self._b_of(levels, path)
                bad, theta, worst_ratio = self.grid.worst_violations(b)
                history.append(IterationRecord(upper * self.d_ref, max(worst_ratio - 1.0, 0.0)))
                if bad.size == 0:
                    break
                if rounds == self.options["refine_rounds"]:
                    return RawResult(Status.MAX_ITER, None, nit=passes, history=tuple(history),
                                     message=f"limits still exceeded between check points after {rounds} rounds "
                                             f"(worst ratio {worst_ratio:.5f})", refine_rounds=rounds)
                checks = CheckPoints.concatenate([checks, self.grid.check_points(bad, theta)])
                tables = self._tabulate(levels, checks, kept=tables, changed=bad)
                self.deadline.check()
                rounds += 1
            if stage == "coarse" and self.options["refine"]:
                spacing = self.mvc / (levels.shape[1] - 1)
                centre = levels[np.arange(levels.shape[0]), path]
                half = self.options["refine_band"] * spacing
                low = np.clip(centre - half, 0.0, self.mvc)
                high = np.clip(centre + half, 0.0, self.mvc)
                n_fine = self.options["refine_levels"] or max(11, levels.shape[1] // 4)
                levels = self._pinned(low[:, None] + np.linspace(0.0, 1.0, n_fine)[None, :] * (high - low)[:, None])
                tables = self._tabulate(levels, checks)
                # the refined problem is a perturbation: start from the coarse multipliers, small steps
                iterations, first_step = max(2, iterations // 4), 0.5
        gap = (upper - lower) / upper if upper > 0 else 0.0
        return RawResult(
            Status.OPTIMAL, self.grid.retiming(b), objective=upper * self.d_ref, nit=passes,
            message=f"{passes} DP sweeps; duality gap {100 * gap:.3f} % on the grid; {rounds} refinement "
                    f"round(s); worst dense limit ratio {worst_ratio:.5f}",
            history=tuple(history), refine_rounds=rounds,
            extras={"b": b, "duality_gap": gap, "upper_bound": upper * self.d_ref,
                    "lower_bound": lower * self.d_ref, "time_price": mu, "joint_weights": weights,
                    "levels": levels.shape[1], "band_width": tables.band_width, "grid_damage": self.grid.damage(b)})
