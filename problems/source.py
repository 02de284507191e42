"""The problem a user names: a catalog case, or their own motion (joint CSV or TCP waypoints)
on their own robot (a TOML; default the embedded M-16iB). One function for the command line
and the batch jobs."""

from __future__ import annotations

from pathlib import Path

from ..models.errors import PathlifeError
from ..models.robot import RobotModel
from .catalog import load_problem
from .motion import WAYPOINT_BLEND_M, load_motion_csv, load_waypoints_csv
from .problem import Problem
from .ros_trajectory import is_ros_trajectory, load_ros_motion


def problem_from_source(*, problem: str | None = None, motion: str | None = None, waypoints: str | None = None,
                        robot: str | None = None, q_start: str | None = None, blend_m: float = WAYPOINT_BLEND_M,
                        cycle_time_s: float | None = None, objective: str | None = None) -> Problem:
    """Exactly one of problem (a catalog name), motion (CSV t, q1..qn; .yaml: ROS) or waypoints (CSV of TCP
    poses); robot (TOML) goes with motion or waypoints; q_start ("q1,q2,...", rad) seeds the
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
    model = RobotModel.from_toml(robot) if robot else RobotModel.m16ib()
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
