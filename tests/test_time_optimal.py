import pytest

from pathlife.problems import evaluate, load_problem
from pathlife.problems.path import JointPath
from pathlife.problems.problem import Problem
from pathlife.solvers import Status, available_solvers, minimum_cycle_time, solve


@pytest.fixture(scope="module", params=["planar2-swing", "m16ib-xz"])
def case(request):
    problem = load_problem(request.param)
    return problem, minimum_cycle_time(problem)


def test_time_optimal_timing_is_feasible_and_faster(case):
    problem, fastest = case
    assert fastest is not None and fastest.cycle_time_s < problem.original_cycle_time_s
    evaluation = evaluate(problem.replace(cycle_time_s=fastest.cycle_time_s), fastest.retiming)
    assert evaluation.feasible, evaluation.violations      # at 1 kHz, not only at toppra's grid
    assert max(evaluation.max_torque_ratio) > 0.999        # time-optimal rides a limit


@pytest.mark.parametrize("solver", available_solvers())
def test_below_t_min_is_infeasible_before_any_solve(case, solver):
    problem, fastest = case
    solution = solve(problem.replace(cycle_time_s=0.99 * fastest.cycle_time_s), solver, K=20)
    assert solution.status is Status.INFEASIBLE and "T_min" in solution.message
    assert solution.setup_s == 0.0 and solution.solve_s == 0.0


def test_convex_is_feasible_just_above_t_min():
    """The convex grid needs slightly more than toppra's fine-grid T_min (a piecewise-constant
    sdd on K intervals): measured feasible at 1.01 T_min from K = 100 and at 1.001 T_min at K = 800."""
    problem = load_problem("planar2-swing")
    fastest = minimum_cycle_time(problem)
    for K, factor in ((100, 1.01), (800, 1.001)):
        quick = problem.replace(cycle_time_s=factor * fastest.cycle_time_s)
        solution = solve(quick, "convex", K=K)
        assert solution.success, (K, factor, solution.message)
        assert evaluate(quick, solution.retiming).feasible


def test_t_min_does_not_depend_on_how_slow_the_original_is():
    """The path-speed cap is kappa / min(T_original, T): taken from T_original alone, a slow
    original could never be re-timed below T_original / kappa (a UR5 move sampled over 2 s
    got T_min = 0.67 s, the same path over 0.6 s 0.44 s). The same path at three speeds now
    has one T_min, a cycle just above it solves, and one just below is refused."""
    base = load_problem("planar2-swing")
    path = base.path
    shortest = []
    for stretch in (1.0, 3.0, 6.0):
        slow = JointPath.from_samples(path.s_knots * path.original_duration_s * stretch, path.q_knots)
        problem = Problem(base.robot, slow, name=f"planar2 x{stretch}")
        fastest = minimum_cycle_time(problem)
        shortest.append(fastest.cycle_time_s)
        if stretch == 6.0:
            assert fastest.cycle_time_s < problem.original_cycle_time_s / problem.path_speed_cap
            quick = problem.replace(cycle_time_s=1.01 * fastest.cycle_time_s)
            solution = solve(quick, "convex", K=100)
            assert solution.success, solution.message
            assert evaluate(quick, solution.retiming).feasible
            refused = solve(problem.replace(cycle_time_s=0.99 * fastest.cycle_time_s), "convex", K=100)
            assert refused.status is Status.INFEASIBLE and "T_min" in refused.message
    assert max(shortest) == pytest.approx(min(shortest), rel=2e-3)


def test_an_original_too_fast_for_any_timing_is_infeasible_before_any_solve():
    """At its own cycle time the pre-check was skipped, so a motion no timing can run in its
    duration went to the back-ends (sqp-sparse ran 25-36 s to its iteration limit on such
    motions): toppra's T_min above the cycle proves it first."""
    base = load_problem("planar2-swing")
    fastest = minimum_cycle_time(base)
    path = base.path
    rushed = JointPath.from_samples(path.s_knots * 0.9 * fastest.cycle_time_s, path.q_knots)
    problem = Problem(base.robot, rushed, name="planar2 rushed")
    assert not evaluate(problem, problem.original_retiming()).feasible
    solution = solve(problem, "sqp-sparse", K=30)
    assert solution.status is Status.INFEASIBLE and "T_min" in solution.message
    assert solution.setup_s == 0.0 and solution.solve_s == 0.0
