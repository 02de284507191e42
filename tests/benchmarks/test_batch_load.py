"""pytest-benchmark timing of loading a jobs file of 1,000 small jobs (issue 19: `pathlife
batch` loads them before running any; the aim is under 2 s). No speed is asserted here."""

import pytest
from test_batch import write_jobs

from pathlife.batch.jobs import code_fingerprint, load_jobs


@pytest.fixture(scope="module")
def thousand_jobs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("load")
    write_jobs(folder, n_good=1)               # the motion and robot files the jobs share
    lines = ["[defaults]", 'robot = "planar2.toml"', 'motion = "swing.csv"', ""]
    for i in range(1000):
        lines += ["[[job]]", f'name = "swing{i:04d}"', f'solver = "{"dp" if i % 2 else "convex"}"',
                  f"K = {10 + i % 50}", f"cycle_time_s = {1.4 + 0.001 * i:.3f}", ""]
    path = folder / "jobs.toml"
    path.write_text("\n".join(lines))
    return path, folder / "out"


@pytest.mark.benchmark(group="batch")
def test_load_a_thousand_jobs(benchmark, thousand_jobs):
    code_fingerprint()                         # once per process, as in `pathlife batch`
    jobs = benchmark(load_jobs, *thousand_jobs)
    assert len(jobs) == 1000 and len({job.key for job in jobs}) == 1000
