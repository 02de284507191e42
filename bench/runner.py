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
from functools import partial

import numba
import numpy as np
import pandas as pd

from ..models.errors import PathlifeError
from ..problems import load_problem
from ..runs.execute import Execution, worker_identity
from ..runs.row import result_row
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
              sizes={"convex": (10, 20, 50, 100), "dp": (20, 50, 100), "sqp-sparse": (10, 20, 50),
                     "sqp-dense": (10, 20),
                     "slsqp": (10, 20), "ipopt": (10, 20, 50)}, repeats=1, budget_s=30.0)
DEFAULT = Sweep(problems=("m16ib-xz", "planar2-swing"),
                solvers=("convex", "dp", "sqp-sparse", "sqp-dense", "slsqp", "ipopt"),
                sizes={"convex": (10, 20, 30, 50, 100, 200, 500, 1000), "dp": (10, 20, 30, 50, 100, 200, 500),
                       "sqp-sparse": (10, 20, 30, 50, 100, 200, 500, 1000), "sqp-dense": (10, 20, 30, 50, 100, 200),
                       "slsqp": (10, 20, 30, 50, 100),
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
    solution = solve(problem, solver, K=K, **opts)
    return result_row(problem, solution, opts, {"repeat": repeat})


@dataclass(frozen=True)
class Chain:
    """The runs of one (problem, solver): its sizes in increasing order, each `repeats` times,
    after an untimed warm-up; sizes after one whose solve took more than budget_s are skipped."""

    problem: str
    solver: str
    sizes: tuple[int, ...]
    repeats: int
    budget_s: float
    options: dict | None = None


def run_chain(chain: Chain, progress=None, where: dict | None = None) -> list[dict]:
    """The rows of `chain`, one run at a time in this process; `where` (host, pid, workers) is
    added to every row; progress(label) after each run."""
    where = {**(where if where is not None else {**worker_identity(), "parallel_workers": 1}),
             "numba_threads": numba.get_num_threads()}
    run_one(chain.problem, chain.solver, 10, -1, chain.options)  # warm-up (JIT, imports), not recorded
    rows, skip_reason = [], None
    for K in sorted(chain.sizes):
        for repeat in range(chain.repeats):
            if skip_reason is not None:
                row = {"problem": chain.problem, "solver": chain.solver, "K": K, "repeat": repeat, "status": "skipped",
                       "success": False, "feasible": False, "message": skip_reason}
            else:
                row = run_one(chain.problem, chain.solver, K, repeat, chain.options)
                if row["solve_s"] > chain.budget_s:
                    skip_reason = (f"skipped: K = {K} took {row['solve_s']:.1f} s, over the "
                                   f"{chain.budget_s:.0f} s budget")
            rows.append({**row, **where})
            if progress:
                progress(f"{chain.problem} {chain.solver} K={K} #{repeat + 1}")
    return rows


def _run_chain_on_worker(chain: Chain, n_workers: int) -> list[dict]:
    return run_chain(chain, where={**worker_identity(), "parallel_workers": n_workers})


def run_sweep(sweep: Sweep, progress=None, execution: Execution | None = None) -> pd.DataFrame:
    """All runs of `sweep` as one tidy frame. Without `execution` one at a time here, with
    progress(done, total, label) after each run; with it, one (problem, solver) chain per worker
    process at a time (never two timed runs in one process), progress after each chain. Every
    row records its host, pid and the number of parallel workers."""
    for name in sweep.solvers:
        if name not in SOLVERS:
            raise PathlifeError(f"unknown solver {name!r}; the registry has: {', '.join(SOLVERS)}")
    chains = [Chain(p, s, tuple(sweep.sizes.get(s, ())), sweep.repeats, sweep.budget_s, sweep.options.get(s))
              for p in sweep.problems for s in sweep.solvers if sweep.sizes.get(s)]
    total = sum(len(c.sizes) for c in chains) * sweep.repeats
    done = 0
    if execution is None:
        def step(label):
            nonlocal done
            done += 1
            if progress:
                progress(done, total, label)
        return pd.DataFrame([row for chain in chains for row in run_chain(chain, step)])
    by_chain: dict[int, list[dict]] = {}
    for index, outcome in execution.map_unordered(partial(_run_chain_on_worker, n_workers=execution.n_workers), chains):
        if isinstance(outcome, BaseException):
            raise PathlifeError(f"bench chain {chains[index].problem} / {chains[index].solver} failed: {outcome}")
        by_chain[index] = outcome
        done += len(outcome)
        if progress:
            progress(done, total, f"{chains[index].problem} {chains[index].solver} (all sizes)")
    return pd.DataFrame([row for index in sorted(by_chain) for row in by_chain[index]])


def loglog_slope(frame: pd.DataFrame) -> float:
    """Least-squares slope of log(solve_s) against log(K) (median over repeats) over the sizes
    that succeeded, or nan with fewer than 3 of them."""
    ok = frame[frame["success"].astype(bool)]
    if ok["K"].nunique() < 3:
        return math.nan
    med = ok.groupby("K")["solve_s"].median()
    return float(np.polyfit(np.log(med.index.to_numpy(float)), np.log(med.to_numpy(float)), 1)[0])
