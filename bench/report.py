"""Plain-text rendering of evaluations for the terminal."""

from __future__ import annotations

from ..problems.evaluate import Evaluation, joint_label


def robot_record(robot) -> dict:
    """Which robot a verdict is about: its name and where it was loaded from (the TOML's path,
    or "embedded NAME"), so a verdict never leaves the robot to be guessed."""
    return {"name": robot.name, "source": robot.source}


def robot_line(robot) -> str:
    return f"robot: {robot.name} ({robot.source})"


def _life(value_kh: float) -> str:
    return "inf" if value_kh == float("inf") else f"{value_kh:,.1f}"


def _ratio(value: float | None, width: int) -> str:
    return f"{'-':>{width}}" if value is None else f"{value:>{width}.3f}"


def evaluation_table(evaluation: Evaluation, title: str = "") -> str:
    """A per-joint table (life, torque and speed ratios, and the acceleration and jerk ratios
    where the robot has such limits) and a summary line."""
    n = len(evaluation.max_torque_ratio)
    optional = [(name, values) for name, values in (("accel/limit", evaluation.max_accel_ratio),
                                                    ("jerk/limit", evaluation.max_jerk_ratio))
                if any(v is not None for v in values)]
    lines = [title] if title else []
    lines.append(f"{'joint':<6}{'life (kh)':>14}{'torque/limit':>14}{'speed/limit':>13}"
                 + "".join(f"{name:>13}" for name, _ in optional))
    for j in range(n):
        label = joint_label(j)
        life = _life(evaluation.life_kh[label]) if label in evaluation.life_kh else "-"
        lines.append(f"{label:<6}{life:>14}{evaluation.max_torque_ratio[j]:>14.3f}"
                     f"{evaluation.max_speed_ratio[j]:>13.3f}" + "".join(_ratio(v[j], 13) for _, v in optional))
    lines.append(f"cycle time {evaluation.cycle_time_s:.4f} s (motion {evaluation.motion_time_s:.4f} s); "
                 f"worst life {_life(evaluation.worst_life_kh)} kh on {evaluation.worst_joint}; "
                 f"judged at {evaluation.rate_hz:g} Hz")
    lines.append("feasible: yes" if evaluation.feasible else "feasible: NO - " + "; ".join(evaluation.violations))
    return "\n".join(lines)
