"""A multi-motion cycle: several rest-to-rest moves under one cycle time (m16ib-pick-place)."""

import numpy as np
import pytest

from pathlife.models import ProblemError
from pathlife.problems import evaluate, load_problem
from pathlife.problems.cartesian import LinearMove, motion_cycle_path, scurve
from pathlife.problems.catalog import TOOL_DOWN
from pathlife.solvers import solve

LEGS_M = [(0.4, 0.4), (0.4, 0.4), (0.8, 1.0), (0.4, 0.4)]   # (length, speed) of approach, lift, traverse, lower


@pytest.fixture(scope="module")
def pick_place():
    return load_problem("m16ib-pick-place")


def _junctions_s(problem):
    durations = [scurve(length, speed, 2.5, 25.0).x[-1] for length, speed in LEGS_M]
    return np.cumsum(durations)[:-1] / problem.original_cycle_time_s


def test_the_robot_stops_between_moves(pick_place):
    path = pick_place.path
    peak = np.abs(path.dq_ds(np.linspace(0, 1, 4001))).max()
    for s in _junctions_s(pick_place):
        assert np.abs(path.dq_ds(s)).max() < 1e-3 * peak


def test_time_moves_from_one_motion_to_another(pick_place):
    """At the same cycle time the life-optimal timing gives the traverse (J1, long-lived) less
    time and the vertical moves (J2, J3) more: the time split between the moves changes."""
    solution = solve(pick_place, "convex", K=100)
    assert solution.success
    evaluation = evaluate(pick_place, solution.retiming)
    original = evaluate(pick_place, pick_place.original_retiming())
    assert evaluation.feasible and evaluation.worst_life_kh > 1.2 * original.worst_life_kh
    t = np.linspace(0.0, pick_place.cycle_time_s, 20001)
    s = solution.retiming.sample(t)[0]
    bounds = np.concatenate([[0.0], _junctions_s(pick_place), [1.0]])
    retimed = np.diff(np.interp(bounds, s, t))
    planned = np.diff(bounds) * pick_place.original_cycle_time_s
    assert retimed.sum() == pytest.approx(planned.sum(), rel=1e-6)
    assert retimed[2] < 0.9 * planned[2]


def test_moves_must_join_up(m16ib):
    down = TOOL_DOWN
    a = LinearMove(np.array([[1.1, 0.0, 0.7], [1.1, 0.0, 0.4]]), down, 0.4, 2.5, 25.0)
    b = LinearMove(np.array([[1.1, 0.1, 0.4], [1.1, 0.1, 0.7]]), down, 0.4, 2.5, 25.0)
    with pytest.raises(ProblemError, match="move 1 starts at"):
        motion_cycle_path(m16ib, [a, b], np.zeros(6))
