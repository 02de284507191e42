"""Running a batch: each job in a worker (batch/execute.py), outputs written atomically, a
result marker written last; a re-run skips the jobs whose marker carries their current key.

A job's folder after it finished: trajectory_1khz.csv, solution.json, [figures,] and
result.json = {key, row, run_id, started, finished}. While it runs: .running (host, pid).
A job that raised (bad input, a crash in a back-end) has no result.json and is run again next
time; so is one whose worker died. A solver that did not converge is a finished job (its
status is in the row): running it again would give the same answer.
"""

from __future__ import annotations

import json
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..bench.outputs import write_json
from ..models.errors import PathlifeError
from ..bench.execute import Execution, worker_identity
from .jobs import Job

RESULT_FILE = "result.json"
RUNNING_FILE = ".running"

#: One job at a time per worker process, even on a Dask worker with several threads.
_ONE_AT_A_TIME = threading.Lock()


def execute_job(job: Job) -> dict:
    """Build, solve, judge and write one job in this process; return its row. Raises on bad
    input (the parent records the message)."""
    from ..bench.outputs import write_solution_outputs
    from ..bench.runner import result_row
    from ..problems.source import problem_from_source
    from ..solvers import below_minimum_cycle_time, solve
    with _ONE_AT_A_TIME:
        out = Path(job.out)
        out.mkdir(parents=True, exist_ok=True)
        started = time.time()
        identity = worker_identity()
        write_json(out / RUNNING_FILE, {**identity, "started": started})
        try:
            problem = problem_from_source(problem=job.problem, motion=job.motion, waypoints=job.waypoints,
                                          robot=job.robot, cycle_time_s=job.cycle_time_s, objective=job.objective)
            too_fast = below_minimum_cycle_time(problem)
            if too_fast:                 # bad input, as for `pathlife solve`
                raise PathlifeError(too_fast)
            solution = solve(problem, job.solver, K=job.K, **job.options)
            write_solution_outputs(out, problem, solution, solution.evaluate_original(), solution.evaluate(),
                                   with_figures=job.figures)
            row = {**result_row(problem, solution, job.options, {"job": job.name}), **identity,
                   "job_wall_s": time.time() - started}
            write_json(out / RESULT_FILE, {"key": job.key, "run_id": uuid.uuid4().hex, "started": started,
                                           "finished": time.time(), "row": _jsonable(row)})
            return row
        finally:
            (out / RUNNING_FILE).unlink(missing_ok=True)


def _jsonable(row: dict) -> dict:
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}


def finished_row(job: Job) -> dict | None:
    """The row of a finished job whose inputs have not changed since, else None."""
    marker = Path(job.out) / RESULT_FILE
    if not marker.is_file():
        return None
    try:
        result = json.loads(marker.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return result["row"] if result.get("key") == job.key else None


@dataclass
class BatchResult:
    """The table (one row per finished job, in the jobs file's order) and what did not finish."""

    table: pd.DataFrame
    ran: int
    skipped: int
    failures: list[tuple[str, str]] = field(default_factory=list)   # (job name, message)
    wall_s: float = 0.0

    @property
    def complete(self) -> bool:
        return not self.failures


def run_batch(jobs: list[Job], execution: Execution, progress: Callable[[dict], None] | None = None) -> BatchResult:
    """Run every job that has not finished with its current key; progress({done, failed,
    remaining, elapsed_s, eta_s, job}) after each."""
    start = time.perf_counter()
    rows: dict[int, dict] = {}
    todo = []
    for index, job in enumerate(jobs):
        row = finished_row(job)
        if row is None:
            todo.append(index)
        else:
            rows[index] = row
    skipped, failures, done = len(rows), [], 0
    for position, outcome in execution.map_unordered(execute_job, [jobs[i] for i in todo]):
        index = todo[position]
        if isinstance(outcome, BaseException):
            failures.append((jobs[index].name, _failure_message(outcome)))
        else:
            rows[index] = outcome
            done += 1
        if progress:
            elapsed = time.perf_counter() - start
            finished = done + len(failures)
            remaining = len(todo) - finished
            progress({"done": done, "failed": len(failures), "remaining": remaining, "elapsed_s": elapsed,
                      "eta_s": elapsed / finished * remaining, "job": jobs[index].name})
    order = {job.name: i for i, job in enumerate(jobs)}
    failures.sort(key=lambda item: order[item[0]])
    table = pd.DataFrame([rows[i] for i in sorted(rows)])
    return BatchResult(table, ran=done, skipped=skipped, failures=failures, wall_s=time.perf_counter() - start)


def _failure_message(exc: BaseException) -> str:
    if isinstance(exc, PathlifeError):
        return str(exc)
    name = type(exc).__name__
    if name in ("BrokenProcessPool", "KilledWorker"):
        return f"a worker process died while this job was queued or running ({name}); run the batch again to finish it"
    return f"{name}: {exc}"
