"""A robot and a motion pathlife has never seen, supplied as a user would: a UR5-like URDF with
made-up drive data (tests/data/ur5) and a joint-space motion exported at 125 Hz."""

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pathlife.cli.entry import main
from pathlife.models import RobotModel
from pathlife.problems import Problem, evaluate
from pathlife.problems.motion import load_motion_csv

UR5_TOML = Path(__file__).parent / "data" / "ur5" / "ur5.toml"
Q_START = np.array([0.0, -1.2, 1.4, -1.5, -1.57, 0.0])
Q_END = np.array([1.2, -0.8, 0.9, -1.2, -1.57, 0.5])


def write_motion(path: Path, duration_s: float = 1.6, rate_hz: float = 125.0) -> Path:
    """A rest-to-rest quintic between two poses, sampled as a controller would export it."""
    t = np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    u = t / duration_s
    blend = 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5
    q = Q_START + blend[:, None] * (Q_END - Q_START)
    header = "t," + ",".join(f"q{i + 1}" for i in range(q.shape[1]))
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header=header, comments="", fmt="%.9f")
    return path


@pytest.fixture(scope="module")
def ur5():
    return RobotModel.from_toml(UR5_TOML)


def test_the_payload_from_the_toml_adds_its_weight(ur5, tmp_path):
    """3 kg with its COM 0.05 m along tool z: the gravity torques grow by J_com^T m g, J_com the
    Jacobian of that point (its own rotational inertia is invisible to gravity)."""
    text = UR5_TOML.read_text().replace('urdf = "ur5.urdf"', f'urdf = "{UR5_TOML.with_name("ur5.urdf")}"')
    bare_toml = tmp_path / "bare.toml"
    bare_toml.write_text(text[:text.index("[payload]")] + text[text.index("[[joint]]"):])
    bare = RobotModel.from_toml(bare_toml)
    model, data = bare.model, bare.data
    pin.computeJointJacobians(model, data, Q_START)
    pin.updateFramePlacements(model, data)
    tool = model.getFrameId("tool0")
    jacobian = pin.getFrameJacobian(model, data, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    r = data.oMf[tool].rotation @ np.array([0.0, 0.0, 0.05])
    skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    j_com = jacobian[:3] - skew @ jacobian[3:]
    expected = bare.gravity_nm(Q_START) + j_com.T @ np.array([0.0, 0.0, 3.0 * 9.81])
    assert np.allclose(ur5.gravity_nm(Q_START), expected, atol=1e-9)
    assert not np.allclose(ur5.gravity_nm(Q_START), bare.gravity_nm(Q_START), atol=1e-3)


def test_a_ur5_runs_end_to_end_from_the_command_line(tmp_path, capsys):
    motion = write_motion(tmp_path / "motion.csv")
    out = tmp_path / "out"
    code = main(["solve", "--robot", str(UR5_TOML), "--motion", str(motion), "--solver", "convex", "--K", "40",
                 "--json", "--out", str(out)])
    result = json.loads(capsys.readouterr().out)
    assert code == 0, result["message"]
    assert result["status"] == "optimal" and result["optimized"]["feasible"]
    assert result["worst_life_gain"] > 0.0
    assert {p.name for p in out.iterdir()} >= {"trajectory_1khz.csv", "solution.json", "joints.png"}


def test_a_motion_csv_reproduces_its_samples(tmp_path, ur5):
    path = load_motion_csv(write_motion(tmp_path / "m.csv"), ur5.n_joints)
    assert path.original_duration_s == pytest.approx(1.6)
    assert np.allclose(path.q(np.array([0.0, 1.0])), [Q_START, Q_END], atol=1e-9)
    problem = Problem(ur5, path)
    assert evaluate(problem, problem.original_retiming()).feasible


XZ_WAYPOINTS = "x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,speed_m_s\n" + "\n".join(
    f"{x},{0.4},{z},{np.pi},0,0,0.75" for x, z in [(0.9, 0.3), (1.2, 1.1), (1.5, 0.3)])
XZ_SEED = "0.4,0.3,0,0,-1.5,0"


def test_waypoints_give_the_catalog_move(tmp_path, capsys):
    """m16ib-xz's waypoints as a user's CSV (tool down = roll pi) reproduce its original timing."""
    csv = tmp_path / "xz.csv"
    csv.write_text(XZ_WAYPOINTS)
    code = main(["evaluate", "--robot", "m16ib", "--waypoints", str(csv), "--q-start", XZ_SEED, "--blend-m", "0.35",
                 "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0 and result["feasible"]
    assert result["cycle_time_s"] == pytest.approx(2.4043, abs=1e-4)
    assert result["worst_life_kh"] == pytest.approx(29.84, rel=1e-3)


def test_an_unreachable_waypoint_is_named(tmp_path, capsys):
    csv = tmp_path / "far.csv"
    csv.write_text(XZ_WAYPOINTS.replace("1.5,0.4,0.3", "3.5,0.4,0.3"))
    out = tmp_path / "out"
    code = main(["solve", "--robot", "m16ib", "--waypoints", str(csv), "--q-start", XZ_SEED, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 2 and "waypoint 2 at [3.5, 0.4, 0.3] m is unreachable" in err and not out.exists()


def test_a_changing_tool_orientation_is_refused(tmp_path, capsys):
    csv = tmp_path / "turn.csv"
    csv.write_text(XZ_WAYPOINTS.replace(f"1.2,0.4,1.1,{np.pi},", "1.2,0.4,1.1,3.0,"))
    code = main(["evaluate", "--robot", "m16ib", "--waypoints", str(csv), "--q-start", XZ_SEED])
    assert code == 2 and "changes the tool orientation" in capsys.readouterr().err


def test_every_verdict_names_its_robot(tmp_path, capsys):
    """Terminal, --json and solution.json say which robot was judged: its name and its TOML (or
    that it is embedded)."""
    motion = str(write_motion(tmp_path / "motion.csv"))
    assert main(["evaluate", "--robot", str(UR5_TOML), "--motion", motion]) == 0
    assert f"robot: UR5-like test arm (made-up drives) ({UR5_TOML})" in capsys.readouterr().out
    assert main(["evaluate", "--robot", str(UR5_TOML), "--motion", motion, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["robot"] == {"name": "UR5-like test arm (made-up drives)",
                                                            "source": str(UR5_TOML)}
    assert main(["tmin", "--robot", str(UR5_TOML), "--motion", motion, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["robot"]["source"] == str(UR5_TOML)
    out = tmp_path / "out"
    assert main(["solve", "--problem", "planar2-swing", "--solver", "convex", "--K", "20", "--out", str(out)]) == 0
    assert "robot: planar 2-link test arm (embedded planar2)" in capsys.readouterr().out
    robot = json.loads((out / "solution.json").read_text())["robot"]
    assert robot == {"name": "planar 2-link test arm", "source": "embedded planar2"}
