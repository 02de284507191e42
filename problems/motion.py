"""A user's own motion: joint samples exported from a controller or a simulator.

CSV with a header row and the columns t, q1, ..., qn (t in s, q in rad), one row per sample,
time strictly increasing, at 50 Hz or faster (every step <= 20 ms). The path is the quintic
spline through the samples (problems/path.py), the original timing is theirs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..models.errors import ProblemError
from .path import JointPath

#: The slowest sample rate accepted [Hz]: coarser samples do not pin down accelerations.
MIN_RATE_HZ = 50.0


def load_motion_csv(csv_path: str | Path, n_joints: int | None = None) -> JointPath:
    """The JointPath of a motion CSV; `n_joints` (the robot's) is checked against the columns."""
    csv_path = Path(csv_path)
    try:
        frame = pd.read_csv(csv_path)
    except FileNotFoundError:
        raise ProblemError(f"{csv_path}: motion file not found") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ProblemError(f"{csv_path}: not a readable CSV ({exc})") from None
    columns = [str(c).strip() for c in frame.columns]
    joints = [c for c in columns if c != "t"]
    expected = [f"q{i + 1}" for i in range(len(joints))]
    if columns[:1] != ["t"] or joints != expected:
        raise ProblemError(f"{csv_path}: the header must be t, q1, ..., qn (t in s, q in rad); got "
                           f"{', '.join(columns)}")
    if n_joints is not None and len(joints) != n_joints:
        raise ProblemError(f"{csv_path}: {len(joints)} joint columns (q1..q{len(joints)}) but the robot has "
                           f"{n_joints} joints; give one column per URDF joint, in URDF order")
    values = frame.apply(pd.to_numeric, errors="coerce").to_numpy(float)
    unreadable = np.isnan(values) & ~frame.isna().to_numpy()
    if unreadable.any():
        row, col = (int(i) for i in np.argwhere(unreadable)[0])
        raise ProblemError(f"{csv_path}: line {row + 2}, column {columns[col]}: {frame.iat[row, col]!r} is not "
                           f"a number")
    t, q = values[:, 0], values[:, 1:]
    try:
        path = JointPath.from_samples(t, q)      # NaN/inf, too few samples, non-monotone time
    except ProblemError as exc:
        raise ProblemError(f"{csv_path}: {exc} (sample 0 is line 2)") from None
    largest_step = float(np.diff(t).max())
    if largest_step > 1.0 / MIN_RATE_HZ + 1e-9:
        line = int(np.diff(t).argmax()) + 3
        raise ProblemError(f"{csv_path}: samples {1e3 * largest_step:.1f} ms apart at line {line}; "
                           f"export at {MIN_RATE_HZ:.0f} Hz or faster")
    return path
