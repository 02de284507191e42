"""Solver agreement, written once and reused by every back-end's tests (cvxpy's
solver_test_helpers idea): a back-end's retiming, judged by the common 1 kHz evaluator,
must be feasible and reach the convex optimum's worst-case life within a stated tolerance."""

from __future__ import annotations

from functools import cache

from pathlife.problems import Problem, evaluate, load_problem
from pathlife.solvers import Solution, solve

#: The convex reference is solved on a fine grid: its life is within 0.1 % of the K -> inf value
#: on both embedded cases (measured: m16ib-xz 41.340 kh at K = 200, 41.365 kh at K = 1000).
REFERENCE_K = 200


@cache
def convex_optimum_kh(problem: Problem) -> float:
    """The evaluated worst life of the convex reference at REFERENCE_K (cached per problem)."""
    solution = solve(problem, "convex", K=REFERENCE_K)
    assert solution.success, solution.message
    evaluation = evaluate(problem, solution.retiming)
    assert evaluation.feasible, evaluation.violations
    return evaluation.worst_life_kh


@cache
def _catalog(problem_name: str) -> Problem:
    return load_problem(problem_name)


def _judged(problem: str | Problem, solver: str, K: int, **options):
    """(problem, solution, its 1 kHz evaluation) of `solver` at size K, asserted successful and feasible."""
    problem = _catalog(problem) if isinstance(problem, str) else problem
    solution = solve(problem, solver, K=K, **options)
    assert solution.success, f"{solver}: {solution.status}: {solution.message}"
    evaluation = evaluate(problem, solution.retiming)
    assert evaluation.feasible, f"{solver}: {evaluation.violations}"
    return problem, solution, evaluation


def assert_agrees_with_convex(problem: str | Problem, solver: str, K: int, rtol: float, **options) -> Solution:
    """`solver` on `problem` (a catalog name or a Problem) at size K is feasible at 1 kHz and
    within rtol of the optimum (below it by at most rtol: discretisation; above it by at most
    0.1 %: the reference's own grid error). Returns the solution, for further checks."""
    problem, solution, evaluation = _judged(problem, solver, K, **options)
    optimum = convex_optimum_kh(problem)
    assert evaluation.worst_life_kh >= optimum * (1.0 - rtol), (solver, evaluation.worst_life_kh, optimum)
    assert evaluation.worst_life_kh <= optimum * (1.0 + 1e-3), (solver, evaluation.worst_life_kh, optimum)
    return solution


def assert_agrees_with_convex_either_way(problem: str | Problem, solver: str, K: int, rtol: float,
                                         **options) -> Solution:
    """As assert_agrees_with_convex where convex's answer is not the optimum (its rate limits are
    a conservative restriction): both feasible at 1 kHz and the worst lives within rtol of the
    better one, which is the reference."""
    problem, solution, evaluation = _judged(problem, solver, K, **options)
    lives = (evaluation.worst_life_kh, convex_optimum_kh(problem))
    assert abs(lives[0] - lives[1]) <= rtol * max(lives), (solver, *lives)
    return solution
