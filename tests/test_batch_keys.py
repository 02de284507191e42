"""What a batch job's key covers (issue 19 item 3), what its files look like (umask, item 8),
and the waypoint fields a job file can give (issue 18 item 7)."""

import os
import stat
from pathlib import Path

import pandas as pd
import pytest
from test_batch import write_jobs

import pathlife.batch.jobs as jobs_module
import pathlife.problems.source as source
from pathlife.batch.jobs import load_jobs
from pathlife.batch.run import NOT_RUN, TABLE_FILE, execute_job, run_batch
from pathlife.runs.execute import Execution
from pathlife.runs.outputs import partial_files, write_json


@pytest.fixture
def jobs_file(tmp_path):
    return write_jobs(tmp_path, n_good=2)


def _keys(path, out):
    return [job.key for job in load_jobs(path, out)]


def test_the_key_changes_with_an_input_file_and_a_library_version(jobs_file, tmp_path, monkeypatch):
    before = _keys(jobs_file, tmp_path / "out")
    assert before == _keys(jobs_file, tmp_path / "out") and len(set(before)) == 3
    with (tmp_path / "swing.csv").open("a") as handle:
        handle.write("\n")                         # same motion, other bytes: the key is on contents
    assert _keys(jobs_file, tmp_path / "out")[:2] != before[:2]
    versions = jobs_module.version
    monkeypatch.setattr(jobs_module, "version", lambda name: "99.0" if name == "cvxpy" else versions(name))
    jobs_module.code_fingerprint.cache_clear()
    try:
        assert _keys(jobs_file, tmp_path / "out")[2] != before[2]
    finally:
        monkeypatch.undo()
        jobs_module.code_fingerprint.cache_clear()


def test_the_code_fingerprint_reads_every_installed_source_file():
    read = []
    original = Path.read_bytes

    def spy(self):
        read.append(self.name)
        return original(self)
    jobs_module.code_fingerprint.cache_clear()
    try:
        Path.read_bytes = spy
        jobs_module.code_fingerprint()
    finally:
        Path.read_bytes = original
        jobs_module.code_fingerprint.cache_clear()
    assert {"jobs.py", "run.py", "evaluate.py", "convex_clarabel.py", "robot.py", "m16ib.toml"} <= set(read)


@pytest.mark.slow
def test_a_job_is_keyed_on_what_was_read_before_it_ran(jobs_file, tmp_path):
    """An input edited after the batch loaded its jobs: the result is recorded under the key of
    the inputs as loaded, so the next batch (which sees the edit) runs the job again."""
    out = tmp_path / "out"
    jobs = load_jobs(jobs_file, out)[:1]
    with (tmp_path / "swing.csv").open("a") as handle:
        handle.write("\n")
    assert run_batch(jobs, Execution(workers=1)).ran == 1
    assert run_batch(load_jobs(jobs_file, out)[:1], Execution(workers=1)).ran == 1


@pytest.mark.slow
def test_force_runs_finished_jobs_again(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'a'\nproblem = 'planar2-swing'\nK = 10\n")
    loaded = load_jobs(jobs, tmp_path / "out")
    assert run_batch(loaded, Execution(workers=1)).ran == 1
    assert run_batch(loaded, Execution(workers=1)).ran == 0
    assert run_batch(loaded, Execution(workers=1), force=True).ran == 1


def test_result_files_respect_the_umask(tmp_path):
    previous = os.umask(0o027)
    try:
        write_json(tmp_path / "r.json", {"a": 1})
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "r.json").stat().st_mode) == 0o640
    assert partial_files(tmp_path) == []


def test_the_table_has_a_header_and_a_row_per_job_before_any_finished(jobs_file, tmp_path):
    class Nothing(Execution):
        def map_unordered(self, fn, items, stop=None):
            return iter(())
    out = tmp_path / "out"
    result = run_batch(load_jobs(jobs_file, out), Nothing(), table_path=out / TABLE_FILE)
    table = pd.read_csv(out / TABLE_FILE)
    assert list(table.columns) == ["job", "status", "message"] and (table["status"] == NOT_RUN).all()
    assert len(table) == 3 and result.not_run == ["swing00", "swing01", "broken"]


def test_a_waypoint_job_seeds_the_ik_like_the_cli(tmp_path, monkeypatch):
    (tmp_path / "w.csv").write_text("x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0.9,0,0.8,0,0,0\n1.0,0,0.8,0,0,0\n")
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'w'\nwaypoints = 'w.csv'\nrobot = 'm16ib'\n"
                    "q_start = [0.0, -0.5, 0.3, 0.0, 0.8, 0]\nblend_m = 0.05\n")
    job, = load_jobs(jobs, tmp_path / "out")
    seen = {}

    def spy(**kwargs):
        seen.update(kwargs)
        raise source.PathlifeError("stop here")
    monkeypatch.setattr(source, "problem_from_source", spy)
    with pytest.raises(source.PathlifeError, match="stop here"):
        execute_job(job)
    assert seen["q_start"] == "0.0,-0.5,0.3,0.0,0.8,0.0" and seen["blend_m"] == 0.05
    assert [float(v) for v in seen["q_start"].split(",")] == [0.0, -0.5, 0.3, 0.0, 0.8, 0.0]
    assert not (tmp_path / "out" / "w").exists()          # a failed job leaves no empty folder
