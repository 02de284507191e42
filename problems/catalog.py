"""Embedded cases. `load_problem(name)` builds (once per process) and returns a Problem.

m16ib-xz, the paper's case study (section V, Fig. 1) rebuilt on our M-16iB model:
  - TCP (tool0, at the flange) in the vertical plane y = 0.4 m, tool pointing straight down
    (tool z = -z of the base; tool x = +x of the base), fixed along the path;
  - up then down like Fig. 1: (x, z) = (0.9, 0.3) -> (1.2, 1.1) -> (1.5, 0.3) m, the corner
    blended over 0.35 m on each side by a curvature-continuous quintic Bezier;
  - original timing: a controller-style linear move (problems/cartesian.py), constant TCP
    speed 0.75 m/s, S-curve ramps with 2.5 m/s^2 and 25 m/s^3, sampled at 1 kHz.
  Why these numbers: the case should load J1-J3 to a peak drive-torque ratio of 0.85 +- 0.05
  with no joint above 0.95, as a realistic, not saturated, original. With the ramps fixed,
  J2's peak is set by the start ramp and does not depend on the speed; J3's is set by the
  corner's centripetal acceleration and rises steeply with the cruise speed, which is
  therefore the one knob; tests/test_catalog.py checks the window. J3 has the shortest life,
  as in the paper's Table II.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from ..models.errors import ProblemError
from ..models.robot import RobotModel
from .cartesian import LinearMove, linear_move_path, motion_cycle_path
from .path import JointPath
from .problem import Problem

TOOL_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # columns: tool x, y, z


@dataclass(frozen=True)
class Case:
    name: str
    description: str
    build: Callable[[], Problem]


def _m16ib_xz() -> Problem:
    robot = RobotModel.m16ib()
    move = LinearMove(
        waypoints_m=np.array([[0.9, 0.4, 0.3], [1.2, 0.4, 1.1], [1.5, 0.4, 0.3]]),
        tool_rotation=TOOL_DOWN, speed_m_s=0.75, accel_m_s2=2.5, jerk_m_s3=25.0, blend_m=0.35)
    q_start = np.array([0.4, 0.3, 0.0, 0.0, -1.5, 0.0])  # elbow up, wrist flipped down
    path = linear_move_path(robot, move, q_start, rate_hz=1000.0)
    return Problem(robot, path, name="m16ib-xz")


def _m16ib_pick_place() -> Problem:
    """Four rest-to-rest moves with the tool down: approach (down to the pick), lift, traverse
    (0.8 m across at height), lower (down to the place), under one cycle time."""
    robot = RobotModel.m16ib()
    above_pick, pick = np.array([1.1, -0.4, 0.75]), np.array([1.1, -0.4, 0.35])
    above_place, place = np.array([1.1, 0.4, 0.75]), np.array([1.1, 0.4, 0.35])
    legs = [(above_pick, pick, 0.4), (pick, above_pick, 0.4), (above_pick, above_place, 1.0),
            (above_place, place, 0.4)]
    moves = [LinearMove(waypoints_m=np.array([a, b]), tool_rotation=TOOL_DOWN, speed_m_s=v, accel_m_s2=2.5,
                        jerk_m_s3=25.0) for a, b, v in legs]
    q_start = np.array([-0.35, 0.3, 0.0, 0.0, -1.5, 0.0])
    return Problem(robot, motion_cycle_path(robot, moves, q_start), name="m16ib-pick-place")


def _planar2_swing() -> Problem:
    """A quintic rest-to-rest joint move of the 2-link test arm, (-1.2, 1.6) -> (0.5, -0.3) rad
    in 1.4 s, sampled at 1 kHz; it loads both joints below their torque and speed limits."""
    duration_s = 1.4
    t = np.linspace(0.0, duration_s, 1401)
    x = t / duration_s
    blend = 10 * x**3 - 15 * x**4 + 6 * x**5
    q_start, q_end = np.array([-1.2, 1.6]), np.array([0.5, -0.3])
    path = JointPath.from_samples(t, q_start + np.outer(blend, q_end - q_start), ends="rest")
    return Problem(RobotModel.embedded("planar2"), path, name="planar2-swing")


CATALOG: dict[str, Case] = {case.name: case for case in (
    Case("m16ib-xz", "FANUC M-16iB, 18.37 kg payload: up-and-down TCP move in the plane y = 0.4 m, "
                     "tool down (the paper's case study, Fig. 1)", _m16ib_xz),
    Case("m16ib-pick-place", "FANUC M-16iB, tool down: approach, lift, traverse, lower; four rest-to-rest "
                             "moves under one cycle time", _m16ib_pick_place),
    Case("planar2-swing", "2-link planar test arm (made-up data): a quintic rest-to-rest joint move "
                          "in 1.4 s; small and fast, for tests", _planar2_swing),
)}


def available_problems() -> list[str]:
    return sorted(CATALOG)


@cache
def _cached(name: str) -> Problem:
    return CATALOG[name].build()


def load_problem(name: str, **changes) -> Problem:
    """The embedded case `name`; keyword changes go to Problem.replace (e.g. cycle_time_s)."""
    if name not in CATALOG:
        raise ProblemError(f"unknown problem {name!r}; the catalog has: {', '.join(available_problems())}")
    problem = _cached(name)
    return problem.replace(**changes) if changes else problem
