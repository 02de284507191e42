"""Batch re-planning (issue 8): one table whatever executes the jobs (1 or 2 local workers, a
Dask LocalCluster on loopback), idempotent re-runs, a killed worker loses no job, and a bad job
fails alone with its message."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pathlife.batch.jobs import JobError, load_jobs
from pathlife.batch.run import RESULT_FILE, RUNNING_FILE, run_batch
from pathlife.cli.entry import main
from pathlife.problems import load_problem
from pathlife.runs.execute import Execution

#: Columns that must not depend on where a job ran (times, hosts and pids may).
RESULT_COLUMNS = ["job", "problem", "solver", "K", "status", "success", "feasible", "worst_life_kh", "worst_joint",
                  "gain", "max_torque_ratio", "max_speed_ratio", "cycle_time_s", "nit"]


def write_jobs(folder: Path, n_good: int = 20) -> Path:
    """n_good small planar2 jobs (convex and DP, several K and cycle times) and one whose motion
    file has a NaN in it."""
    planar = load_problem("planar2-swing")
    t = np.linspace(0.0, planar.original_cycle_time_s, 71)
    q = planar.path.q(t / t[-1])
    bad = q.copy()
    bad[30, 1] = np.nan
    header = "t,q1,q2"
    np.savetxt(folder / "swing.csv", np.column_stack([t, q]), delimiter=",", header=header, comments="", fmt="%.10f")
    np.savetxt(folder / "broken.csv", np.column_stack([t, bad]), delimiter=",", header=header, comments="", fmt="%.10f")
    (folder / "planar2.toml").write_text(
        Path(__file__).parents[1].joinpath("models", "planar2", "planar2.toml").read_text().replace(
            'urdf = "planar2.urdf"', f'urdf = "{Path(__file__).parents[1] / "models" / "planar2" / "planar2.urdf"}"'))
    lines = ["[defaults]", 'robot = "planar2.toml"', ""]
    for i in range(n_good):
        solver = "convex" if i % 2 == 0 else "dp"
        lines += ["[[job]]", f'name = "swing{i:02d}"', 'motion = "swing.csv"', f'solver = "{solver}"',
                  f"K = {10 + 2 * (i // 2)}", f"cycle_time_s = {1.4 + 0.02 * (i % 3):.2f}", ""]
    lines += ["[[job]]", 'name = "broken"', 'motion = "broken.csv"', ""]
    path = folder / "jobs.toml"
    path.write_text("\n".join(lines))
    return path


@pytest.fixture(scope="module")
def jobs_file(tmp_path_factory):
    return write_jobs(tmp_path_factory.mktemp("batch"))


def _run(jobs_file, out, execution):
    return run_batch(load_jobs(jobs_file, out), execution)


def _results(table: pd.DataFrame) -> pd.DataFrame:
    return table[RESULT_COLUMNS].reset_index(drop=True)


def _finished(result) -> pd.DataFrame:
    return _results(result.finished)


@pytest.fixture(scope="module")
def one_worker(jobs_file, tmp_path_factory):
    return _run(jobs_file, tmp_path_factory.mktemp("one"), Execution(workers=1))


def test_a_bad_job_fails_alone_with_its_message(one_worker):
    assert [name for name, _ in one_worker.failures] == ["broken"]
    assert "NaN" in one_worker.failures[0][1]
    assert one_worker.ran == 20 and len(one_worker.finished) == 20 and len(one_worker.table) == 21
    assert one_worker.finished["success"].all() and one_worker.finished["feasible"].all()
    broken = one_worker.table.set_index("job").loc["broken"]
    assert broken["status"] == "failed" and "NaN" in broken["message"]


def test_two_local_workers_give_the_same_table(jobs_file, one_worker, tmp_path):
    two = _run(jobs_file, tmp_path, Execution(workers=2))
    pd.testing.assert_frame_equal(_finished(two), _finished(one_worker), check_exact=False, rtol=1e-9)
    assert two.finished["pid"].nunique() == 2


def test_a_dask_cluster_gives_the_same_table(jobs_file, one_worker, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        dask = _run(jobs_file, tmp_path, Execution(scheduler=cluster.scheduler_address))
    pd.testing.assert_frame_equal(_finished(dask), _finished(one_worker), check_exact=False, rtol=1e-9)
    assert [name for name, _ in dask.failures] == ["broken"]


def test_a_rerun_skips_finished_jobs_and_reruns_changed_ones(jobs_file, tmp_path):
    jobs = load_jobs(jobs_file, tmp_path)[:3]
    first = run_batch(jobs, Execution(workers=1))
    again = run_batch(jobs, Execution(workers=1))
    assert (first.ran, again.ran, again.skipped) == (3, 0, 3)
    pd.testing.assert_frame_equal(again.table, first.table)
    marker = Path(jobs[0].out) / RESULT_FILE
    result = json.loads(marker.read_text())
    result["key"] = "inputs changed since"
    marker.write_text(json.dumps(result))
    assert run_batch(jobs, Execution(workers=1)).ran == 1


def test_killing_a_worker_mid_batch_loses_no_job_and_does_none_twice(tmp_path):
    """The batch runs in a subprocess with 2 workers; one worker is killed (SIGKILL) while it
    runs a job. The batch ends with that job (and whatever was queued) reported, not finished;
    a re-run finishes exactly those, and the jobs finished before keep their first result."""
    jobs_file = write_jobs(tmp_path, n_good=12)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "pathlife.cli", "batch", str(jobs_file), "--out", str(out), "--workers", "2"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    victim, deadline = None, time.time() + 120
    while victim is None and time.time() < deadline and process.poll() is None:
        for folder in sorted(out.glob("swing*")) if out.exists() else []:
            running = folder / RUNNING_FILE
            if (folder / RESULT_FILE).exists() or not running.exists():
                continue
            try:
                victim = json.loads(running.read_text())["pid"]
            except (OSError, ValueError, KeyError):
                continue
            if any((f / RESULT_FILE).exists() for f in out.glob("swing*")):
                os.kill(victim, signal.SIGKILL)
                break
            victim = None
        time.sleep(0.05)
    stdout, _ = process.communicate(timeout=300)
    assert victim is not None, "no worker was caught running a job after another had finished"
    assert process.returncode == 1 and "a worker process died" in stdout
    jobs = load_jobs(jobs_file, out)
    finished = {job.name: json.loads((Path(job.out) / RESULT_FILE).read_text())["run_id"]
                for job in jobs if (Path(job.out) / RESULT_FILE).exists()}
    assert 0 < len(finished) < 12
    second = run_batch(jobs, Execution(workers=2))
    assert second.ran == 12 - len(finished) and second.skipped == len(finished)
    assert [name for name, _ in second.failures] == ["broken"]
    for job in jobs[:12]:
        result = json.loads((Path(job.out) / RESULT_FILE).read_text())
        if job.name in finished:
            assert result["run_id"] == finished[job.name]      # not done twice
    assert len(second.finished) == 12 and len(second.table) == 13


def test_the_cli_writes_the_table_and_reports_failures(jobs_file, tmp_path, capsys):
    jobs = tmp_path / "two.csv"
    jobs.write_text("name,problem,solver,K,cycle_time_s\nfast,planar2-swing,convex,10,\n"
                    "slowpoke,planar2-swing,convex,10,0.3\n")
    assert main(["batch", str(jobs), "--out", str(tmp_path / "out"), "--workers", "1"]) == 1
    out = capsys.readouterr().out
    assert "FAILED slowpoke: cycle time 0.3000 s is below the minimum T_min" in out
    table = pd.read_csv(tmp_path / "out" / "batch_results.csv")
    assert table["job"].tolist() == ["fast", "slowpoke"]
    assert table["status"].tolist() == ["optimal", "failed"] and "T_min" in table["message"][1]
    assert not (tmp_path / "out" / "slowpoke").exists()        # a failed job leaves no empty folder


@pytest.mark.parametrize("text, message", [
    ("[[job]]\nname = 'a'\n", "exactly one of problem, motion, waypoints"),
    ("[[job]]\nproblem = 'm16ib-xz'\nspeed = 3\n", "unknown field"),
    ("[[job]]\nname = 'a'\nproblem = 'm16ib-xz'\n[[job]]\nname = 'a'\nproblem = 'm16ib-xz'\n", "unique"),
    ("[[job]]\nmotion = 'missing.csv'\nrobot = 'r.toml'\n", "not found"),
    ("[[job]]\nmotion = 'm.csv'\n", "'motion' needs 'robot'"),
])
def test_a_bad_jobs_file_names_the_job_and_the_field(tmp_path, text, message):
    path = tmp_path / "jobs.toml"
    path.write_text(text)
    with pytest.raises(JobError, match=message):
        load_jobs(path, tmp_path)


def test_a_job_names_an_embedded_robot_or_a_urdf_through_the_environment(tmp_path, monkeypatch):
    """robot = "planar2" is the embedded arm (as --robot planar2 is); a TOML whose urdf goes
    through an environment variable has that URDF in the job's key, so editing it re-runs."""
    write_jobs(tmp_path, n_good=1)
    urdf_dir = tmp_path / "descriptions"
    urdf_dir.mkdir()
    urdf = urdf_dir / "planar2.urdf"
    planar = Path(__file__).parents[1] / "models" / "planar2"
    urdf.write_text((planar / "planar2.urdf").read_text())
    (tmp_path / "env.toml").write_text((planar / "planar2.toml").read_text().replace(
        'urdf = "planar2.urdf"', 'urdf = "${ROBOT_DESCRIPTIONS}/planar2.urdf"'))
    monkeypatch.setenv("ROBOT_DESCRIPTIONS", str(urdf_dir))
    jobs = tmp_path / "robots.toml"
    jobs.write_text("[[job]]\nname = 'embedded'\nmotion = 'swing.csv'\nrobot = 'planar2'\n\n"
                    "[[job]]\nname = 'env'\nmotion = 'swing.csv'\nrobot = 'env.toml'\n")
    embedded, env = load_jobs(jobs, tmp_path / "out")
    assert embedded.robot == "planar2" and embedded.key
    key = env.key
    urdf.write_text(urdf.read_text().replace('<mass value="10"/>', '<mass value="11"/>'))
    assert env.key == key                                   # a job's key is of its inputs as loaded
    assert load_jobs(jobs, tmp_path / "out")[1].key != key
