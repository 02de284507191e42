"""ROS JointTrajectory YAML in and out (problems/ros_trajectory.py, `--motion X.yaml`, `--export-ros`).

"The same samples" of a round trip, tested below: a trajectory's samples are its points, each a
time_from_start t_k [s] and one position q_k [rad] per joint (named). Two sets are the same when
they have the same joint names and number of points and every t_k and q_k agrees within 1e-9.
- write then read: the file gives back the times, positions, velocities and accelerations written;
- an un-retimed original exported at the input's own rate gives back the input's samples;
- import, solve, export, import again: the path imported the second time passes exactly through
  the exported samples (they are among its knots, with the quintic segments' samples between
  them, and its original timing is at them at their times).
"""

from pathlib import Path

import numpy as np
import pytest
import yaml

from pathlife.cli.entry import main
from pathlife.models import RobotModel
from pathlife.problems import Problem, evaluate
from pathlife.problems.ros_trajectory import (
    DENSE_RATE_HZ,
    JointTrajectory,
    load_ros_motion,
    read_joint_trajectory,
    timed_trajectory,
    write_joint_trajectory,
)
from pathlife.solvers import solve

DATA = Path(__file__).parent / "data" / "ros"
ECHO, MOVEIT = DATA / "planar2_swing_echo.yaml", DATA / "planar2_moveit.yaml"
ROBOT_TOML = Path(__file__).parents[1] / "models" / "planar2" / "planar2.toml"
SAME = 1e-9


def swing(t):
    """The motion both sample files were made from (tests/data/ros/make_samples.py), q(t) [rad]."""
    x = np.asarray(t) / 1.4
    return np.array([-1.2, 1.6]) + np.outer(10 * x**3 - 15 * x**4 + 6 * x**5, [1.7, -1.9])


@pytest.fixture(scope="module")
def planar2():
    return RobotModel.from_toml(ROBOT_TOML)


def assert_same_samples(a: JointTrajectory, b: JointTrajectory):
    assert a.joint_names == b.joint_names and a.time_s.shape == b.time_s.shape
    assert np.abs(a.time_s - b.time_s).max() <= SAME
    assert np.abs(a.positions_rad - b.positions_rad).max() <= SAME


def test_joints_are_matched_by_name_not_by_order(planar2):
    """The echo file lists joint_2 before joint_1: the path's columns follow the robot."""
    raw = read_joint_trajectory(ECHO)
    assert raw.joint_names == ("joint_2", "joint_1") and raw.velocities_rad_s is None
    path = load_ros_motion(ECHO, planar2.joint_names)
    t = path.s_knots * path.original_duration_s
    assert np.abs(path.q_knots - swing(t)).max() < 1e-12
    assert path.original_duration_s == pytest.approx(1.4, abs=SAME)


def test_write_then_read_gives_back_every_number(tmp_path, planar2):
    problem = Problem(planar2, load_ros_motion(ECHO, planar2.joint_names))
    written = timed_trajectory(problem, problem.original_retiming(), rate_hz=250.0)
    back = read_joint_trajectory(write_joint_trajectory(tmp_path / "out.yaml", written))
    assert_same_samples(back, written)
    for field in ("velocities_rad_s", "accelerations_rad_s2"):
        assert np.abs(getattr(back, field) - getattr(written, field)).max() <= SAME


def test_exporting_the_original_reproduces_the_input_samples(tmp_path, planar2):
    """Import at 100 Hz, export the un-retimed motion at 100 Hz: the input's points again."""
    problem = Problem(planar2, load_ros_motion(ECHO, planar2.joint_names))
    exported = read_joint_trajectory(write_joint_trajectory(
        tmp_path / "original.yaml", timed_trajectory(problem, problem.original_retiming(), rate_hz=100.0)))
    assert_same_samples(exported, read_joint_trajectory(ECHO).reordered(planar2.joint_names, "echo"))


def test_import_solve_export_import_keeps_the_samples(tmp_path, planar2):
    problem = Problem(planar2, load_ros_motion(ECHO, planar2.joint_names))
    solution = solve(problem, "convex", K=40)
    assert solution.success and solution.evaluate().feasible
    exported = timed_trajectory(problem, solution.retiming, rate_hz=200.0)
    assert not np.allclose(exported.positions_rad, swing(exported.time_s), atol=1e-3)   # it was re-timed
    file = write_joint_trajectory(tmp_path / "retimed.yaml", exported)
    assert_same_samples(read_joint_trajectory(file), exported)
    again = load_ros_motion(file, planar2.joint_names)
    knots_t = again.s_knots * again.original_duration_s
    at_points = np.searchsorted(knots_t, exported.time_s - SAME)
    assert np.abs(knots_t[at_points] - exported.time_s).max() <= SAME
    assert np.abs(again.q_knots[at_points] - exported.positions_rad).max() <= SAME
    replayed = evaluate(Problem(planar2, again), Problem(planar2, again).original_retiming(), rate_hz=200.0)
    assert np.abs(replayed.trace.q_rad - exported.positions_rad).max() <= SAME


def test_a_sparse_moveit_plan_follows_its_quintic_segments(planar2):
    """15 uneven points with velocities and accelerations of one quintic: the segments that match
    them are that quintic, so the samples between the points are the motion itself."""
    raw = read_joint_trajectory(MOVEIT)
    assert raw.time_s.size == 15 and np.diff(raw.time_s).max() > 0.1
    path = load_ros_motion(MOVEIT, planar2.joint_names)
    t = path.s_knots * path.original_duration_s
    assert np.diff(t).max() <= 1.0 / DENSE_RATE_HZ + SAME
    assert np.abs(path.q_knots - swing(t)).max() < 1e-9
    assert np.all(np.isin(np.round(raw.time_s, 9), np.round(t, 9)))


def test_sparse_points_without_velocities_are_refused(tmp_path, planar2):
    message = yaml.safe_load(MOVEIT.read_text())
    for point in message["joint_trajectory"]["points"]:
        point["velocities"] = []
    (tmp_path / "bare.yaml").write_text(yaml.safe_dump(message))
    with pytest.raises(ValueError, match="ms apart; give points at 50 Hz or faster, or velocities"):
        load_ros_motion(tmp_path / "bare.yaml", planar2.joint_names)


def _echo_with(change) -> str:
    message = yaml.safe_load_all(ECHO.read_text()).__next__()
    change(message)
    return yaml.safe_dump(message)


def _set(point: int, field: str, value):
    return lambda m: m["points"][point].__setitem__(field, value)


BAD = {
    "not a mapping": ("- 1\n- 2\n", "not a JointTrajectory"),
    "not YAML": ("joint_names: [a\npoints: ]\n", "not valid YAML at line"),
    "two messages": (ECHO.read_text() + ECHO.read_text(), "2 YAML documents"),
    "no points": (_echo_with(lambda m: m.__setitem__("points", [])), "no points"),
    "time not increasing": (_echo_with(_set(5, "time_from_start", {"sec": 0, "nanosec": 30000000})),
                            "point 5: time_from_start 0.030000000 s does not come after point 4"),
    "NaN": (_echo_with(_set(7, "positions", [float("nan"), 0.0])), "point 7: positions holds nan"),
    "joint count": (_echo_with(_set(3, "positions", [0.1, 0.2, 0.3])), "point 3: positions has 3 values for 2"),
    "unknown joint": (_echo_with(lambda m: m["joint_names"].__setitem__(0, "finger")),
                      "joint 'finger' is not a driven joint of the robot"),
    "missing joint": (_echo_with(lambda m: (m["joint_names"].pop(), [p["positions"].pop() for p in m["points"]])),
                      "the robot's joint 'joint_1' is not in joint_names"),
    "a moving base": (yaml.safe_dump({**yaml.safe_load(MOVEIT.read_text()), "multi_dof_joint_trajectory": {
        "joint_names": ["base"], "points": [{"transforms": []}]}}), "multi_dof_joint_trajectory has points"),
    "ROS time spelled wrong": (_echo_with(_set(0, "time_from_start", {"seconds": 0})), "time_from_start must be"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_yaml_is_one_line_and_exit_2(case, tmp_path, capsys):
    text, expected = BAD[case]
    file = tmp_path / "motion.yaml"
    file.write_text(text)
    code = main(["evaluate", "--robot", str(ROBOT_TOML), "--motion", str(file)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and expected in err, err
    assert str(file) in err


def test_solve_cli_exports_and_the_export_evaluates(tmp_path, capsys):
    """The user's loop: solve a ROS motion with --export-ros, then evaluate the exported file."""
    out = tmp_path / "retimed.yaml"
    code = main(["solve", "--robot", str(ROBOT_TOML), "--motion", str(ECHO), "--solver", "convex", "--K", "40",
                 "--export-ros", str(out), "--ros-rate-hz", "125"])
    printed = capsys.readouterr().out
    assert code == 0 and f"wrote {out}" in printed and "as a controller interpolates its points" in printed
    assert "feasible: yes" in printed.splitlines()[-1]
    exported = read_joint_trajectory(out)
    assert exported.joint_names == ("joint_1", "joint_2")
    assert np.diff(exported.time_s).max() <= 1 / 125 + SAME and exported.time_s[-1] == pytest.approx(1.4, abs=SAME)
    assert main(["evaluate", "--robot", str(ROBOT_TOML), "--motion", str(out)]) == 0
    assert "feasible: yes" in capsys.readouterr().out


def test_an_export_that_breaks_a_limit_as_replayed_exits_1(tmp_path, capsys, monkeypatch):
    """The file is judged as a controller runs it, not trusted: an export whose points are timed
    twice as fast as the re-timing (velocities and accelerations scaled to match) breaks the
    torque limit when replayed, so the command says so and exits 1."""
    import dataclasses

    import pathlife.problems.ros_trajectory as ros_trajectory

    def twice_as_fast(problem, retiming, rate_hz):
        t = timed_trajectory(problem, retiming, rate_hz)
        return dataclasses.replace(t, time_s=t.time_s / 2, velocities_rad_s=2 * t.velocities_rad_s,
                                   accelerations_rad_s2=4 * t.accelerations_rad_s2)
    monkeypatch.setattr(ros_trajectory, "timed_trajectory", twice_as_fast)  # as the command imports it
    out = tmp_path / "retimed.yaml"
    code = main(["solve", "--problem", "planar2-swing", "--solver", "convex", "--K", "20", "--export-ros", str(out)])
    printed = capsys.readouterr().out
    assert code == 1 and out.exists()
    assert "feasible: NO - J1 torque at" in printed and "export at a higher --ros-rate-hz" in printed


def test_a_bad_export_rate_exits_2(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["solve", "--problem", "planar2-swing", "--export-ros", "x.yaml", "--ros-rate-hz", "0"])
    assert exit_.value.code == 2 and "give a rate in Hz > 0" in capsys.readouterr().err


def test_no_file_when_the_solver_does_not_succeed(tmp_path, capsys):
    out = tmp_path / "retimed.yaml"
    code = main(["solve", "--problem", "planar2-swing", "--solver", "slsqp", "--K", "10", "--option", "maxiter=1",
                 "--option", "refine_rounds=0", "--export-ros", str(out)])
    assert code == 1 and not out.exists()
    assert "not written: the solver did not succeed" in capsys.readouterr().out


def test_the_same_samples_as_yaml_or_csv_are_the_same_motion(panda, panda_toml, panda_motion_csv, tmp_path,
                                                              capsys):
    """A 7-joint arm with a locked hand: its CSV motion written as a JointTrajectory with the
    joints shuffled gives the same path, so the same verdict; naming a locked finger is refused."""
    import json

    import pandas as pd
    frame = pd.read_csv(panda_motion_csv)
    shuffled = list(panda.joint_names[::2] + panda.joint_names[1::2])
    columns = [f"q{panda.joint_names.index(name) + 1}" for name in shuffled]
    file = write_joint_trajectory(tmp_path / "panda.yaml", JointTrajectory(
        tuple(shuffled), frame["t"].to_numpy(), frame[columns].to_numpy(), None, None))
    verdicts = []
    for motion in (panda_motion_csv, file):
        assert main(["evaluate", "--robot", str(panda_toml), "--motion", str(motion), "--json"]) == 0
        verdicts.append(json.loads(capsys.readouterr().out))
    assert verdicts[1]["life_kh"] == pytest.approx(verdicts[0]["life_kh"], rel=SAME) and verdicts[1]["feasible"]
    message = yaml.safe_load(file.read_text())
    message["joint_names"].append("panda_finger_joint1")
    for point in message["points"]:
        point["positions"].append(0.02)
    file.write_text(yaml.safe_dump(message))
    assert main(["evaluate", "--robot", str(panda_toml), "--motion", str(file)]) == 2
    assert "'panda_finger_joint1' is not a driven joint" in capsys.readouterr().err
