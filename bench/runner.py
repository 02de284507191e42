"""The benchmark runner: problems x solvers x sizes x repeats, one run at a time.

Per run (benchopt's shape): the back-end's setup (transcription, JIT, canonicalisation) is
timed apart as setup_s; the solve is timed (wall and process CPU) as solve_s / solve_cpu_s;
then the common 1 kHz evaluator judges the retiming and fills the row. A warm-up solve on a
tiny grid per (problem, solver) runs first, untimed, so JIT compilation never lands in a row.
A back-end whose solve at some size exceeds the time budget is skipped at the larger sizes,
with the reason in the row. The result is one tidy pandas DataFrame, one row per run.
"""

from __future__ import annotations

import math
import platform
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..models.errors import PathlifeError
from ..problems import evaluate, load_problem
from ..problems.evaluate import joint_label
from ..solvers import SOLVERS, solve

def size_options(solver: str, K: int) -> dict:
    """Options that turn one grid size K into a back-end's own sizes: the DP takes
    min(K, 200) speed levels at K nodes; the others need none."""
    return {"levels": min(K, 200)} if solver == "dp" else {}


@dataclass(frozen=True)
class Sweep:
    problems: tuple[str, ...]
    solvers: tuple[str, ...]
    sizes: dict[str, tuple[int, ...]]       # per solver
    repeats: int = 3
    budget_s: float = 60.0
    options: dict[str, dict] = field(default_factory=dict)  # per solver, extra options


QUICK = Sweep(problems=("m16ib-xz",), solvers=("convex", "dp", "sqp-sparse", "sqp-dense", "slsqp", "ipopt"),
              sizes={"convex": (10, 20, 50, 100), "dp": (20, 50, 100), "sqp-sparse": (10, 20, 50), "sqp-dense": (10, 20),
                     "slsqp": (10, 20), "ipopt": (10, 20, 50)}, repeats=1, budget_s=30.0)
DEFAULT = Sweep(problems=("m16ib-xz", "planar2-swing"),
                solvers=("convex", "dp", "sqp-sparse", "sqp-dense", "slsqp", "ipopt"),
                sizes={"convex": (10, 20, 30, 50, 100, 200, 500, 1000), "dp": (10, 20, 30, 50, 100, 200, 500),
                       "sqp-sparse": (10, 20, 30, 50, 100, 200, 500, 1000), "sqp-dense": (10, 20, 30, 50, 100, 200),
                       "slsqp": (10, 20, 30),
                       "ipopt": (10, 20, 30, 50, 100, 200, 500, 1000)},
                repeats=3, budget_s=60.0)


def machine() -> dict:
    import os
    return {"python": platform.python_version(), "machine": platform.machine(), "processor": platform.processor(),
            "cores": os.cpu_count(), "system": platform.platform()}


def run_one(problem_name: str, solver: str, K: int, repeat: int, options: dict | None = None) -> dict:
    """One solve, judged by the evaluator, as one tidy row."""
    problem = load_problem(problem_name)
    opts = {**size_options(solver, K), **(options or {})}
    original = evaluate(problem, problem.original_retiming())
    solution = solve(problem, solver, K=K, **opts)
    ev = evaluate(problem, solution.retiming)
    row = {"problem": problem_name, "solver": solver, "K": K, "repeat": repeat, "status": solution.status.value,
           "success": solution.success, "feasible": ev.feasible and solution.success}
    for j in problem.life_joints:
        row[f"life_{joint_label(j)}_kh"] = ev.life_kh[joint_label(j)]
    row.update({
        "worst_life_kh": ev.worst_life_kh, "worst_joint": ev.worst_joint,
        "gain": ev.worst_life_kh / original.worst_life_kh - 1.0 if solution.success else float("nan"),
        "max_torque_ratio": max(ev.max_torque_ratio), "max_speed_ratio": max(ev.max_speed_ratio),
        "cycle_time_s": problem.cycle_time_s, "motion_time_s": ev.motion_time_s,
        "setup_s": solution.setup_s, "solve_s": solution.solve_s, "solve_cpu_s": solution.solve_cpu_s,
        "nit": solution.nit, "options": repr(opts), "message": solution.message})
    return row


def run_sweep(sweep: Sweep, progress=None) -> pd.DataFrame:
    """All runs of `sweep`, in order, one at a time; `progress(done, total, label)` if given."""
    plan = [(p, s, K) for p in sweep.problems for s in sweep.solvers for K in sweep.sizes.get(s, ())]
    for name in sweep.solvers:
        if name not in SOLVERS:
            raise PathlifeError(f"unknown solver {name!r}; the registry has: {', '.join(SOLVERS)}")
    total = len(plan) * sweep.repeats
    rows, done, over_budget = [], 0, {}
    for problem_name, solver, K in plan:
        key = (problem_name, solver)
        if key not in over_budget:
            over_budget[key] = None
            run_one(problem_name, solver, 10, -1, sweep.options.get(solver))  # warm-up, not recorded
        for repeat in range(sweep.repeats):
            label = f"{problem_name} {solver} K={K} #{repeat + 1}"
            if over_budget[key] is not None:
                rows.append({"problem": problem_name, "solver": solver, "K": K, "repeat": repeat, "status": "skipped",
                             "success": False, "feasible": False, "message": over_budget[key]})
            else:
                row = run_one(problem_name, solver, K, repeat, sweep.options.get(solver))
                rows.append(row)
                if row["solve_s"] > sweep.budget_s:
                    over_budget[key] = (f"skipped: K = {K} took {row['solve_s']:.1f} s, over the "
                                        f"{sweep.budget_s:.0f} s budget")
            done += 1
            if progress:
                progress(done, total, label)
    return pd.DataFrame(rows)


def loglog_slope(frame: pd.DataFrame) -> float:
    """Least-squares slope of log(solve_s) against log(K) (median over repeats) over the sizes
    that succeeded, or nan with fewer than 3 of them."""
    ok = frame[frame["success"].astype(bool)]
    if ok["K"].nunique() < 3:
        return math.nan
    med = ok.groupby("K")["solve_s"].median()
    return float(np.polyfit(np.log(med.index.to_numpy(float)), np.log(med.to_numpy(float)), 1)[0])
