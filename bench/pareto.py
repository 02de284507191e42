"""The life vs cycle-time sweep: T_min (toppra) to max_factor x the original cycle time."""

from __future__ import annotations

from functools import partial

import numpy as np

from ..models.errors import PathlifeError
from ..problems import evaluate
from ..problems.problem import Problem
from ..runs.execute import Execution
from ..solvers import minimum_cycle_time, solve
from .runner import size_options


def pareto_rows(problem: Problem, solver: str, K: int, points: int, max_factor: float = 1.5,
                progress=None, execution: Execution | None = None) -> list[dict]:
    """One row per cycle time: the time-optimal timing at T_min, then `solver` at points - 1
    cycle times up to max_factor x the original; lives from the 1 kHz evaluator. With an
    execution, the cycle times are solved in parallel (each worker gets the problem pickled)."""
    if points < 2:
        raise PathlifeError(f"a Pareto sweep needs at least 2 points, got {points}")
    fastest = minimum_cycle_time(problem)
    if fastest is None:
        raise PathlifeError(f"{problem.name}: no timing of this path meets the limits")
    at_t_min = evaluate(problem.replace(cycle_time_s=fastest.cycle_time_s), fastest.retiming)
    rows = [dict(cycle_time_s=fastest.cycle_time_s, solver="toppra (time-optimal)", status="optimal",
                 feasible=at_t_min.feasible, worst_life_kh=at_t_min.worst_life_kh, solve_s=fastest.solve_s)]
    longest_s = max_factor * problem.original_cycle_time_s
    times = [float(t) for t in np.linspace(fastest.cycle_time_s, longest_s, points)[1:]]
    if execution is None:
        for k, cycle in enumerate(times, 1):
            if progress:
                progress(f"[{k}/{len(times)}] T = {cycle:.4f} s ...")
            rows.append(pareto_point(problem, cycle, solver, K))
        return rows
    by_time = {}
    for index, outcome in execution.map_unordered(partial(pareto_point, problem, solver=solver, K=K), times):
        if isinstance(outcome, BaseException):
            raise PathlifeError(f"Pareto point T = {times[index]:.4f} s failed: {outcome}")
        by_time[index] = outcome
        if progress:
            progress(f"[{len(by_time)}/{len(times)}] T = {times[index]:.4f} s done")
    return rows + [by_time[i] for i in sorted(by_time)]


def pareto_point(problem: Problem, cycle_time_s: float, solver: str, K: int) -> dict:
    """One point of the sweep: `solver` at this cycle time, judged at 1 kHz (NaN life unless
    it succeeded and is feasible)."""
    p = problem.replace(cycle_time_s=cycle_time_s)
    solution = solve(p, solver, K=K, **size_options(solver, K))
    ev = solution.evaluate()
    ok = solution.success and ev.feasible
    return dict(cycle_time_s=cycle_time_s, solver=solver, status=solution.status.value, feasible=ok,
                worst_life_kh=ev.worst_life_kh if ok else float("nan"), solve_s=solution.solve_s)
