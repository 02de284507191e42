"""The gridded DP back-end (numba), checked against the convex reference."""

import numpy as np
import pytest

from pathlife.problems import evaluate
from pathlife.solvers import SolverOptionError, Status, solve


def test_dp_on_m16ib_is_feasible_and_close_to_convex(xz):
    solution = solve(xz, "dp", K=60, levels=60)
    evaluation = evaluate(xz, solution.retiming)
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    convex = evaluate(xz, solve(xz, "convex", K=60).retiming)
    assert evaluation.worst_life_kh == pytest.approx(convex.worst_life_kh, rel=0.01)


def test_reported_bounds_bracket_the_result(planar):
    solution = solve(planar, "dp", K=40, levels=40)
    x = solution.extras
    assert x["lower_bound"] <= x["upper_bound"] * (1 + 1e-9)
    assert x["duality_gap"] == pytest.approx((x["upper_bound"] - x["lower_bound"]) / x["upper_bound"])
    assert solution.objective == x["upper_bound"]


def test_a_finer_grid_never_loses_more_than_the_stated_gap(planar):
    lives = {}
    gaps = {}
    for size in (30, 90):
        solution = solve(planar, "dp", K=size, levels=size)
        lives[size] = evaluate(planar, solution.retiming).worst_life_kh
        gaps[size] = solution.extras["duality_gap"]
    assert lives[90] >= lives[30] * (1 - gaps[90] - gaps[30])


def test_dp_meets_a_shorter_cycle_time(planar):
    faster = planar.replace(cycle_time_s=0.9 * planar.cycle_time_s)
    solution = solve(faster, "dp", K=40, levels=40)
    evaluation = evaluate(faster, solution.retiming)
    assert solution.success and evaluation.feasible and evaluation.motion_time_s <= faster.cycle_time_s


def test_too_few_levels_for_the_cycle_time_is_a_status(planar):
    """Near T_min a coarse level grid has no admissible sequence: a status, and the original
    back. ERROR, not INFEASIBLE: the cycle time is feasible (1.0005 T_min), only the grid is
    too coarse for it, and INFEASIBLE means proven."""
    from pathlife.solvers import minimum_cycle_time
    tight = planar.replace(cycle_time_s=1.0005 * minimum_cycle_time(planar).cycle_time_s)
    solution = solve(tight, "dp", K=20, levels=5)
    assert solution.status is Status.ERROR and "levels" in solution.message
    assert solution.retiming.duration_s == pytest.approx(planar.original_cycle_time_s)


def test_bad_levels_option(planar):
    with pytest.raises(SolverOptionError, match="levels"):
        solve(planar, "dp", K=20, levels=2)


def test_dp_start_leads_sqp_sparse_to_the_same_optimum(planar):
    """The DP's retiming as the start of the paper's SQP reaches the optimum the SQP reaches
    from its default start (the original timing), within 0.2 %."""
    dp = solve(planar, "dp", K=40, levels=40)
    from_dp = solve(planar, "sqp-sparse", K=40, x0=dp.retiming)
    default = solve(planar, "sqp-sparse", K=40)
    assert dp.success and from_dp.success and default.success, (from_dp.message, default.message)
    life_from_dp = evaluate(planar, from_dp.retiming).worst_life_kh
    assert life_from_dp == pytest.approx(evaluate(planar, default.retiming).worst_life_kh, rel=2e-3)


def test_a_success_worse_than_the_original_at_1khz_is_not_a_success(xz):
    """3 speed levels at K = 20: on its own grid the DP finds a gain (0.6 % duality gap), the
    1 kHz evaluator finds 29.45 kh against the original's 29.84 kh. solve() says ERROR and
    keeps the original timing."""
    solution = solve(xz, "dp", K=20, levels=3, refine=False)
    assert solution.status is Status.ERROR and "below the original timing's" in solution.message
    original = evaluate(xz, xz.original_retiming())
    assert evaluate(xz, solution.retiming).worst_life_kh == original.worst_life_kh


def test_the_sweep_is_the_dynamic_programme_over_the_whole_table(planar):
    """The numba sweep (serial, reading only each band's entries of the ragged tables and w.D
    summed once) gives the optimal value of a plain numpy backward recursion over the full
    level-to-level table, and every transition outside a band is inadmissible."""
    from pathlife.solvers.dp_numba import GriddedDP, _admissible, _points_by_interval, _sweep, _weighted

    dp = GriddedDP(planar, 20, levels=15)
    t = dp._tables
    n_int, M = t.lo.shape
    L = t.damage.shape[0]
    grid = dp.grid
    starts, f = _points_by_interval(dp.checks, n_int)
    full_time = np.full((n_int, M, M), np.inf)
    full_damage = np.zeros((n_int, M, M, L))
    for j in range(n_int):
        for m in range(M):
            inside = t.lo[j, m] + np.arange(t.count[j, m])
            full_time[j, m, inside], full_damage[j, m, inside] = t.time[t.band(j, m)], t.damage[:, t.band(j, m)].T
            for mp in np.setdiff1d(np.arange(M), inside):
                b0, b1 = dp.levels[j, m] ** 2, dp.levels[j + 1, mp] ** 2
                moves = dp.levels[j, m] + dp.levels[j + 1, mp] > 0.0
                assert not (moves and _admissible(b0, b1, grid.ds, starts[j], starts[j + 1], f["theta"], f["m"],
                                                  f["c"], f["g"], f["viscous"], f["coulomb_hi"], f["coulomb_lo"],
                                                  f["b_max"], grid.limits, grid.limits.size))
    weights = np.linspace(1.0, 2.0, L) / np.linspace(1.0, 2.0, L).sum()
    mu = 2.0
    weighted = np.empty(t.time.shape, dtype=np.float32)
    _weighted(t.damage, weights, weighted)
    path, total_time, total_damage = _sweep(t.time, weighted, t.damage, t.lo, t.offset, mu)
    value = np.zeros(M)
    for j in range(n_int - 1, -1, -1):
        value = np.min(mu * full_time[j] + full_damage[j] @ weights + value[None, :], axis=1)
    assert path[0] >= 0 and np.isfinite(value.min())
    assert mu * total_time + weights @ total_damage == pytest.approx(value.min(), rel=1e-6)


def test_a_refinement_round_recomputes_only_its_intervals_and_gets_the_full_tables(xz):
    """Tables kept from fewer check points (only the start of some intervals), updated for
    the points those intervals get back, equal tables built from scratch with all points."""
    from pathlife.problems.s_grid import CheckPoints
    from pathlife.solvers.dp_numba import GriddedDP

    dp = GriddedDP(xz, 30, levels=25)
    changed = np.array([0, 7, 8, 21])
    c = dp.checks
    keep = ~(np.isin(c.interval, changed) & (c.theta > 0.0))
    fewer = CheckPoints(*(getattr(c, f)[keep] for f in CheckPoints.__dataclass_fields__))
    kept = dp._tabulate(dp.levels, fewer)
    updated = dp._tabulate(dp.levels, dp.checks, kept=kept, changed=changed)
    assert (kept.count != dp._tables.count).any()  # the points given back do remove transitions
    for field in ("lo", "count", "offset", "time", "damage"):
        np.testing.assert_array_equal(getattr(updated, field), getattr(dp._tables, field))
