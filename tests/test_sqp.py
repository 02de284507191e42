"""The time-grid back-ends: the paper's sparse SQP and scipy's SLSQP."""

import pytest

from pathlife.problems import evaluate, load_problem
from pathlife.solvers import Status, solve


@pytest.fixture(scope="module")
def planar():
    return load_problem("planar2-swing")


@pytest.mark.xfail(strict=True, reason="the epigraph form stops at a stationary point of its own NLP, "
                                        "7.129 kh on planar2 K = 20, below the paper form's 7.352 kh (the "
                                        "time-grid NLP is not convex); open in issue 3")
def test_sqp_epigraph_form_agrees(planar):
    paper = evaluate(planar, solve(planar, "sqp-sparse", K=20).retiming).worst_life_kh
    epigraph = solve(planar, "sqp-sparse", K=20, form="epigraph")
    assert epigraph.success
    assert evaluate(planar, epigraph.retiming).worst_life_kh == pytest.approx(paper, rel=2e-3)


def test_sqp_is_never_worse_than_its_start(planar):
    solution = solve(planar, "sqp-sparse", K=20)
    assert solution.success
    assert solution.history[-1].objective <= solution.history[0].objective
    start = evaluate(planar, planar.original_retiming()).worst_life_kh
    assert evaluate(planar, solution.retiming).worst_life_kh >= start


def test_a_shorter_feasible_cycle_time_still_solves(planar):
    faster = planar.replace(cycle_time_s=0.9 * planar.cycle_time_s)
    solution = solve(faster, "sqp-sparse", K=20)
    evaluation = evaluate(faster, solution.retiming)
    assert solution.success and evaluation.feasible
    assert evaluation.motion_time_s == pytest.approx(faster.cycle_time_s)


@pytest.mark.parametrize("name, K", [("planar2-swing", 10), ("m16ib-xz", 20)])
def test_the_evaluator_catches_the_knot_only_violation(name, K):
    """The paper's formulation (interior = 0, no refinement) meets the limits at the knots only;
    at 1 kHz its solution exceeds the torque limit (measured 2.26x on planar2 at K = 10, 1.72x on
    m16ib at K = 20), so the back-end does not call it a success."""
    problem = load_problem(name)
    solution = solve(problem, "sqp-sparse", K=K, interior=0, refine_rounds=0)
    assert not solution.success  # planar2: "limits exceeded between points"; m16ib: iteration limit
    knot_only = evaluate(problem, solution.extras["last_retiming"])
    assert not knot_only.feasible and max(knot_only.max_torque_ratio) > 1.1


def test_a_non_converged_sqp_says_so_and_returns_the_original(planar):
    solution = solve(planar, "sqp-sparse", K=20, maxiter=3)
    assert solution.status is Status.MAX_ITER
    assert solution.retiming.duration_s == pytest.approx(planar.original_cycle_time_s)
