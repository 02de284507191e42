"""The problem a user names: a catalog case, or their own motion (joint CSV or TCP waypoints)
on the robot they name (a TOML, or an embedded robot by name). One function for the command
line and the batch jobs, with the "no rougher than the original" limits both may ask for.

A motion never falls back to a default robot: a joint CSV read against the wrong arm is still
a path, and its verdict would look as trustworthy as any other."""

from __future__ import annotations

from pathlib import Path

from ..models.errors import PathlifeError
from ..models.robot import EMBEDDED_ROBOTS, RobotModel
from .catalog import load_problem
from .motion import WAYPOINT_BLEND_M, load_motion_csv, load_waypoints_csv
from .problem import Problem
from .ros_trajectory import is_ros_trajectory, load_ros_motion
from .sampling import DEFAULT_RATE_HZ
from .smoothness import limited_to_original, roughness_factors


def problem_from_source(*, jerk_limit: str | None = None, torque_rate_limit: str | None = None,
                        limit_rate_hz: float = DEFAULT_RATE_HZ, **source) -> Problem:
    """The problem `source` names (named_problem's arguments), with "no rougher than the
    original" limits where asked: jerk_limit and torque_rate_limit are 'original' or a factor
    such as '2x' of the original's peaks at limit_rate_hz, and a jerk limit caps the torque rate
    at the same factor unless torque_rate_limit is given ('none' for no torque-rate limit;
    problems/smoothness.py, roughness_factors); a bad one is a ProblemError naming --jerk-limit /
    --torque-rate-limit, raised before anything is loaded."""
    jerk, torque_rate = roughness_factors(jerk_limit, torque_rate_limit)
    problem = named_problem(**source)
    if jerk is None and torque_rate is None:
        return problem
    return limited_to_original(problem, jerk_factor=jerk, torque_rate_factor=torque_rate, rate_hz=limit_rate_hz)


def named_problem(*, problem: str | None = None, motion: str | None = None, waypoints: str | None = None,
                  robot: str | None = None, q_start: str | None = None, blend_m: float = WAYPOINT_BLEND_M,
                  cycle_time_s: float | None = None, objective: str | None = None) -> Problem:
    """Exactly one of problem (a catalog name), motion (CSV t, q1..qn; .yaml: ROS) or waypoints (CSV of TCP
    poses); robot (a TOML, or an embedded robot's name: m16ib, planar2) goes with, and is needed by,
    motion or waypoints; q_start ("q1,q2,...", rad) seeds the
    waypoints' IK. cycle_time_s and objective override the defaults."""
    changes = {}
    if cycle_time_s is not None:
        changes["cycle_time_s"] = cycle_time_s
    if objective is not None:
        changes["objective"] = objective
    given = [flag for flag, value in (("--problem", problem), ("--motion", motion), ("--waypoints", waypoints))
             if value]
    if len(given) != 1:
        raise PathlifeError("give one of --problem NAME (see `pathlife problems`), --motion CSV or --waypoints CSV"
                            + (f"; got {' and '.join(given)}" if given else ""))
    if problem:
        if robot:
            raise PathlifeError("--robot goes with --motion or --waypoints (a catalog problem brings its own robot)")
        return load_problem(problem, **changes)
    if not robot:
        raise PathlifeError(f"{given[0]} needs --robot: your robot's TOML (models/README.md), or "
                            f"{' or '.join(EMBEDDED_ROBOTS)} for an embedded robot")
    model = load_robot(robot)
    if motion:
        path = (load_ros_motion(motion, model.joint_names) if is_ros_trajectory(motion)
                else load_motion_csv(motion, model.n_joints))
        return Problem(model, path, name=Path(motion).stem, **changes)
    seed = None
    if q_start:
        try:
            seed = [float(v) for v in q_start.split(",")]
        except ValueError:
            raise PathlifeError(f"--q-start {q_start!r}: give the joint angles in rad, comma-separated") from None
    path = load_waypoints_csv(waypoints, model, seed, blend_m=blend_m)
    return Problem(model, path, name=Path(waypoints).stem, **changes)


def load_robot(robot: str) -> RobotModel:
    """The robot `robot` names: an embedded robot's name (m16ib, planar2) unless a file of that
    name exists, else a TOML path."""
    if robot in EMBEDDED_ROBOTS and not Path(robot).exists():
        return RobotModel.embedded(robot)
    return RobotModel.from_toml(robot)
