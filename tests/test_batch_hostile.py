"""Hostile input to `pathlife batch` and `pathlife solve` / `evaluate` (issue 19): every case
is refused with exit code 2 and one line naming what to change, before any job runs or any
large allocation is made, and nothing is written."""

import os
import time
from pathlib import Path

import pytest

from pathlife.cli.entry import main
from pathlife.solvers import SOLVERS

MODELS = Path(__file__).parents[1] / "models"
PLANAR_TOML = MODELS / "planar2" / "planar2.toml"
JOB = "[[job]]\nname = 'a'\nproblem = 'planar2-swing'\n"


def _robot_toml(folder: Path, urdf: str, name: str = "robot.toml") -> Path:
    text = PLANAR_TOML.read_text().replace('urdf = "planar2.urdf"', f'urdf = "{urdf}"')
    path = folder / name
    path.write_text(text)
    return path


def _waypoints(folder: Path) -> Path:
    path = folder / "w.csv"
    path.write_text("x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n0.9,0,0.8,0,0,0\n1.0,0,0.8,0,0,0\n")
    return path


#: (jobs file text, extra CLI arguments, message fragment); {dir} is the test's folder.
BATCH_CASES = {
    "name climbs out": (JOB.replace("'a'", "'../x'"), [], "'name' = '../x' is not a safe folder name"),
    "absolute name": (JOB.replace("'a'", "'/tmp/x'"), [], "is not a safe folder name"),
    "empty name": (JOB.replace("'a'", "''"), [], "'name' = '' is not a safe folder name"),
    "dot name": (JOB.replace("'a'", "'.'"), [], "'name' = '.' is not a safe folder name"),
    "name of the table": (JOB.replace("'a'", "'batch_results.csv'"), [], "not batch_results.csv"),
    "name not text": (JOB.replace("'a'", "5"), [], "'name' = 5 is not a safe folder name"),
    "out climbs out": (JOB + "out = 'x/../../y'\n", [], "'out' = 'x/../../y' is not a safe folder name"),
    "absolute out": (JOB + "out = '/etc'\n", [], "'out' = '/etc' is not a safe folder name"),
    "two jobs, one out": (JOB + "out = 'same'\n" + JOB.replace("'a'", "'b'") + "out = 'same'\n", [],
                          "would write into one folder (same)"),
    "out inside another job": (JOB + JOB.replace("'a'", "'b'") + "out = 'a/b'\n", [], "would write into one folder"),
    "robot not text": ("[[job]]\nmotion = 'm.csv'\nrobot = 5\n", [], "'robot' must be text"),
    "robot with a problem": (JOB + f"robot = '{PLANAR_TOML}'\n", [], "'robot' goes with 'motion'"),
    "K not whole": (JOB + "K = 1.5\n", [], "'K' must be an integer >= 2, got 1.5"),
    "K true": (JOB + "K = true\n", [], "'K' must be an integer >= 2, got True"),
    "K text": (JOB + "K = 'ten'\n", [], "'K' must be an integer >= 2, got 'ten'"),
    "negative cycle time": (JOB + "cycle_time_s = -1.0\n", [], "'cycle_time_s' must be a positive number"),
    "cycle time text": (JOB + "cycle_time_s = 'fast'\n", [], "'cycle_time_s' must be a positive number"),
    "unknown solver": (JOB + "solver = 'nope'\n", [], "unknown solver 'nope'"),
    "solver not text": (JOB + "solver = 3\n", [], "'solver' must be text"),
    "option out of range": (JOB + "options = { refine_rounds = -3 }\n", [],
                            "option refine_rounds must be an integer >= 0, got -3"),
    "option of a wrong type": (JOB + "options = { interior = 'many' }\n", [], "option interior must be an odd integer"),
    "even interior": (JOB + "options = { interior = 2 }\n", [],
                      "option interior must be an odd integer >= 1 or None, got 2"),
    "unknown option": (JOB + "options = { speed = 3 }\n", [], "has no option(s) ['speed']"),
    "ipopt output_file": (JOB + "solver = 'ipopt'\noptions = { ipopt = { output_file = '/tmp/pwned' } }\n", [],
                          "may not set ['output_file']"),
    "ipopt library": (JOB + "solver = 'ipopt'\noptions = { ipopt = { hsllib = '/tmp/evil.so' } }\n", [],
                      "may not set ['hsllib']"),
    "options not a table": (JOB + "options = 5\n", [], "'options' must be a table"),
    "figures maybe": (JOB + "figures = 'maybe'\n", [], "'figures' must be true or false"),
    "q_start with a motion": ("[[job]]\nmotion = 'm.csv'\nrobot = 'planar2'\nq_start = [0.0, 0.0]\n", [],
                              "go with 'waypoints'"),
    "q_start not numbers": ("[[job]]\nwaypoints = 'w.csv'\nrobot = 'm16ib'\nq_start = 'a,b'\n", [],
                            "'q_start' must be a list"),
    "negative blend": ("[[job]]\nwaypoints = 'w.csv'\nrobot = 'm16ib'\nblend_m = -0.1\n", [],
                       "'blend_m' must be a positive number"),
    "defaults not a table": ("defaults = 5\n" + JOB, [], "'defaults' must be a table"),
    "job not a table": ("job = 5\n", [], "no [[job]] tables"),
    "unknown top-level table": ("[default]\nK = 3\n" + JOB, [], "unknown table(s) ['default']"),
    "not TOML": ("[[job]\n", [], "not valid TOML"),
    "empty scheduler": (JOB, ["--scheduler", ""], "--scheduler is empty"),
    "bad scheme": (JOB, ["--scheduler", "foo://127.0.0.1:8786"], "the scheme must be one of tcp, tls"),
    "no port": (JOB, ["--scheduler", "tcp://127.0.0.1"], "give a host and a port"),
    "zero workers": (JOB, ["--workers", "0"], "--workers must be a whole number >= 1"),
    "zero worker timeout": (JOB, ["--worker-timeout", "0"], "--worker-timeout must be a positive number"),
}


@pytest.mark.parametrize("case", sorted(BATCH_CASES))
def test_a_hostile_jobs_file_is_refused_before_any_job_runs(case, tmp_path, capsys):
    text, extra, fragment = BATCH_CASES[case]
    (tmp_path / "m.csv").write_text("t,q1,q2\n0,0,0\n")
    _waypoints(tmp_path)
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(text)
    out = tmp_path / "out"
    start = time.monotonic()
    code = main(["batch", str(jobs), "--out", str(out)] + extra)
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2, lines
    assert lines and lines[-1].startswith("pathlife: error:") and fragment in lines[-1], (fragment, lines)
    assert not out.exists(), "nothing may be written for a refused batch"
    assert time.monotonic() - start < 10.0


def _solve_files(folder: Path) -> dict[str, str]:
    """The files the solve cases name: a motion, robots whose URDF is /dev/zero or 3 GB, a
    folder, a plain file."""
    big = folder / "big.urdf"
    with big.open("wb") as handle:          # 3 GB, sparse: the cap is checked from its size
        handle.truncate(3 << 30)
    (folder / "robots").mkdir()
    (folder / "afile").write_text("")
    (folder / "m.csv").write_text("t,q1,q2\n0,0,0\n")
    zero = folder / "zero"
    zero.mkdir()
    (folder / "five.toml").write_text("robot = 5\n")
    planar = _robot_toml(folder, str(MODELS / "planar2" / "planar2.urdf"), "p.toml").read_text()
    (folder / "joints.toml").write_text("joint = [1, 2]\n" + planar.split("[[joint]]")[0])
    return {"five": str(folder / "five.toml"), "joints": str(folder / "joints.toml"), "motion": str(folder / "m.csv"),
            "zero_robot": str(_robot_toml(zero, "/dev/zero")),
            "big_robot": str(_robot_toml(folder, str(big))), "folder": str(folder / "robots"),
            "file": str(folder / "afile"), "planar": str(PLANAR_TOML)}


SWING = "solve --problem planar2-swing"
#: `pathlife` command line ({names} from _solve_files) -> message fragment.
SOLVE_CASES = {
    f"{SWING} --option refine_rounds=-3": "option refine_rounds must be an integer >= 0, got -3",
    SWING + ' --solver ipopt --option ipopt={{"output_file":"/tmp/x"}}': "may not set ['output_file']",
    f"{SWING} --option verbose=3": "option verbose must be true or false",
    f"{SWING} --solver sqp-sparse --option start=../x": "option start must be one of ['original', 'dp']",
    f"{SWING} --K 1000000000": "the largest K that fits is",
    f"{SWING} --cycle-time 1e9": "the longest cycle time that fits",
    f"{SWING} --solver dp --option levels=100000000": "the largest DP levels that fits is",
    "evaluate --problem planar2-swing --rate-hz 1e9": "the largest --rate-hz that fits is",
    "solve --robot /dev/zero --motion {motion}": "not a regular file",
    "solve --robot {zero_robot} --motion {motion}": "/dev/zero: the URDF is not a regular file",
    "solve --robot {big_robot} --motion {motion}": "the URDF is 3 GB, more than the 64 MB",
    "solve --robot {planar} --motion {folder}": "the motion file is a folder",
    "solve --robot {five} --motion {motion}": "[robot] must be a table, got 5",
    "solve --robot {joints} --motion {motion}": "each [[joint]] must be a table, got 1",
    "solve --robot {planar} --motion /dev/zero": "the motion file is not a regular file",
    f"{SWING} --out {{file}}": "exists and is not a folder",
    f"{SWING} --out {{file}}/x": "is a file, so the folder cannot be made there",
}


@pytest.mark.parametrize("command", sorted(SOLVE_CASES))
def test_hostile_solve_input_is_a_message_not_a_traceback(command, tmp_path, capsys):
    argv = command.format(**_solve_files(tmp_path)).split()
    start = time.monotonic()
    code = main(argv)
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2, lines
    assert lines[-1].startswith("pathlife: error:") and SOLVE_CASES[command] in lines[-1], (SOLVE_CASES[command], lines)
    assert time.monotonic() - start < 20.0, "refused only after work that the check should have saved"


def test_a_read_only_out_folder_is_refused_before_the_solve(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into a read-only folder; the check probes by writing")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(["solve", "--problem", "planar2-swing", "--out", str(locked / "out")]) == 2
        assert "cannot write in" in capsys.readouterr().err
    finally:
        locked.chmod(0o700)


def test_every_option_of_every_back_end_has_a_rule_its_default_meets():
    for name, backend in SOLVERS.items():
        assert set(backend.option_rules) == set(backend.default_options), name
        for option, default in backend.default_options.items():
            assert backend.option_rules[option].problem(default) == "", (name, option, default)
