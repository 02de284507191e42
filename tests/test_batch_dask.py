"""`pathlife batch --scheduler` on a real local Dask cluster (a scheduler and two workers
started by the test as processes, on 127.0.0.1 only, always killed afterwards): a worker killed
mid-batch loses no job; all workers killed ends the batch with the timeout message; a server
that is not a Dask scheduler is a clear error within seconds; a batch already finished needs
no worker; results a worker wrote where the client cannot see them are reported."""

import http.server
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from test_batch import write_jobs

from pathlife.batch.jobs import load_jobs
from pathlife.batch.run import RESULT_FILE, RUNNING_FILE, TABLE_FILE, run_batch
from pathlife.cli.entry import main
from pathlife.runs.execute import Execution

pytest.importorskip("distributed")
pytestmark = pytest.mark.slow

DASK = str(Path(sys.executable).with_name("dask"))
WORKER_TIMEOUT_S = 5


@pytest.fixture
def cluster(tmp_path):
    """(scheduler address, {pid: worker process}, every process started); all of them, the
    batches a test adds included, are killed after."""
    scheduler_file = tmp_path / "scheduler.json"
    processes = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                   "--scheduler-file", str(scheduler_file)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        workers = {}
        for _ in range(2):
            worker = subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1",
                                       "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            processes.append(worker)
            workers[worker.pid] = worker
        yield address, workers, processes
    finally:
        for process in processes:
            if process.poll() is None:
                process.kill()
            process.wait(timeout=30)


def _start_batch(jobs_file, out, cluster):
    address, _, processes = cluster
    command = [sys.executable, "-m", "pathlife.cli", "batch", str(jobs_file), "--out", str(out),
               "--scheduler", address, "--worker-timeout", str(WORKER_TIMEOUT_S)]
    processes.append(subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    return processes[-1]


def _running_pid(out: Path, after_a_result: bool = True):
    """The pid of a worker caught running a job (after one job has finished), else None."""
    if after_a_result and not any(out.glob(f"*/{RESULT_FILE}")):
        return None
    for marker in out.glob(f"*/{RUNNING_FILE}"):
        try:
            return json.loads(marker.read_text())["pid"]
        except (OSError, ValueError, KeyError):
            continue
    return None


def _wait(condition, timeout_s, batch):
    deadline = time.monotonic() + timeout_s
    while (value := condition()) is None:
        if time.monotonic() > deadline or batch.poll() is not None:
            batch.kill()
            pytest.fail(f"the batch never reached the state the test waits for: {batch.communicate()}")
        time.sleep(0.05)
    return value


def test_a_worker_killed_mid_batch_loses_no_job(tmp_path, cluster):
    _, workers, _ = cluster
    jobs_file = write_jobs(tmp_path, n_good=8)
    out = tmp_path / "out"
    batch = _start_batch(jobs_file, out, cluster)
    victim = _wait(lambda: _running_pid(out), 300, batch)
    workers[victim].send_signal(signal.SIGKILL)
    stdout, stderr = batch.communicate(timeout=600)
    assert batch.returncode == 1, stderr                 # 1: the broken job
    table = pd.read_csv(out / TABLE_FILE).set_index("job")
    assert (table.drop(index="broken")["status"] == "optimal").all() and table.loc["broken", "status"] == "failed"
    assert all((Path(job.out) / RESULT_FILE).exists() for job in load_jobs(jobs_file, out)[:8])


def test_all_workers_killed_ends_with_the_timeout_message(tmp_path, cluster):
    _, workers, _ = cluster
    jobs_file = write_jobs(tmp_path, n_good=8)
    out = tmp_path / "out"
    batch = _start_batch(jobs_file, out, cluster)
    _wait(lambda: _running_pid(out), 300, batch)
    for worker in workers.values():
        worker.send_signal(signal.SIGKILL)
    killed = time.monotonic()
    stdout, stderr = batch.communicate(timeout=WORKER_TIMEOUT_S + 60)
    assert time.monotonic() - killed < WORKER_TIMEOUT_S + 30
    assert batch.returncode == 1
    assert f"has had no worker for {WORKER_TIMEOUT_S} s" in stdout and "run the batch again to finish it" in stdout
    table = pd.read_csv(out / TABLE_FILE)
    pending = table.loc[table["message"].str.contains("no worker", na=False), "job"]
    assert len(pending) > 0 and all(f"FAILED {name}:" in stdout for name in pending)


def test_a_server_that_is_not_a_scheduler_is_refused_within_seconds(tmp_path, capsys):
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'a'\nproblem = 'planar2-swing'\n")
    try:
        start = time.monotonic()
        code = main(["batch", str(jobs), "--out", str(tmp_path / "out"), "--scheduler",
                     f"tcp://127.0.0.1:{server.server_address[1]}"])
        assert time.monotonic() - start < 15
    finally:
        server.shutdown()
    assert code == 2 and "no Dask scheduler answered there" in capsys.readouterr().err


def test_a_finished_batch_needs_no_worker(tmp_path, capsys):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'a'\nproblem = 'planar2-swing'\nK = 10\n")
    out = tmp_path / "out"
    assert main(["batch", str(jobs), "--out", str(out), "--workers", "1"]) == 0
    # nothing listens on port 9: a batch with nothing to run does not connect
    assert main(["batch", str(jobs), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]) == 0
    assert "1 already finished (skipped)" in capsys.readouterr().out


class _ElsewhereExecution(Execution):
    """Local workers whose results land where this process cannot see them (a cluster without
    a shared file system): each result marker is moved away as the job is reported."""

    def map_unordered(self, fn, items, stop=None):
        for index, outcome in super().map_unordered(fn, items, stop):
            marker = Path(items[index].out) / RESULT_FILE
            if marker.exists():
                marker.rename(marker.with_name("elsewhere.json"))
            yield index, outcome


def test_results_the_client_cannot_see_are_reported(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'a'\nproblem = 'planar2-swing'\nK = 10\n")
    result = run_batch(load_jobs(jobs, tmp_path / "out"), _ElsewhereExecution(workers=1))
    assert result.ran == 1 and result.invisible == ["a"]


def test_the_cli_warns_about_invisible_results(tmp_path, capsys, monkeypatch):
    import pathlife.runs.execute as execute
    monkeypatch.setattr(execute, "Execution", _ElsewhereExecution)  # the batch command imports it when run
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'a'\nproblem = 'planar2-swing'\nK = 10\n")
    assert main(["batch", str(jobs), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    assert "not visible" in capsys.readouterr().out and os.path.exists(tmp_path / "out" / "a" / "elsewhere.json")
