import pytest

from pathlife.problems import evaluate, load_problem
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
