"""Bad input: every case is a one-line error naming what to change, exit code 2, and no output
files. The robot is the 2-link test arm's TOML, the motions are written as a user would."""

from pathlib import Path

import numpy as np
import pytest

from pathlife.cli.entry import main

PLANAR_TOML = Path(__file__).parents[1] / "models" / "planar2" / "planar2.toml"


def motion_rows(n: int = 141, duration_s: float = 1.4, q_start=(-1.2, 1.6), q_end=(0.5, -0.3)) -> np.ndarray:
    t = np.linspace(0.0, duration_s, n)
    u = t / duration_s
    blend = 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5
    return np.column_stack([t, np.asarray(q_start) + np.outer(blend, np.subtract(q_end, q_start))])


def write_csv(path: Path, rows: np.ndarray, header: str | None = None) -> Path:
    header = header or "t," + ",".join(f"q{i + 1}" for i in range(rows.shape[1] - 1))
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.9g")
    return path


def run_bad(capsys, tmp_path, argv, *expected):
    """The command exits 2 with one error line (the last on stderr, after any progress line)
    containing every expected fragment, and writes nothing to its --out folder."""
    out = tmp_path / "out"
    code = main(argv + ["--out", str(out)] if argv[0] in ("solve", "pareto") else argv)
    lines = capsys.readouterr().err.strip().splitlines()
    err = lines[-1] if lines else ""
    assert code == 2, lines
    assert err.startswith("pathlife: error:") and sum(x.startswith("pathlife: error:") for x in lines) == 1, lines
    for fragment in expected:
        assert fragment in err, (fragment, err)
    assert not out.exists()


def _motion_case(tmp_path, rows, header=None):
    return ["solve", "--robot", str(PLANAR_TOML), "--motion", str(write_csv(tmp_path / "m.csv", rows, header)),
            "--K", "20"]


def test_nan_in_a_motion(tmp_path, capsys):
    rows = motion_rows()
    rows[40, 2] = np.nan
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "m.csv: line 42, column q2: an empty or NaN cell is not a "
            "finite number")


def test_inf_in_a_motion(tmp_path, capsys):
    rows = motion_rows()
    rows[7, 1] = np.inf
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "line 9, column q1: inf is not a finite number")


def test_time_that_goes_backwards(tmp_path, capsys):
    rows = motion_rows()
    rows[[10, 11]] = rows[[11, 10]]
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "not strictly increasing at sample 11")


def test_too_few_samples(tmp_path, capsys):
    run_bad(capsys, tmp_path, _motion_case(tmp_path, motion_rows(n=4, duration_s=0.06)), "give at least")


def test_a_sample_rate_below_50_hz(tmp_path, capsys):
    """Evenly too slow: no line is named (the longest step was picked by rounding among equal
    ones, an arbitrary line); one slow gap: its line."""
    run_bad(capsys, tmp_path, _motion_case(tmp_path, motion_rows(n=29)), "50.0 ms apart throughout",
            "50 Hz or faster")
    rows = motion_rows()
    gap = np.delete(rows, np.arange(40, 43), axis=0)   # 40 ms between samples 39 and 40
    run_bad(capsys, tmp_path, _motion_case(tmp_path, gap), "40.0 ms apart at line 42", "50 Hz or faster")


def test_a_motion_without_a_header_row_is_told_so(tmp_path, capsys):
    """pandas took the first sample for the header and mangled repeats ('-1.57.1'): the message
    said the header was wrong and quoted the mangled numbers."""
    path = tmp_path / "m.csv"
    np.savetxt(path, motion_rows(), delimiter=",", fmt="%.9g")
    run_bad(capsys, tmp_path, ["solve", "--robot", str(PLANAR_TOML), "--motion", str(path)],
            "no header row; add 't,q1,...,q2' as the first line")


def test_a_joint_count_that_does_not_match_the_urdf(tmp_path, capsys):
    rows = np.column_stack([motion_rows(), np.zeros(141)])
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "3 joint columns", "the robot has 2 joints")


def test_a_header_that_is_not_t_q1_qn(tmp_path, capsys):
    run_bad(capsys, tmp_path, _motion_case(tmp_path, motion_rows(), header="time,a,b"), "header must be t, q1")


def test_a_path_outside_the_joint_limits(tmp_path, capsys):
    rows = motion_rows(q_end=(3.5, -0.3))
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "leaves the joint limits of joint_1")


def test_a_cycle_time_below_t_min(tmp_path, capsys):
    run_bad(capsys, tmp_path, ["solve", "--problem", "planar2-swing", "--cycle-time", "0.3", "--K", "20"],
            "below the minimum T_min", "ask for T >= T_min")


def test_an_unknown_solver(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["solve", "--problem", "planar2-swing", "--solver", "nope"])
    assert exc.value.code == 2 and "invalid choice: 'nope'" in capsys.readouterr().err


def test_an_unknown_option(tmp_path, capsys):
    run_bad(capsys, tmp_path, ["solve", "--problem", "planar2-swing", "--K", "20", "--option", "speed=3"],
            "has no option(s) ['speed']", "its options:")


def test_k_below_two(tmp_path, capsys):
    run_bad(capsys, tmp_path, ["solve", "--problem", "planar2-swing", "--K", "1"], "must be an integer K >= 2")


def test_a_robot_field_with_a_bad_unit(tmp_path, capsys):
    text = PLANAR_TOML.read_text().replace('urdf = "planar2.urdf"',
                                           f'urdf = "{PLANAR_TOML.with_name("planar2.urdf")}"')
    bad = tmp_path / "robot.toml"
    bad.write_text(text.replace("torque_max_nm = 600.0", 'torque_max_nm = "600 Nm"', 1))
    argv = ["solve", "--robot", str(bad), "--motion", str(write_csv(tmp_path / "m.csv", motion_rows())), "--K", "20"]
    run_bad(capsys, tmp_path, argv, "robot.toml", "torque_max_nm", "finite number in N m")


def test_robot_without_motion(tmp_path, capsys):
    run_bad(capsys, tmp_path, ["solve", "--problem", "planar2-swing", "--robot", str(PLANAR_TOML)],
            "--robot goes with --motion")


def test_a_motion_that_never_moves(tmp_path, capsys):
    rows = motion_rows(q_end=(-1.2, 1.6))
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "no joint moves")


def test_a_motion_file_that_is_not_there(tmp_path, capsys):
    run_bad(capsys, tmp_path, ["solve", "--robot", str(PLANAR_TOML), "--motion", str(tmp_path / "missing.csv"),
                               "--K", "20"],
            "missing.csv: motion file not found")


def _planar_toml(tmp_path, edit) -> Path:
    """The 2-link arm's TOML, its URDF by absolute path, changed by edit(text) -> text."""
    text = PLANAR_TOML.read_text().replace('urdf = "planar2.urdf"', f'urdf = "{PLANAR_TOML.with_name("planar2.urdf")}"')
    path = tmp_path / "robot.toml"
    path.write_text(edit(text))
    return path


@pytest.mark.parametrize("edit, fragments", [
    (lambda t: t + "\n[payloads]\nmass_kg = 5.0\n",
     ["(top level): unknown key 'payloads'; did you mean 'payload'?"]),
    (lambda t: t.replace("gear_ratio = 100.0", "gear_ratio = 100.0\nreducer_max_rmp = 20.0", 1),
     ["[[joint]] #1 ('joint_1'): unknown key 'reducer_max_rmp'; did you mean 'reducer_max_rpm'?"]),
    (lambda t: t.replace("life_lambda = 1.7035e12", "life_lamda = 1.7035e12", 1),
     ["[[joint]] #1 ('joint_1') [joint.reducer]: unknown key 'life_lamda'; did you mean 'life_lambda'?"]),
    (lambda t: t.replace('tool_frame = "tool0"', 'tool_frame = "tool0"\ntoolframe = "tool0"'),
     ["[robot]: unknown key 'toolframe'; did you mean 'tool_frame'?"]),
    (lambda t: t + "\n[payload]\nmass_kg = 5.0\ncom = [0.0, 0.0, 0.1]\n",
     ["[payload]: unknown key 'com'; did you mean 'com_m'?"]),
    (lambda t: "robot = 5\n" + t[t.index("[[joint]]"):], ["[robot] must be a table, got 5"]),
    (lambda t: t[:t.index("[[joint]]")] + "[joint]\nname = 'joint_1'\n",
     ["no [[joint]] tables", "got joint = {'name': 'joint_1'} (write [[joint]], two brackets"]),
    (lambda t: t + "\n[payload]\nmass_kg = \"5 kg\"\n", ["[payload]: field 'mass_kg' must be a finite number in kg"]),
    (lambda t: t.replace('tool_frame = "tool0"', "tool_frame = 3"), ["[robot]: field 'tool_frame' must be a string"]),
    (lambda t: t + "\n[locked]\njoint_one = 0.0\n", ["joint 'joint_one' is not a movable joint of the URDF; did "
                                                    "you mean 'joint_"]),
])
def test_a_robot_file_is_read_whole_or_refused(tmp_path, capsys, edit, fragments):
    """A misspelled table or key would otherwise be read as absent and change the answer (a
    payload that vanishes); a wrong type is named with its unit. Exit 2, one line naming the
    file, the table, the key and the nearest known key."""
    toml = _planar_toml(tmp_path, edit)
    argv = ["evaluate", "--robot", str(toml), "--motion", str(write_csv(tmp_path / "m.csv", motion_rows()))]
    run_bad(capsys, tmp_path, argv, str(toml), *fragments)


@pytest.mark.parametrize("flag", ["--motion", "--waypoints"])
def test_a_motion_without_a_robot_is_refused(tmp_path, capsys, flag):
    """A joint CSV read against the embedded M-16iB would give a verdict about the wrong arm."""
    csv = write_csv(tmp_path / "m.csv", motion_rows())
    run_bad(capsys, tmp_path, ["evaluate", flag, str(csv)], f"{flag} needs --robot", "m16ib or planar2")


def test_a_non_finite_number_prints_plainly(tmp_path, capsys):
    """Numbers in messages print as the user wrote them, never as np.float64(...): a waypoint
    CSV's NaN, and the path's own check (reached from the API)."""
    csv = tmp_path / "w.csv"
    csv.write_text("x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n1.0,0.0,1.0,3.14,0,0\n1.2,nan,1.0,3.14,0,0\n")
    run_bad(capsys, tmp_path, ["evaluate", "--robot", "m16ib", "--waypoints", str(csv)],
            "w.csv: line 3, column y_m: an empty or NaN cell is not a finite number")
    from pathlife.models.errors import ProblemError
    from pathlife.problems.path import JointPath
    rows = motion_rows()
    rows[30, 1] = np.nan
    with pytest.raises(ProblemError, match=r"at sample 30 \(t = 0\.3\); ") as caught:
        JointPath.from_samples(rows[:, 0], rows[:, 1:])
    assert "np." not in str(caught.value)


def test_a_time_column_in_milliseconds_gets_a_hint(tmp_path, capsys):
    """A 1.4 s motion given as t = 0..1400 (ms) reads as samples 10 s apart; the message says
    what the column probably is."""
    rows = motion_rows()
    rows[:, 0] *= 1000.0
    run_bad(capsys, tmp_path, _motion_case(tmp_path, rows), "export at 50 Hz or faster",
            "(t runs 0 to 1400: if that is in ms, give t in s, e.g. divide the column by 1000)")


def test_a_slow_export_in_seconds_gets_no_unit_hint(tmp_path, capsys):
    assert main(_motion_case(tmp_path, motion_rows(n=15))) == 2
    err = capsys.readouterr().err
    assert "export at 50 Hz or faster" in err and "in ms" not in err


def test_a_robot_without_reducer_data_is_told_so(tmp_path, capsys):
    def no_reducers(text):
        kept = text.split("[joint.reducer]")
        return kept[0] + "".join(block[block.index("[[joint]]"):] for block in kept[1:-1])
    toml = _planar_toml(tmp_path, no_reducers)
    argv = ["evaluate", "--robot", str(toml), "--motion", str(write_csv(tmp_path / "m.csv", motion_rows()))]
    run_bad(capsys, tmp_path, argv, "robot 'planar 2-link test arm' has no reducer data, so there is no life to "
                                    "optimise: give at least one [[joint]] a [joint.reducer] table")


def test_evaluate_exits_1_when_the_original_breaks_a_limit(tmp_path, capsys):
    """The planar arm's move in 0.35 s instead of 1.4 s breaks its torque limits: the verdict
    says so and the exit code is 1, as solve's is for a broken limit (it was 0)."""
    toml = _planar_toml(tmp_path, lambda text: text)
    motion = write_csv(tmp_path / "fast.csv", motion_rows(duration_s=0.35))
    assert main(["evaluate", "--robot", str(toml), "--motion", str(motion)]) == 1
    assert "feasible: NO" in capsys.readouterr().out
    slow = write_csv(tmp_path / "slow.csv", motion_rows())
    assert main(["evaluate", "--robot", str(toml), "--motion", str(slow)]) == 0
