"""The tidy row of one solve, as the bench's runs.csv and a batch's table hold it."""

from __future__ import annotations

from ..problems.evaluate import joint_label


def _largest(ratios: list[float | None]) -> float:
    """The largest ratio among the joints that have that limit (NaN: none has)."""
    limited = [r for r in ratios if r is not None]
    return max(limited) if limited else float("nan")


def result_row(problem, solution, options: dict, identity: dict) -> dict:
    """The tidy row of one solve: identity columns (problem, solver, K, then `identity`), status,
    lives and limit ratios from the 1 kHz evaluator (the judgements solve() made of the
    solution's retiming and of the original), times, the solver's message."""
    original, ev = solution.evaluate_original(), solution.evaluate()
    row = {"problem": problem.name, "solver": solution.solver, "K": solution.K, **identity,
           "status": solution.status.value, "success": solution.success, "feasible": ev.feasible and solution.success}
    for j in problem.life_joints:
        row[f"life_{joint_label(j)}_kh"] = ev.life_kh[joint_label(j)]
    row.update({
        "worst_life_kh": ev.worst_life_kh, "worst_joint": ev.worst_joint,
        "gain": ev.worst_life_kh / original.worst_life_kh - 1.0 if solution.success else float("nan"),
        "max_torque_ratio": max(ev.max_torque_ratio), "max_speed_ratio": max(ev.max_speed_ratio),
        "max_accel_ratio": _largest(ev.max_accel_ratio), "max_jerk_ratio": _largest(ev.max_jerk_ratio),
        "cycle_time_s": problem.cycle_time_s, "motion_time_s": ev.motion_time_s,
        "setup_s": solution.setup_s, "solve_s": solution.solve_s, "solve_cpu_s": solution.solve_cpu_s,
        "nit": solution.nit, "options": repr(options), "message": solution.message})
    return row
