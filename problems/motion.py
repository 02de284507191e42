"""A user's own motion: joint samples exported from a controller or a simulator, or TCP waypoints.

Joint samples: CSV with a header row and the columns t, q1, ..., qn (t in s, q in rad), one
row per sample, time strictly increasing, at 50 Hz or faster (every step <= 20 ms). The path
is the quintic spline through the samples (problems/path.py), the original timing is theirs.
Waypoints: CSV x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad [, speed_m_s], turned into a blended
linear move with an S-curve timing, as the catalog's cases are (problems/cartesian.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pinocchio as pin

from ..models.errors import ProblemError
from ..models.robot import RobotModel
from ..models.sizes import checked_file
from .cartesian import LinearMove, linear_move_path
from .path import JointPath

#: The slowest sample rate accepted [Hz]: coarser samples do not pin down accelerations.
MIN_RATE_HZ = 50.0


def _read_csv(csv_path: Path, what: str) -> tuple[pd.DataFrame, list[str]]:
    """The frame of a user's CSV and its stripped column names; a missing or unreadable file is
    a ProblemError naming it."""
    try:
        frame = pd.read_csv(checked_file(csv_path, f"{what} file", "CSV"))
    except FileNotFoundError:
        raise ProblemError(f"{csv_path}: {what} file not found") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ProblemError(f"{csv_path}: not a readable CSV ({exc})") from None
    return frame, [str(c).strip() for c in frame.columns]


def load_motion_csv(csv_path: str | Path, n_joints: int | None = None) -> JointPath:
    """The JointPath of a motion CSV; `n_joints` (the robot's) is checked against the columns."""
    csv_path = Path(csv_path)
    frame, columns = _read_csv(csv_path, "motion")
    joints = [c for c in columns if c != "t"]
    expected = [f"q{i + 1}" for i in range(len(joints))]
    if columns[:1] != ["t"] or joints != expected:
        if _numbers_only(columns):   # pandas took the first sample for the header (and mangled it)
            raise ProblemError(f"{csv_path}: no header row; add 't,q1,...,q{len(columns) - 1}' as the first line "
                               "(t in s, q in rad)")
        raise ProblemError(f"{csv_path}: the header must be t, q1, ..., qn (t in s, q in rad); got "
                           f"{', '.join(columns)}")
    if n_joints is not None and len(joints) != n_joints:
        raise ProblemError(f"{csv_path}: {len(joints)} joint columns (q1..q{len(joints)}) but the robot has "
                           f"{n_joints} joints; give one column per driven joint ([[joint]] table), in URDF order")
    values = _finite_numbers(csv_path, frame, columns)
    t, q = values[:, 0], values[:, 1:]
    try:
        path = JointPath.from_samples(t, q)      # NaN/inf, too few samples, non-monotone time
    except ProblemError as exc:
        raise ProblemError(f"{csv_path}: {exc} (sample 0 is line 2)") from None
    steps = np.diff(t)
    too_long = steps > 1.0 / MIN_RATE_HZ + 1e-9
    if np.any(too_long):
        # where every step is too long, no line is the one to name (argmax picked one by rounding)
        first = int(np.flatnonzero(too_long)[0])
        where = (f"samples {1e3 * float(steps.max()):.1f} ms apart throughout" if np.all(too_long) else
                 f"samples {1e3 * float(steps[first]):.1f} ms apart at line {first + 3}")
        raise ProblemError(f"{csv_path}: {where}; export at {MIN_RATE_HZ:.0f} Hz or faster{_milliseconds_hint(t)}")
    return path


def _numbers_only(columns: list[str]) -> bool:
    """Whether every column name reads as a number (pandas appends '.1', '.2' to repeats)."""
    def number(name: str) -> bool:
        try:
            float(name)
        except ValueError:
            try:
                float(name.rsplit(".", 1)[0])
            except ValueError:
                return False
        return True
    return bool(columns) and all(number(name) for name in columns)


def _finite_numbers(csv_path: Path, frame: pd.DataFrame, columns: list[str]) -> np.ndarray:
    """The CSV's cells as floats; the first that is text, empty, NaN or inf is a ProblemError
    naming its line and column, the value printed as written (never as np.float64(...))."""
    values = frame.apply(pd.to_numeric, errors="coerce").to_numpy(float)
    text = np.isnan(values) & ~frame.isna().to_numpy()
    if text.any():
        row, col = (int(i) for i in np.argwhere(text)[0])
        raise ProblemError(f"{csv_path}: line {row + 2}, column {columns[col]}: {str(frame.iat[row, col])!r} is "
                           f"not a number")
    if not np.all(np.isfinite(values)):
        row, col = (int(i) for i in np.argwhere(~np.isfinite(values))[0])
        value = values[row, col]   # pandas reads an empty cell as NaN: the two cannot be told apart
        raise ProblemError(f"{csv_path}: line {row + 2}, column {columns[col]}: "
                           f"{'an empty or NaN cell' if np.isnan(value) else f'{value:g}'} is not a finite "
                           f"number; remove or repair that row")
    return values


def _milliseconds_hint(t: np.ndarray) -> str:
    """A hint when the time column reads as milliseconds: sampled too slowly in s, but at
    MIN_RATE_HZ or faster, and at least 0.1 s long, once divided by 1000."""
    t_s = t / 1000.0
    if float(np.diff(t_s).max()) <= 1.0 / MIN_RATE_HZ + 1e-9 and t_s[-1] - t_s[0] >= 0.1:
        return (f" (t runs {t[0]:g} to {t[-1]:g}: if that is in ms, give t in s, e.g. divide the column by "
                f"1000)")
    return ""


#: Defaults of a waypoint move where the CSV does not say (the embedded cases' ramps).
WAYPOINT_SPEED_M_S, WAYPOINT_ACCEL_M_S2, WAYPOINT_JERK_M_S3, WAYPOINT_BLEND_M = 0.5, 2.5, 25.0, 0.1
_WAYPOINT_COLUMNS = ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"]


def _middle_of_ranges(robot: RobotModel) -> np.ndarray:
    """The middle of each joint's position range; 0 for an unbounded (continuous) joint, whose
    middle -inf..inf is not a number."""
    bounded = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    return np.where(bounded, 0.5 * (np.where(bounded, robot.q_lower, 0.0) + np.where(bounded, robot.q_upper, 0.0)),
                    0.0)


def load_waypoints_csv(csv_path: str | Path, robot: RobotModel, q_start=None, *,
                       blend_m: float = WAYPOINT_BLEND_M, rate_hz: float = 1000.0) -> JointPath:
    """The JointPath of a TCP waypoint CSV: header x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad
    [, speed_m_s]; straight lines blended at the corners, constant tool orientation (every row
    the same), a jerk-limited S-curve at the cruise speed (the lowest speed_m_s given, else
    WAYPOINT_SPEED_M_S), the original timing derived as for the catalog (problems/cartesian.py).
    q_start seeds the IK at the first waypoint (default: the middle of the joint ranges, 0 for a
    joint without limits)."""
    csv_path = Path(csv_path)
    frame, columns = _read_csv(csv_path, "waypoint")
    if columns[:6] != _WAYPOINT_COLUMNS or columns[6:] not in ([], ["speed_m_s"]):
        raise ProblemError(f"{csv_path}: the header must be {', '.join(_WAYPOINT_COLUMNS)}[, speed_m_s]; got "
                           f"{', '.join(columns)}")
    values = _finite_numbers(csv_path, frame, columns)
    if len(values) < 2:
        raise ProblemError(f"{csv_path}: {len(values)} waypoint(s); a move needs at least 2")
    rpy = values[:, 3:6]
    if np.abs(rpy - rpy[0]).max() > 1e-9:
        row = int(np.flatnonzero(np.abs(rpy - rpy[0]).max(axis=1) > 1e-9)[0])
        raise ProblemError(f"{csv_path}: line {row + 2} changes the tool orientation; a linear move keeps it "
                           f"constant: give every row the orientation of line 2")
    speed = float(values[:, 6].min()) if values.shape[1] > 6 else WAYPOINT_SPEED_M_S
    if speed <= 0:
        raise ProblemError(f"{csv_path}: speed_m_s must be > 0 (m/s), got {speed}")
    move = LinearMove(waypoints_m=values[:, :3], tool_rotation=pin.rpy.rpyToMatrix(*rpy[0]), speed_m_s=speed,
                      accel_m_s2=WAYPOINT_ACCEL_M_S2, jerk_m_s3=WAYPOINT_JERK_M_S3, blend_m=blend_m)
    seed = _middle_of_ranges(robot) if q_start is None else np.asarray(q_start, dtype=float)
    if seed.shape != (robot.n_joints,):
        raise ProblemError(f"the IK seed has {seed.size} values; the robot has {robot.n_joints} joints")
    try:
        return linear_move_path(robot, move, seed, rate_hz=rate_hz)
    except ProblemError as exc:
        raise ProblemError(f"{csv_path}: {exc}") from None
