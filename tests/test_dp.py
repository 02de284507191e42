"""The gridded DP back-end (numba), checked against the convex reference."""

import numpy as np
import pytest

from pathlife.problems import evaluate, load_problem
from pathlife.solvers import SolverOptionError, Status, solve


@pytest.fixture(scope="module")
def planar():
    return load_problem("planar2-swing")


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
    """Near T_min a coarse level grid has no admissible sequence: a status, and the original back."""
    from pathlife.solvers import minimum_cycle_time
    tight = planar.replace(cycle_time_s=1.0005 * minimum_cycle_time(planar).cycle_time_s)
    solution = solve(tight, "dp", K=20, levels=5)
    assert solution.status is Status.INFEASIBLE and "levels" in solution.message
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
    """The numba sweep (serial, reading only each band's first count entries and w.D summed
    once) gives the optimal value of a plain numpy backward recursion over the full table,
    and every entry past a band's count is inadmissible."""
    from pathlife.solvers.dp_numba import GriddedDP, _sweep, _weighted

    dp = GriddedDP(planar, 20, levels=15)
    lo, time, damage, count = dp._tables
    width = time.shape[2]
    assert all(np.isinf(time[j, m, count[j, m]:]).all() for j in range(time.shape[0]) for m in range(time.shape[1]))
    weights = np.linspace(1.0, 2.0, damage.shape[3]) / np.linspace(1.0, 2.0, damage.shape[3]).sum()
    mu = 2.0
    weighted = np.empty(time.shape, dtype=np.float32)
    _weighted(damage, count, weights, weighted)
    path, total_time, total_damage = _sweep(time, weighted, damage, lo, count, mu)
    n_int, M = lo.shape
    value = np.zeros(M)
    for j in range(n_int - 1, -1, -1):
        nxt = lo[j][:, None] + np.arange(width)[None, :]
        ahead = np.where(nxt < M, value[np.minimum(nxt, M - 1)], np.inf)
        value = np.min(mu * time[j].astype(float) + damage[j].astype(float) @ weights + ahead, axis=1)
    assert path[0] >= 0
    assert mu * total_time + weights @ total_damage == pytest.approx(value.min(), rel=1e-6)
