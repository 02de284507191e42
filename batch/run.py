"""Running a batch: each job in a worker (bench/execute.py), outputs written atomically, a
result marker written last; a re-run skips the jobs whose marker carries their current key.

A job's folder after it finished: trajectory_1khz.csv, solution.json, [figures,] and
result.json = {key, row, run_id, started, finished}. While it runs: .running (host, pid).
A job starts by removing what an earlier run of it left (its outputs are stale once its key
changed), so a folder never mixes two runs' files. A job that raised (bad input, a crash in a
back-end) or whose worker died leaves no files and no empty folder, has a row saying so in
the table, and runs again next time. A solver that did not converge is a finished job (its
status is in the row): running it again would give the same answer.

The batch folder holds batch_results.csv (one row per job, in the jobs file's order,
rewritten atomically after every job) and, while a batch runs, .batch.lock (its host and
pid): a second batch on the folder is refused; a lock left by a process that died is taken
over. SIGINT or SIGTERM stops the batch in order (bench/execute.py's Stop): the table says
which jobs finished, a re-run resumes.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..bench.execute import Execution, Stop, worker_identity
from ..bench.outputs import partial_files, write_frame, write_json
from ..models.errors import PathlifeError
from .jobs import Job

RESULT_FILE = "result.json"
RUNNING_FILE = ".running"
TABLE_FILE = "batch_results.csv"
LOCK_FILE = ".batch.lock"
#: Every file a job writes in its folder (write_solution_outputs' names, the markers).
JOB_FILES = ("trajectory_1khz.csv", "solution.json", "joints.png", "torques.png", "costs.png", RESULT_FILE,
             RUNNING_FILE)
#: The table's first columns; a job that did not finish has only these.
FIRST_COLUMNS = ["job", "status", "message"]
FAILED, NOT_RUN = "failed", "not run"

#: One job at a time per worker process, even on a Dask worker with several threads.
_ONE_AT_A_TIME = threading.Lock()


class BatchLocked(PathlifeError):
    """Another batch is running on the same output folder."""


def execute_job(job: Job) -> dict:
    """Build, solve, judge and write one job in this process; return its row. Raises on bad
    input (the parent records the message); what the job had written is removed then."""
    from ..bench.outputs import write_solution_outputs
    from ..bench.runner import result_row
    from ..problems.motion import WAYPOINT_BLEND_M
    from ..problems.source import problem_from_source
    from ..solvers import below_minimum_cycle_time, solve
    with _ONE_AT_A_TIME:
        out = Path(job.out)
        discard_outputs(out)
        out.mkdir(parents=True, exist_ok=True)
        started = time.time()
        identity = worker_identity()
        write_json(out / RUNNING_FILE, {**identity, "started": started})
        try:
            problem = problem_from_source(problem=job.problem, motion=job.motion, waypoints=job.waypoints,
                                          robot=job.robot, q_start=job.q_start,
                                          blend_m=WAYPOINT_BLEND_M if job.blend_m is None else job.blend_m,
                                          cycle_time_s=job.cycle_time_s, objective=job.objective,
                                          jerk_limit=job.jerk_limit, torque_rate_limit=job.torque_rate_limit)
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
        except BaseException:
            discard_outputs(out)
            raise
        finally:
            (out / RUNNING_FILE).unlink(missing_ok=True)
            _remove_if_empty(out)


def discard_outputs(folder: Path) -> None:
    """Remove what a job writes (JOB_FILES and temporary files) from its folder; nothing else
    (a user's own files there stay)."""
    folder = Path(folder)
    if not folder.is_dir():
        return
    for path in [folder / name for name in JOB_FILES] + partial_files(folder):
        path.unlink(missing_ok=True)


def _clean_up_after(job: Job) -> None:
    """What a job that did not finish left: its outputs, its running marker, its empty folder."""
    out = Path(job.out)
    discard_outputs(out)
    _remove_if_empty(out)


def _remove_if_empty(folder: Path) -> None:
    try:
        folder.rmdir()           # only succeeds when empty
    except OSError:
        pass


def _jsonable(row: dict) -> dict:
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}


def finished_row(job: Job) -> dict | None:
    """The row of a finished job whose key has not changed since, else None."""
    marker = Path(job.out) / RESULT_FILE
    if not marker.is_file():
        return None
    try:
        result = json.loads(marker.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return result.get("row") if isinstance(result, dict) and result.get("key") == job.key else None


@dataclass
class BatchResult:
    """The table (one row per job, in the jobs file's order; a job that did not finish has
    status "failed" or "not run" and a message) and what did not finish."""

    table: pd.DataFrame
    ran: int
    skipped: int
    failures: list[tuple[str, str]] = field(default_factory=list)   # (job name, message)
    not_run: list[str] = field(default_factory=list)                # stopped before they ran
    invisible: list[str] = field(default_factory=list)               # results a worker wrote elsewhere
    signum: int = 0                                                  # the signal that stopped it
    wall_s: float = 0.0

    @property
    def complete(self) -> bool:
        return not self.failures and not self.not_run

    @property
    def finished(self) -> pd.DataFrame:
        """The rows of the jobs that finished."""
        return self.table[~self.table["status"].isin([FAILED, NOT_RUN])].reset_index(drop=True)


@contextmanager
def batch_lock(folder: str | Path):
    """Hold LOCK_FILE in folder for the duration (host, pid, start time); BatchLocked when a
    live process holds it. A lock of this host whose process is gone is taken over; one from
    another host cannot be checked and is refused with the way to clear it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK_FILE
    mine = {**worker_identity(), "started": time.time()}
    for attempt in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except FileExistsError:
            holder = _lock_holder(lock)
            if attempt == 0 and holder is not None and holder.get("host") == mine["host"] \
                    and not _alive(holder.get("pid")):
                lock.unlink(missing_ok=True)          # stale: its process is gone
                continue
            who = (f"pid {holder.get('pid')} on {holder.get('host')}" if holder else "an unknown process")
            raise BatchLocked(f"{folder}: another batch ({who}) is running on this folder (lock {lock}); wait for "
                              f"it, use another --out, or delete the lock if that batch is gone") from None
        with os.fdopen(fd, "w") as handle:
            json.dump(mine, handle)
        break
    try:
        yield
    finally:
        if _lock_holder(lock) == mine:
            lock.unlink(missing_ok=True)


def _lock_holder(lock: Path) -> dict | None:
    try:
        holder = json.loads(lock.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return holder if isinstance(holder, dict) else None


def _alive(pid) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:        # exists, another user's
        return True
    return True


@contextmanager
def _stop_on_signals(stop: Stop):
    """SIGINT and SIGTERM request `stop` instead of raising, while the batch runs (main thread
    only: elsewhere the caller's handlers stay)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = lambda signum, frame: stop.request(signum)  # noqa: E731
    saved = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, previous in saved.items():
            signal.signal(s, previous)


def run_batch(jobs: list[Job], execution: Execution, progress: Callable[[dict], None] | None = None, *,
              table_path: str | Path | None = None, force: bool = False) -> BatchResult:
    """Run every job that has not finished with its current key (force: every job); write the
    table to table_path after each job; progress({done, failed, remaining, elapsed_s, eta_s,
    job}) after each. SIGINT/SIGTERM end it early (result.signum says which)."""
    start = time.perf_counter()
    rows: dict[int, dict] = {}
    todo = []
    for index, job in enumerate(jobs):
        row = None if force else finished_row(job)
        if row is None:
            todo.append(index)
            rows[index] = {"job": job.name, "status": NOT_RUN, "message": "not run yet"}
        else:
            rows[index] = row
    skipped, failures, invisible, done = len(jobs) - len(todo), [], [], 0

    def write_table():
        if table_path is not None:
            write_frame(Path(table_path), _table(jobs, rows))

    write_table()
    stop = Stop()
    with _stop_on_signals(stop):
        for position, outcome in execution.map_unordered(execute_job, [jobs[i] for i in todo], stop):
            index = todo[position]
            job = jobs[index]
            if isinstance(outcome, BaseException):
                message = _failure_message(outcome)
                failures.append((job.name, message))
                rows[index] = {"job": job.name, "status": FAILED, "message": message}
                _clean_up_after(job)                     # a worker that died could not
            else:
                rows[index] = outcome
                done += 1
                if finished_row(job) is None:
                    invisible.append(job.name)
            write_table()
            if progress:
                elapsed = time.perf_counter() - start
                finished = done + len(failures)
                remaining = len(todo) - finished
                progress({"done": done, "failed": len(failures), "remaining": remaining, "elapsed_s": elapsed,
                          "eta_s": elapsed / finished * remaining, "job": job.name})
    not_run = [jobs[i].name for i in todo if rows[i]["status"] == NOT_RUN]
    if not_run:
        for i in todo:
            if rows[i]["status"] == NOT_RUN:
                rows[i]["message"] = "stopped before it finished; a re-run runs it"
                if not execution.scheduler:              # its local worker is gone (a Dask task may run on)
                    _clean_up_after(jobs[i])
        write_table()
    order = {job.name: i for i, job in enumerate(jobs)}
    failures.sort(key=lambda item: order[item[0]])
    return BatchResult(_table(jobs, rows), ran=done, skipped=skipped, failures=failures, not_run=not_run,
                       invisible=invisible, signum=stop.signum, wall_s=time.perf_counter() - start)


def _table(jobs: list[Job], rows: dict[int, dict]) -> pd.DataFrame:
    """One row per job in the jobs file's order, FIRST_COLUMNS first (a header even with no rows)."""
    frame = pd.DataFrame([rows[i] for i in range(len(jobs))], columns=None)
    if frame.empty:
        return pd.DataFrame(columns=FIRST_COLUMNS)
    return frame[FIRST_COLUMNS + [c for c in frame.columns if c not in FIRST_COLUMNS]]


def _failure_message(exc: BaseException) -> str:
    if isinstance(exc, PathlifeError):
        return str(exc)
    name = type(exc).__name__
    if name in ("BrokenProcessPool", "KilledWorker"):
        return f"a worker process died while this job was queued or running ({name}); run the batch again to finish it"
    return f"{name}: {exc}"

