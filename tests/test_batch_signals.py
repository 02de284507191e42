"""A local batch stopped by SIGINT (Ctrl-C reaches the whole process group) or SIGTERM: it
ends within seconds with exit 128 + signal and one line, the table says what finished, no
partial file, running marker, lock or empty folder is left, and a re-run resumes. And one
batch per folder: a second one is refused while the first runs; a dead one's lock is taken
over."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from test_batch import write_jobs

from pathlife.batch.jobs import load_jobs
from pathlife.batch.run import LOCK_FILE, RESULT_FILE, TABLE_FILE, run_batch
from pathlife.cli.entry import main
from pathlife.runs.execute import GRACE_S, Execution

pytestmark = pytest.mark.slow


def _start_batch(jobs_file: Path, out: Path) -> subprocess.Popen:
    command = [sys.executable, "-m", "pathlife.cli", "batch", str(jobs_file), "--out", str(out), "--workers", "1"]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def _wait_for(condition, timeout_s: float, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline or process.poll() is not None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            pytest.fail("the batch never reached the state the test waits for")
        time.sleep(0.05)


def _leftovers(out: Path) -> list[str]:
    """Temporary files, running markers, the lock, empty folders."""
    hidden = [str(p) for p in out.rglob(".*")]
    empty = [str(p) for p in out.rglob("*") if p.is_dir() and not any(p.iterdir())]
    return hidden + empty


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_batch_writes_its_table_and_a_rerun_resumes(tmp_path, signum):
    jobs_file = write_jobs(tmp_path, n_good=8)
    out = tmp_path / "out"
    process = _start_batch(jobs_file, out)
    _wait_for(lambda: any(out.glob(f"*/{RESULT_FILE}")), 300, process)
    os.killpg(process.pid, signum)          # a terminal's Ctrl-C: the parent and its workers
    sent = time.monotonic()
    try:
        _, stderr = process.communicate(timeout=GRACE_S + 30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert time.monotonic() - sent < GRACE_S + 15
    assert process.returncode == 128 + signum
    last = stderr.strip().splitlines()[-1]
    assert last.startswith(f"pathlife: stopped by {signal.Signals(signum).name}: ") and "to resume" in last, last
    assert "Traceback" not in stderr
    jobs = load_jobs(jobs_file, out)
    finished = {job.name for job in jobs if (Path(job.out) / RESULT_FILE).exists()}
    assert f"{len(finished)} of 9 jobs finished" in last
    table = pd.read_csv(out / TABLE_FILE)
    assert table["job"].tolist() == [job.name for job in jobs]
    assert set(table.loc[~table["status"].isin(["failed", "not run"]), "job"]) == finished
    assert _leftovers(out) == []
    second = run_batch(jobs, Execution(workers=1))
    assert second.skipped == len(finished) and second.ran == 8 - len(finished)
    assert [name for name, _ in second.failures] == ["broken"]


def test_one_batch_per_folder(tmp_path, capsys):
    jobs_file = write_jobs(tmp_path, n_good=2)
    out = tmp_path / "out"
    first = _start_batch(jobs_file, out)
    try:
        _wait_for(lambda: (out / LOCK_FILE).exists(), 120, first)
        holder = json.loads((out / LOCK_FILE).read_text())
        assert holder["pid"] == first.pid
        assert main(["batch", str(jobs_file), "--out", str(out), "--workers", "1"]) == 2
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert "another batch" in err and f"pid {first.pid}" in err
        first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    assert first.returncode == 1 and not (out / LOCK_FILE).exists()   # 1: the broken job


def test_a_lock_left_by_a_dead_batch_is_taken_over(tmp_path, capsys):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'a'\nproblem = 'planar2-swing'\nK = 10\n")
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / LOCK_FILE).write_text(json.dumps({"host": socket.gethostname(), "pid": dead.pid, "started": 0.0}))
    assert main(["batch", str(jobs), "--out", str(out), "--workers", "1"]) == 0
    assert not (out / LOCK_FILE).exists()
