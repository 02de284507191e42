"""The convex back-end's linear acceleration and its jerk and torque-rate limits (issue 21,
items 1 and 3): a continuous along s, the retiming reproduces the optimised b(s), and the
1 kHz evaluator finds every rate within its limit."""


import numpy as np
import pytest
from conic_reference import assert_direct_model_meets_cvxpy
from solver_agreement import assert_agrees_with_convex

from pathlife.problems import evaluate, load_problem
from pathlife.problems.retiming import Retiming
from pathlife.problems.s_grid import SGrid
from pathlife.problems.sampling import sample
from pathlife.problems.smoothness import limited_to_original
from pathlife.solvers import SolverOptionError, solve
from pathlife.solvers.convex_clarabel import ConvexClarabel


@pytest.fixture(scope="module")
def planar_jerk(planar):
    return limited_to_original(planar, jerk_factor=1.0)


def _largest_torque_step_nm(problem, retiming) -> float:
    """The largest change of the drive torque, Coulomb term included (the step a drive sees),
    between 1 kHz samples."""
    return float(np.abs(np.diff(sample(problem, retiming).tau_drv_nm, axis=0)).max())


def _profile(grid: SGrid, b_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """A linear-acceleration profile (b, a) at the nodes from rest, a > 0 varying along s:
    b_0 = 0, b_{i+1} = b_i + ds (a_i + a_{i+1})."""
    a = b_scale * (1.0 + 0.5 * np.cos(np.pi * grid.s))
    return np.concatenate([[0.0], np.cumsum(grid.ds * (a[:-1] + a[1:]))]), a


def test_the_linear_retiming_reproduces_b_of_s(planar):
    """s(t) built from a linear acceleration has sd^2 = b(s) and sdd = a(s) of the grid's own
    formulas, at a rest start too, and lasts the grid's motion time."""
    grid = SGrid(planar, 12, acceleration="linear")
    b, a = _profile(grid, 1.0 / planar.original_cycle_time_s ** 2)
    retiming = grid.retiming(b, a)
    assert retiming.duration_s == pytest.approx(grid.motion_time(b, a), rel=1e-12)
    s, sd, sdd = retiming.sample(np.linspace(0.0, retiming.duration_s, 4001))
    i = np.minimum((s / grid.ds).astype(int), grid.n_nodes - 2)
    b_s, a_s, _ = grid.state_at(b, a, i, s / grid.ds - i)
    assert np.abs(sd ** 2 - b_s).max() <= 1e-6 * b.max()
    assert np.abs(sdd - a_s).max() <= 1e-4 * np.abs(a).max()


def test_the_quintic_hermite_meets_its_samples_and_is_c2():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.1, 0.3, 7))
    t -= t[0]
    s, sd, sdd = np.cumsum(rng.uniform(0.1, 1, 7)), rng.uniform(0.5, 2, 7), rng.normal(size=7)
    retiming = Retiming.quintic_hermite(t, s, sd, sdd)
    got = retiming.sample(t)
    for want, value in zip((s, sd, sdd), got, strict=True):
        assert value == pytest.approx(want, rel=1e-10, abs=1e-10)


def test_the_constant_acceleration_stays_the_default_without_rate_limits(planar, planar_jerk):
    assert not ConvexClarabel(planar, 10).grid.linear
    assert ConvexClarabel(planar_jerk, 10).grid.linear
    assert ConvexClarabel(planar, 10, acceleration="linear").grid.linear
    with pytest.raises(SolverOptionError, match="acceleration='linear'"):
        ConvexClarabel(planar_jerk, 10, acceleration="constant")
    with pytest.raises(SolverOptionError, match="acceleration"):
        solve(planar, "convex", K=10, acceleration="cubic")


def _torque_jump_nm(problem, retiming) -> float:
    """The largest change of the drive torque across the retiming's breakpoints (1e-9 s either
    side): the step an s-grid timing has at its nodes."""
    breaks = retiming.s_of_t.x[1:-1]
    before, after = (retiming.sample(breaks + d) for d in (-1e-9, 1e-9))
    tau = [problem.dynamics.at(s).tau_drv(sd, sdd) for s, sd, sdd in (before, after)]
    return float(np.abs(tau[1] - tau[0]).max())


def test_the_linear_acceleration_has_no_torque_steps(planar):
    """Asked for without a rate limit: the drive torque is continuous across the nodes, where
    the constant acceleration's steps."""
    constant = solve(planar, "convex", K=40)
    linear = solve(planar, "convex", K=40, acceleration="linear")
    assert linear.success and linear.evaluate().feasible, (linear.message, linear.evaluate().violations)
    assert _torque_jump_nm(planar, linear.retiming) <= 1e-3
    assert _torque_jump_nm(planar, constant.retiming) > 1.0


def test_the_linear_conic_model_reaches_cvxpys_optimum(planar_jerk):
    """The linear acceleration's zero rows, pins and rate rows assembled for Clarabel and stated
    in cvxpy have the same optimum (as test_convex's check of the constant one)."""
    assert_direct_model_meets_cvxpy(ConvexClarabel(planar_jerk, 20))


def test_jerk_no_rougher_than_the_original_on_m16ib_xz():
    """The done-when of issue 21 through the Python API: jerk limits at the original's peak,
    every 1 kHz jerk ratio within 1.001 and no drive-torque step above the original's largest
    (Coulomb left out, a step can exceed the original's: that needs a torque-rate limit too)."""
    xz = load_problem("m16ib-xz")
    limited = limited_to_original(xz, jerk_factor=1.0)
    solution = solve(limited, "convex", K=40)
    evaluation = solution.evaluate()
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    assert max(r for r in evaluation.max_jerk_ratio if r is not None) <= 1.001
    assert _largest_torque_step_nm(xz, solution.retiming) <= _largest_torque_step_nm(xz, xz.original_retiming())
    assert evaluation.worst_life_kh > evaluate(xz, xz.original_retiming()).worst_life_kh


def test_the_jerk_limit_binds_and_costs_life(planar, planar_jerk):
    free = solve(planar, "convex", K=20, acceleration="linear").evaluate()
    limited = solve(planar_jerk, "convex", K=20)
    evaluation = limited.evaluate()
    assert limited.success and evaluation.feasible, (limited.message, evaluation.violations)
    assert max(evaluation.max_jerk_ratio) > 0.99
    assert evaluation.worst_life_kh < free.worst_life_kh


def test_torque_rate_limits_hold_at_1khz(planar):
    limited = limited_to_original(planar, torque_rate_factor=1.0)
    solution = solve(limited, "convex", K=20)
    evaluation = solution.evaluate()
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    assert 0.99 < max(r for r in evaluation.max_torque_rate_ratio if r is not None) <= 1.001


#: (case, jerk factor, sqp-sparse K, marks). sqp-sparse starts from the convex timing at its K:
#: its own start where jerk limits are set, the original timing, leaves it short of the
#: tolerance on m16ib-xz (the DP start it uses without them cannot impose jerk limits).
AGREEMENT = [("planar2-swing", 1.0, 40, ()), ("planar2-swing", 2.0, 40, ()),
             ("m16ib-xz", 1.0, 50, (pytest.mark.slow,)), ("m16ib-xz", 2.0, 50, (pytest.mark.slow,))]


@pytest.mark.parametrize(("case", "factor", "K"), [pytest.param(c, f, k, marks=m) for c, f, k, m in AGREEMENT])
def test_convex_and_sqp_sparse_agree_under_jerk_limits(case, factor, K):
    """Both feasible at 1 kHz including the jerk, sqp-sparse within 0.5 % of the convex optimum
    (the helper also holds it to at most 0.1 % above: the better one is the reference)."""
    limited = limited_to_original(load_problem(case), jerk_factor=factor)
    start = solve(limited, "convex", K=K)
    assert start.success, start.message
    assert_agrees_with_convex(limited, "sqp-sparse", K=K, rtol=0.005, x0=start.retiming)
