"""Plain-text rendering of evaluations for the terminal."""

from __future__ import annotations

from ..problems.evaluate import Evaluation, joint_label


def _life(value_kh: float) -> str:
    return "inf" if value_kh == float("inf") else f"{value_kh:,.1f}"


def evaluation_table(evaluation: Evaluation, title: str = "") -> str:
    """A per-joint table (life, torque and speed ratios) and a summary line."""
    n = len(evaluation.max_torque_ratio)
    lines = [title] if title else []
    lines.append(f"{'joint':<6}{'life (kh)':>14}{'torque/limit':>14}{'speed/limit':>13}")
    for j in range(n):
        label = joint_label(j)
        life = _life(evaluation.life_kh[label]) if label in evaluation.life_kh else "-"
        lines.append(f"{label:<6}{life:>14}{evaluation.max_torque_ratio[j]:>14.3f}"
                     f"{evaluation.max_speed_ratio[j]:>13.3f}")
    lines.append(f"cycle time {evaluation.cycle_time_s:.4f} s (motion {evaluation.motion_time_s:.4f} s); "
                 f"worst life {_life(evaluation.worst_life_kh)} kh on {evaluation.worst_joint}; "
                 f"judged at {evaluation.rate_hz:g} Hz")
    lines.append("feasible: yes" if evaluation.feasible else "feasible: NO - " + "; ".join(evaluation.violations))
    return "\n".join(lines)
