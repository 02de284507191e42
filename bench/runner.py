"""The benchmark runner: problems x solvers x sizes x repeats, one run at a time.

Per run (benchopt's shape): the back-end's setup (transcription, JIT, canonicalisation) is
timed apart as setup_s; the solve is timed (wall and process CPU) as solve_s / solve_cpu_s;
then the common 1 kHz evaluator judges the retiming and fills the row, its own time measured
here as verify_s. A warm-up solve on a tiny grid per (problem, solver) runs first, untimed, so
JIT compilation never lands in a row. A back-end whose solve at some size exceeds the time
budget is skipped at the larger sizes, and a case whose data is not here (bench/cases.py) at
every size, with the reason in the row. The result is one tidy pandas DataFrame, one row per
run; `measure` adds what the reports show beyond it (the originals' verdicts, the best
solution of each case for the figures, the Pareto sweep, the knot-only comparison, the
peer's configuration), so the reports only render.
"""

from __future__ import annotations

import math
import platform
import time
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING

import numba
import numpy as np
import pandas as pd

from ..models.errors import PathlifeError
from ..problems.evaluate import Evaluation, evaluate
from ..runs.execute import Execution, worker_identity
from ..runs.row import result_row
from ..solvers import SOLVERS, Solution, solve
from .cases import bench_problem, known, unavailable

if TYPE_CHECKING:
    from .smoothness import SmoothnessRun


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
    #: Per problem, the largest K it runs at: the real arms show how each back-end fares on a
    #: robot it was not built for at the sizes users solve; the M-16iB and planar cases carry
    #: the scaling in K (keeps a full bench within a CI job's time).
    max_K: dict[str, int] = field(default_factory=dict)

    def sizes_for(self, problem: str, solver: str) -> tuple[int, ...]:
        cap = self.max_K.get(problem)
        return tuple(K for K in self.sizes.get(solver, ()) if cap is None or K <= cap)


#: The outside peer every back-end's speed is measured against.
PEER = "ipopt"

QUICK = Sweep(problems=("m16ib-xz",), solvers=("convex", "dp", "sqp-sparse", "sqp-dense", "slsqp", "ipopt"),
              sizes={"convex": (10, 20, 50, 100), "dp": (20, 50, 100), "sqp-sparse": (10, 20, 50),
                     "sqp-dense": (10, 20),
                     "slsqp": (10, 20), "ipopt": (10, 20, 50)}, repeats=1, budget_s=30.0)
DEFAULT = Sweep(problems=("m16ib-xz", "planar2-swing", "ur10-rest-to-rest", "panda-rest-to-rest"),
                solvers=("convex", "dp", "sqp-sparse", "sqp-dense", "slsqp", "ipopt"),
                sizes={"convex": (10, 20, 30, 50, 100, 200, 500, 1000), "dp": (10, 20, 30, 50, 100, 200, 500),
                       "sqp-sparse": (10, 20, 30, 50, 100, 200, 500, 1000), "sqp-dense": (10, 20, 30, 50, 100, 200),
                       "slsqp": (10, 20, 30, 50, 100),
                       "ipopt": (10, 20, 30, 50, 100, 200, 500, 1000)},
                repeats=3, budget_s=60.0, max_K={"ur10-rest-to-rest": 100, "panda-rest-to-rest": 100})


def machine() -> dict:
    import os
    return {"python": platform.python_version(), "machine": platform.machine(), "processor": platform.processor(),
            "cores": os.cpu_count(), "system": platform.platform()}


def run_one(problem_name: str, solver: str, K: int, repeat: int, options: dict | None = None) -> dict:
    """One solve, judged by the evaluator, as one tidy row; verify_s is the evaluator's time on
    the solution's retiming, measured here (solve() judged it untimed). floor_s is the
    back-end's floor where it has one (Solution.floor_solve; convex: Clarabel alone on the final
    conic data), timed here right after the solve, NaN elsewhere: solve_s / floor_s is how far
    the back-end is from its inner solver alone."""
    problem = bench_problem(problem_name)
    opts = {**size_options(solver, K), **(options or {})}
    solution = solve(problem, solver, K=K, **opts)
    floor_s = solution.floor_solve.time_alone_s() if solution.floor_solve is not None else math.nan
    start = time.perf_counter()
    evaluate(problem, solution.retiming)
    verify_s = time.perf_counter() - start
    return {**result_row(problem, solution, opts, {"repeat": repeat}), "verify_s": verify_s,
            "floor_s": floor_s}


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
    missing = unavailable(chain.problem)
    skip_reason = f"skipped: {missing}" if missing else None
    if skip_reason is None:
        run_one(chain.problem, chain.solver, 10, -1, chain.options)  # warm-up (JIT, imports), not recorded
    rows = []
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
    check_sweep(sweep)
    chains = [Chain(p, s, sweep.sizes_for(p, s), sweep.repeats, sweep.budget_s, sweep.options.get(s))
              for p in sweep.problems for s in sweep.solvers if sweep.sizes_for(p, s)]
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


def check_sweep(sweep: Sweep) -> None:
    """PathlifeError for an unknown solver or case, before any run (not after an hour)."""
    for name in sweep.solvers:
        if name not in SOLVERS:
            raise PathlifeError(f"unknown solver {name!r}; the registry has: {', '.join(SOLVERS)}")
    for name in sweep.problems:
        if not known(name):
            bench_problem(name)      # raises, naming the cases there are


@dataclass
class Measurements:
    """What `pathlife bench` measured, for the reports to render: the runs, and per case that
    could run, the original timing's verdict, the best back-end's solution at table2_K (for the
    figures), the Pareto rows, the knot-only rows; why the others could not (bench/cases.py);
    the peer's configuration."""

    runs: pd.DataFrame
    table2_K: int
    originals: dict[str, Evaluation]
    best: dict[str, Solution]
    pareto: dict[str, list[dict]]
    knot_only: dict[str, list[dict]]
    not_measured: dict[str, str]
    peer_configuration: str
    smoothness: SmoothnessRun | None = None   # the price of smoothness (bench/smoothness.py)


#: Table II's grid size when the sweep ran it (else the largest size run).
TABLE2_K = 100


def measure(sweep: Sweep, progress=None, execution: Execution | None = None, pareto_points: int = 16,
            knot_only_sizes: tuple[int, ...] = (10, 20, 50, 100)) -> Measurements:
    """The sweep's runs (run_sweep), then per available case its original's verdict, the best
    back-end's solution at table2_K, the life against cycle time (pareto_points >= 2: with the
    convex reference if swept, else the best), and with sqp-sparse swept the knot-only rows."""
    from .pareto import pareto_rows
    from .smoothness import run_smoothness
    frame = run_sweep(sweep, progress, execution)
    sizes = sorted(frame.K.unique())
    K2 = TABLE2_K if TABLE2_K in sizes else int(max(sizes))
    done = Measurements(frame, K2, {}, {}, {}, {}, {}, peer_configuration(sweep))
    for name in sweep.problems:
        if unavailable(name):
            done.not_measured[name] = unavailable(name)
            continue
        problem = bench_problem(name)
        done.originals[name] = evaluate(problem, problem.original_retiming())
        best = best_solver(frame, name, K2)
        if best is not None:
            done.best[name] = solve(problem, best, K=K2, **size_options(best, K2))
            if pareto_points >= 2:
                done.pareto[name] = pareto_rows(problem, "convex" if "convex" in sweep.solvers else best, K2,
                                                pareto_points)
        if "sqp-sparse" in sweep.solvers:
            done.knot_only[name] = [knot_only_row(problem, K) for K in knot_only_sizes]
    done.smoothness = run_smoothness(sweep.problems, sweep.solvers, K=K2)
    return done


def best_solver(frame: pd.DataFrame, problem_name: str, K: int) -> str | None:
    """The back-end with the longest evaluated worst life at K (feasible runs only)."""
    ok = frame[(frame.problem == problem_name) & (frame.K == K) & frame["feasible"].astype(bool)]
    if ok.empty:
        return None
    return str(ok.groupby("solver")["worst_life_kh"].median().idxmax())


def peer_configuration(sweep: Sweep) -> str:
    """How the peer was set up for these runs: its class's own account where it gives one
    (`configuration(options)`), else its default options."""
    if PEER not in sweep.solvers or not SOLVERS.availability(PEER)[0]:
        return ""
    cls, options = SOLVERS[PEER], sweep.options.get(PEER) or {}
    describe = getattr(cls, "configuration", None)
    if describe is not None:
        return describe(options)
    return f"{cls.description}; options " + ", ".join(f"{k}={v!r}" for k, v in
                                                      {**cls.default_options, **options}.items())


def knot_only_row(problem, K: int) -> dict:
    """The paper's formulation (limits and cost at the knots only, sqp-sparse interior = 0)
    against what the 1 kHz evaluator measures on the same trajectory, and the verified
    default (interior points) at the same K."""
    knot = solve(problem, "sqp-sparse", K=K, interior=0, refine_rounds=0)
    claimed = problem.cycle_time_s / float(np.max(knot.extras["grid_damage"])) / 1000.0
    trajectory = knot.retiming if knot.success else knot.last_retiming
    # a knot-only solve that failed before any iterate has nothing to measure: NaN, not the original's
    measured = evaluate(problem, trajectory) if trajectory is not None else None
    verified = solve(problem, "sqp-sparse", K=K)
    checked = evaluate(problem, verified.retiming)
    return {"K": K, "claimed_kh": claimed, "measured_kh": measured.worst_life_kh if measured else math.nan,
            "measured_torque_ratio": max(measured.max_torque_ratio) if measured else math.nan,
            "verified_status": verified.status.value,
            "verified_success": verified.success, "verified_kh": checked.worst_life_kh,
            "verified_torque_ratio": max(checked.max_torque_ratio)}


def loglog_slope(frame: pd.DataFrame) -> float:
    """Least-squares slope of log(solve_s) against log(K) (median over repeats) over the sizes
    that succeeded, or nan with fewer than 3 of them."""
    ok = frame[frame["success"].astype(bool)]
    if ok["K"].nunique() < 3:
        return math.nan
    med = ok.groupby("K")["solve_s"].median()
    return float(np.polyfit(np.log(med.index.to_numpy(float)), np.log(med.to_numpy(float)), 1)[0])
