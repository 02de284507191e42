"""ROS trajectories in and out: a `trajectory_msgs/JointTrajectory` as YAML, no ROS install needed.

In: what `ros2 topic echo --once` prints for a JointTrajectory topic (the trailing `---` is
fine), or a `moveit_msgs/RobotTrajectory` saved to YAML (its `joint_trajectory` is read). The
joints are matched to the robot's by name, not by order; time is `time_from_start`, ROS 2
`sec` + `nanosec` or ROS 1 `secs` + `nsecs`: t = sec + 1e-9 nanosec [s]. When every point
carries velocities and accelerations (a MoveIt plan, or our own export), the motion between two
points is the quintic with those end positions, velocities and accelerations (the segment
ros2_control's joint_trajectory_controller executes for such points), sampled at DENSE_RATE_HZ
or finer into the path's samples, the points among them: sparse points then mean what the
controller makes of them, and the accelerations a spline through positions alone would miss
are kept. Points with positions only must come at MIN_RATE_HZ or faster and become the path's
samples as a motion CSV's rows do (problems/motion.py).

Out: the timed motion sampled at the rate the user chooses: positions [rad], velocities
[rad/s], accelerations [rad/s^2] of the common evaluator's trace (problems/evaluate.py) and
time_from_start rounded to the nanosecond (so a time read back is within 0.5 ns of the one
sampled; positions, velocities and accelerations are written as the shortest decimal that reads
back as the same double). replay_export judges a written file as a controller runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.interpolate import BPoly

from ..models.errors import ProblemError
from .evaluate import Evaluation, evaluate
from .motion import MIN_RATE_HZ
from .path import JointPath
from .problem import Problem
from .retiming import Retiming
from .sampling import DEFAULT_RATE_HZ

#: File suffixes read as a ROS trajectory by --motion (anything else is a motion CSV).
ROS_SUFFIXES = (".yaml", ".yml")
#: The default point rate of an export [Hz]: with velocities and accelerations on every point a
#: controller interpolates between points by quintics, so points need not come at the servo rate.
EXPORT_RATE_HZ = 100.0
#: The rate at which the quintic segments between points with velocities and accelerations are
#: sampled into path samples [Hz] (a segment already shorter than one step is kept whole).
DENSE_RATE_HZ = 1000.0
#: The spellings of time_from_start: ROS 2 first, then ROS 1.
_TIME_KEYS = (("sec", "nanosec"), ("secs", "nsecs"))
_NS_PER_S = 1_000_000_000


def is_ros_trajectory(motion_path: str | Path) -> bool:
    """Whether --motion names a ROS trajectory YAML (by its suffix)."""
    return Path(motion_path).suffix.lower() in ROS_SUFFIXES


@dataclass(frozen=True)
class JointTrajectory:
    """The numbers of a JointTrajectory message: N points of n joints, in the file's joint order.
    velocities_rad_s / accelerations_rad_s2 are None unless every point gives them."""

    joint_names: tuple[str, ...]
    time_s: np.ndarray                         # (N,) time_from_start
    positions_rad: np.ndarray                  # (N, n)
    velocities_rad_s: np.ndarray | None        # (N, n)
    accelerations_rad_s2: np.ndarray | None    # (N, n)

    def reordered(self, joint_names, where: str) -> JointTrajectory:
        """The same trajectory with its columns in the order of `joint_names` (the robot's):
        every robot joint must be in the file and every file joint on the robot."""
        unknown = [name for name in self.joint_names if name not in joint_names]
        if unknown:
            raise ProblemError(f"{where}: joint '{unknown[0]}' is not a driven joint of the robot "
                               f"({', '.join(joint_names)}); drive it in the robot TOML ([[joint]]), drop it from the "
                               f"trajectory, or give the robot it belongs to with --robot")
        missing = [name for name in joint_names if name not in self.joint_names]
        if missing:
            raise ProblemError(f"{where}: the robot's joint '{missing[0]}' is not in joint_names "
                               f"({', '.join(self.joint_names)}); give a position for every robot joint")
        order = [self.joint_names.index(name) for name in joint_names]

        def pick(values):
            return None if values is None else values[:, order]
        return JointTrajectory(tuple(joint_names), self.time_s, self.positions_rad[:, order],
                               pick(self.velocities_rad_s), pick(self.accelerations_rad_s2))


def _load_message(yaml_path: Path) -> dict:
    """The one message mapping of the file (a RobotTrajectory's joint_trajectory if it is one)."""
    try:
        text = yaml_path.read_text()
    except FileNotFoundError:
        raise ProblemError(f"{yaml_path}: motion file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemError(f"{yaml_path}: not a readable text file ({exc})") from None
    try:
        documents = [doc for doc in yaml.safe_load_all(text) if doc is not None]
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ProblemError(f"{yaml_path}: not valid YAML{at} ({getattr(exc, 'problem', None) or exc})") from None
    if len(documents) != 1:
        raise ProblemError(f"{yaml_path}: {len(documents)} YAML documents; give exactly one JointTrajectory "
                           f"(`ros2 topic echo --once`)")
    message = documents[0]
    if isinstance(message, dict) and isinstance(message.get("joint_trajectory"), dict):
        base = message.get("multi_dof_joint_trajectory")
        if isinstance(base, dict) and base.get("points"):
            raise ProblemError(f"{yaml_path}: the RobotTrajectory's multi_dof_joint_trajectory has points; pathlife "
                               f"re-times a serial arm's joint_trajectory only: empty its points")
        message = message["joint_trajectory"]          # moveit_msgs/RobotTrajectory
    if not isinstance(message, dict) or "joint_names" not in message or "points" not in message:
        raise ProblemError(f"{yaml_path}: not a JointTrajectory: the top level must be a mapping with "
                           f"joint_names and points (or a RobotTrajectory's joint_trajectory)")
    return message


def _numbers(values, where: str, field: str, n: int) -> np.ndarray:
    """A point's list of n finite numbers."""
    if not isinstance(values, list) or len(values) != n:
        got = f"{len(values)} values" if isinstance(values, list) else repr(values)
        raise ProblemError(f"{where}: {field} has {got} for {n} joint_names; give one number per joint")
    for value in values:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ProblemError(f"{where}: {field} holds {value!r}; every value must be a finite number")
    return np.array(values, dtype=float)


def _seconds(stamp, where: str) -> float:
    """time_from_start in s from {sec, nanosec} (ROS 2) or {secs, nsecs} (ROS 1)."""
    for sec_key, ns_key in _TIME_KEYS:
        if isinstance(stamp, dict) and sec_key in stamp:
            sec, ns = stamp[sec_key], stamp.get(ns_key, 0)
            if not all(isinstance(v, int) and not isinstance(v, bool) for v in (sec, ns)) or not 0 <= ns < _NS_PER_S:
                raise ProblemError(f"{where}: time_from_start {stamp!r}: {sec_key} must be an integer and {ns_key} "
                                   f"an integer from 0 to 999999999")
            return (sec * _NS_PER_S + ns) / _NS_PER_S     # one rounding: the double nearest the time
    raise ProblemError(f"{where}: time_from_start must be a mapping with sec and nanosec (ROS 2) or secs and "
                       f"nsecs (ROS 1); got {stamp!r}")


def _optional(points: list[dict], field: str, where, n: int) -> np.ndarray | None:
    """velocities or accelerations: None unless every point gives them (an empty list is none)."""
    given = [bool(p.get(field)) for p in points]
    if not any(given):
        return None
    if not all(given):
        raise ProblemError(f"{where(given.index(False))}: no {field} while other points have them; give them on "
                           f"every point or on none")
    return np.array([_numbers(p[field], where(k), field, n) for k, p in enumerate(points)])


def read_joint_trajectory(yaml_path: str | Path) -> JointTrajectory:
    """The JointTrajectory of a YAML file, checked: joint names unique, at least one point, every
    point with one finite position per joint and a time_from_start, time strictly increasing."""
    yaml_path = Path(yaml_path)
    message = _load_message(yaml_path)
    names, points = message["joint_names"], message["points"]
    if not isinstance(names, list) or not names or not all(isinstance(name, str) for name in names):
        raise ProblemError(f"{yaml_path}: joint_names must be a non-empty list of joint names; got {names!r}")
    if len(set(names)) != len(names):
        twice = next(name for name in names if names.count(name) > 1)
        raise ProblemError(f"{yaml_path}: joint '{twice}' is listed twice in joint_names; list each joint once")
    if not isinstance(points, list) or not points:
        raise ProblemError(f"{yaml_path}: no points; a trajectory needs its sampled points")

    def where(k: int) -> str:
        return f"{yaml_path}: point {k}"
    for k, point in enumerate(points):
        if not isinstance(point, dict):
            raise ProblemError(f"{where(k)}: not a mapping with positions and time_from_start; got {point!r}")
    n = len(names)
    t = np.array([_seconds(p.get("time_from_start"), where(k)) for k, p in enumerate(points)])
    q = np.array([_numbers(p.get("positions"), where(k), "positions", n) for k, p in enumerate(points)])
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ProblemError(f"{where(k)}: time_from_start {t[k]:.9f} s does not come after point {k - 1}'s "
                           f"{t[k - 1]:.9f} s; times must strictly increase")
    return JointTrajectory(tuple(names), t, q, _optional(points, "velocities", where, n),
                           _optional(points, "accelerations", where, n))


def _quintic_samples(trajectory: JointTrajectory, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, q) sampled at rate_hz or faster from the piecewise quintics that match each point's
    position, velocity and acceleration (every point kept as a sample)."""
    t = trajectory.time_s
    per_segment = np.maximum(np.ceil(np.diff(t) * rate_hz - 1e-9).astype(int), 1)
    inner = [t[k] + np.arange(1, m) * (t[k + 1] - t[k]) / m for k, m in enumerate(per_segment)]
    t_dense = np.sort(np.concatenate([t, *inner]))
    q_dense = np.column_stack([
        BPoly.from_derivatives(t, np.column_stack([trajectory.positions_rad[:, j], trajectory.velocities_rad_s[:, j],
                                                   trajectory.accelerations_rad_s2[:, j]]))(t_dense)
        for j in range(trajectory.positions_rad.shape[1])])
    q_dense[np.searchsorted(t_dense, t)] = trajectory.positions_rad    # the points themselves, exactly
    return t_dense, q_dense


def load_ros_motion(yaml_path: str | Path, joint_names) -> JointPath:
    """The JointPath of a JointTrajectory YAML for a robot with these joint names (in its order)."""
    yaml_path = Path(yaml_path)
    trajectory = read_joint_trajectory(yaml_path).reordered(tuple(joint_names), str(yaml_path))
    t, q = trajectory.time_s, trajectory.positions_rad
    if trajectory.velocities_rad_s is not None and trajectory.accelerations_rad_s2 is not None:
        t, q = _quintic_samples(trajectory, DENSE_RATE_HZ)
    elif t.size > 1 and np.diff(t).max() > 1.0 / MIN_RATE_HZ + 1e-9:
        k = int(np.diff(t).argmax()) + 1
        raise ProblemError(f"{yaml_path}: points {k - 1} and {k} are {1e3 * (t[k] - t[k - 1]):.1f} ms apart; give "
                           f"points at {MIN_RATE_HZ:.0f} Hz or faster, or velocities and accelerations on every point")
    try:
        return JointPath.from_samples(t, q)      # too few samples, nothing moves
    except ProblemError as exc:
        raise ProblemError(f"{yaml_path}: {exc}") from None


def _time_from_start(t_s: float) -> dict:
    """{sec, nanosec} of a time >= 0, rounded to the nanosecond."""
    sec, nanosec = divmod(round(t_s * _NS_PER_S), _NS_PER_S)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def write_joint_trajectory(yaml_path: str | Path, trajectory: JointTrajectory) -> Path:
    """The trajectory as a JointTrajectory YAML (ROS 2 spelling, frame_id empty, effort empty)."""
    def row(values, k):
        return [] if values is None else [float(v) for v in values[k]]
    message = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(trajectory.joint_names),
        "points": [{"positions": row(trajectory.positions_rad, k), "velocities": row(trajectory.velocities_rad_s, k),
                    "accelerations": row(trajectory.accelerations_rad_s2, k), "effort": [],
                    "time_from_start": _time_from_start(float(t))} for k, t in enumerate(trajectory.time_s)]}
    yaml_path = Path(yaml_path)
    yaml_path.write_text(yaml.safe_dump(message, sort_keys=False, default_flow_style=None, width=1_000_000))
    return yaml_path


def timed_trajectory(problem: Problem, retiming: Retiming, rate_hz: float) -> JointTrajectory:
    """The problem's path under `retiming`, sampled by the common evaluator at rate_hz from
    t = 0 to the cycle time (a rest at s = 1 after the motion included); the step is the
    cycle time split into whole steps of at most 1 / rate_hz."""
    trace = evaluate(problem, retiming, rate_hz=rate_hz).trace
    return JointTrajectory(tuple(problem.robot.joint_names), trace.t_s, trace.q_rad, trace.qd_rad_s,
                           trace.qdd_rad_s2)


def replay_export(problem: Problem, yaml_path: str | Path, rate_hz: float = DEFAULT_RATE_HZ) -> Evaluation:
    """The common evaluator's verdict on an exported file as a controller running at rate_hz runs
    it: read back (with velocities and accelerations: the quintic segments between the points),
    timed as written, on the problem's robot and life joints. Points too far apart for the motion
    show here as a broken limit that the re-timing itself did not have."""
    path = load_ros_motion(yaml_path, problem.robot.joint_names)
    replayed = Problem(problem.robot, path, life_joints=problem.life_joints, name=problem.name)
    return evaluate(replayed, replayed.original_retiming(), rate_hz)
