"""The verdict on the terminal: one evaluation as a per-joint table, the robot line, the gain lines."""

from __future__ import annotations

from ..problems.evaluate import Evaluation, joint_label


def robot_line(robot) -> str:
    return f"robot: {robot.name} ({robot.source})"


#: Lives from this many kh on are written in scientific notation (a nearly unloaded joint's
#: life runs to 1e30 kh and more, which in digits broke the table's columns).
LIFE_SCIENTIFIC_KH = 1e9


def _life(value_kh: float | None) -> str:
    """A life for the terminal; None is an infinite life as JSON carries it."""
    if value_kh is None or value_kh == float("inf"):
        return "inf"
    return f"{value_kh:.3e}" if value_kh >= LIFE_SCIENTIFIC_KH else f"{value_kh:,.1f}"


def _ratio(value: float | None, width: int) -> str:
    return f"{'-':>{width}}" if value is None else f"{value:>{width}.3f}"


def _largest(ratios: list[float | None]) -> str:
    known = [r for r in ratios if r is not None]
    return f"{max(known):.3f}x" if known else "-"


def evaluation_table(evaluation: Evaluation, title: str = "") -> str:
    """A per-joint table (life, torque and speed ratios, the acceleration, jerk and torque-rate
    ratios where the robot has such limits, then the roughness against the original's: peak
    jerk and peak torque rate over the original's, and the largest torque step in N m) and a
    summary line."""
    n = len(evaluation.max_torque_ratio)
    optional = [(name, values) for name, values in (("accel/limit", evaluation.max_accel_ratio),
                                                    ("jerk/limit", evaluation.max_jerk_ratio),
                                                    ("dtau/limit", evaluation.max_torque_rate_ratio))
                if any(v is not None for v in values)]
    optional += [("jerk/orig", evaluation.jerk_vs_original), ("dtau/orig", evaluation.torque_rate_vs_original)]
    lines = [title] if title else []
    lines.append(f"{'joint':<6}{'life (kh)':>14}{'torque/limit':>14}{'speed/limit':>13}"
                 + "".join(f"{name:>13}" for name, _ in optional) + f"{'step (N m)':>12}")
    for j in range(n):
        label = joint_label(j)
        life = _life(evaluation.life_kh[label]) if label in evaluation.life_kh else "-"
        lines.append(f"{label:<6}{life:>14}{evaluation.max_torque_ratio[j]:>14.3f}"
                     f"{evaluation.max_speed_ratio[j]:>13.3f}" + "".join(_ratio(v[j], 13) for _, v in optional)
                     + f"{evaluation.max_torque_step_nm[j]:>12.3g}")
    lines.append(f"cycle time {evaluation.cycle_time_s:.4f} s (motion {evaluation.motion_time_s:.4f} s); "
                 f"worst life {_life(evaluation.worst_life_kh)} kh on {evaluation.worst_joint}; "
                 f"judged at {evaluation.rate_hz:g} Hz")
    lines.append("roughness against the original at the same rate: " + ", ".join(
        f"{what} up to {_largest(values)}" for what, values in (
            ("peak jerk", evaluation.jerk_vs_original), ("peak torque rate", evaluation.torque_rate_vs_original),
            ("largest torque step", evaluation.torque_step_vs_original))))
    lines.append("feasible: yes" if evaluation.feasible else "feasible: NO - " + "; ".join(evaluation.violations))
    return "\n".join(lines)


def _percent(gain: float | None) -> str:
    """A relative gain as a signed percentage; None (an infinite life on either side) said so."""
    return "not finite (an infinite life)" if gain is None else f"{100 * gain:+.2f} %"


def gain_lines(record: dict) -> str:
    """The worst-life gain of a solution_record (after the sum of lives' gain, where that was
    the objective), naming its baseline: an infeasible original is said so, with the
    worst-life gain against the original slowed until feasible where there is one."""
    gain = f"worst-case life gain: {_percent(record['worst_life_gain'])}"
    if record.get("objective") == "sum":
        gain = (f"sum-of-lives gain (the objective): {_percent(record['sum_life_gain'])}; {gain} "
                "(the sum can rise while the worst life falls)")
    if record["baseline_feasible"]:
        return gain + " (against the original timing)"
    lines = [gain + " against the original timing, which is INFEASIBLE (see its verdict above): "
                    "not a meaningful baseline"]
    slowed = record["slowed_original"]
    if slowed is None:
        lines.append(f"no feasible baseline: {record['no_feasible_baseline']}")
    else:
        lines.append(f"worst-case life gain: {_percent(slowed['worst_life_gain'])} against the original slowed "
                     f"uniformly to {slowed['motion_time_s']:.4f} s (feasible; worst life "
                     f"{_life(slowed['evaluation']['worst_life_kh'])} kh)")
    return "\n".join(lines)
