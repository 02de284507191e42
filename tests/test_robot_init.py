"""`pathlife robot init` and `pathlife robot check` (issue 22 item 1): from a URDF and a reducer
datasheet to a feasible solve, every placeholder refused while unfilled, the check's flags."""

import importlib.metadata
import json
import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pinocchio as pin
import pytest

from pathlife.cli.entry import main
from pathlife.models import ModelError, RobotModel
from pathlife.models.robot_file import DRIVE_FIELDS, REDUCER_FIELDS

DATA = Path(__file__).parent / "data"
ARMS = {"ur10": ("tool0", 5.0), "panda": ("panda_hand_tcp", 1.0)}
URDFS = {"ur10": "ur_description/urdf/ur10_robot.urdf", "panda": "panda_description/urdf/panda.urdf"}

def datasheet(torque_max_nm: float) -> dict[str, float]:
    """Plausible datasheet values for a joint whose torque limit is torque_max_nm (what a user
    copies from a servo motor's and a strain-wave reducer's datasheets, scaled to the joint)."""
    return {"motor_max_rpm": 3000.0, "gear_ratio": 100.0, "rotor_inertia_kgm2": 2e-7 * torque_max_nm,
            "coulomb_friction_nm": 0.02 * torque_max_nm, "viscous_friction_nm_s_per_rad": 0.01 * torque_max_nm,
            "rated_torque_nm": 0.5 * torque_max_nm, "rated_speed_rpm": 20.0, "rated_life_h": 10000.0,
            "life_exponent": 3.0}


def fill(text: str, skip: tuple[int, str] | None = None) -> str:
    """The TOML `robot init` wrote, every placeholder replaced by datasheet(torque of its joint);
    skip = (joint number from 1, field) leaves that one placeholder in."""
    out, joint, torque = [], 0, None
    for line in text.splitlines():
        if line == "[[joint]]":
            joint += 1
        if line.startswith("torque_max_nm = ") and '"' not in line:
            torque = float(line.split("=")[1].split("#")[0])
        match = re.match(r'(\w+) = "FILL:', line)
        if match and (joint, match.group(1)) != skip:
            line = f"{match.group(1)} = {datasheet(torque)[match.group(1)]!r}"
        out.append(line)
    return "\n".join(out) + "\n"


def init(capsys, *args) -> str:
    assert main(["robot", "init", *args]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_init_writes_the_urdf_limits_and_placeholders(arm, example_robot_data, capsys):
    """The driven joints are the arm's, in URDF order, with the URDF's effort and velocity as
    limits; nothing a URDF cannot give has a value; the Panda's fingers are locked."""
    tool, payload_kg = ARMS[arm]
    spec = tomllib.loads(init(capsys, "--from", arm, "--tool", tool, "--payload-kg", str(payload_kg)))
    urdf = pin.buildModelFromUrdf(str(example_robot_data / URDFS[arm]))
    names = [urdf.names[j] for j in range(1, urdf.njoints)]
    assert [j["name"] for j in spec["joint"]] == names[:len(spec["joint"])] == list(
        RobotModel.from_toml(DATA / arm / f"{arm}.toml").joint_names)   # the test robot's, found by hand
    for i, joint in enumerate(spec["joint"]):
        assert joint["torque_max_nm"] == urdf.effortLimit[i]
        assert joint["reducer_max_rpm"] * 2 * math.pi / 60 == pytest.approx(urdf.velocityLimit[i], rel=1e-12)
        for field in [*DRIVE_FIELDS, *[f"reducer.{f}" for f in REDUCER_FIELDS]]:
            table, _, key = field.rpartition(".")
            value = joint[table][key] if table else joint[key]
            assert isinstance(value, str) and value.startswith("FILL:") and "datasheet" in value, (field, value)
    assert spec["payload"]["mass_kg"] == payload_kg
    assert spec["robot"]["tool_frame"] == tool
    assert spec.get("locked", {}) == ({"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0} if arm == "panda"
                                      else {})


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_from_a_urdf_and_a_datasheet_to_a_feasible_solve(arm, example_robot_data, tmp_path, capsys):
    """The done-criterion: robot init, the placeholders filled, robot check clean, and a
    rest-to-rest motion within the limits solved to a feasible verdict."""
    tool, payload_kg = ARMS[arm]
    robot_toml = tmp_path / f"{arm}.toml"
    robot_toml.write_text(fill(init(capsys, "--from", arm, "--tool", tool, "--payload-kg", str(payload_kg))))
    assert main(["robot", "check", str(robot_toml), "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["flags"] == [] and checked["payload"]["mass_kg"] == payload_kg
    motion = DATA / arm / f"{arm}_rest_to_rest.csv"
    assert main(["solve", "--robot", str(robot_toml), "--motion", str(motion), "--K", "50", "--json"]) == 0
    verdict = json.loads(capsys.readouterr().out)
    assert verdict["status"] == "optimal" and verdict["optimized"]["feasible"], verdict
    assert verdict["original"]["feasible"] and verdict["worst_life_gain"] > 0, verdict


@pytest.mark.parametrize("field", [*DRIVE_FIELDS, *REDUCER_FIELDS])
def test_every_placeholder_is_refused_while_unfilled(field, example_robot_data, tmp_path, capsys):
    """All but one placeholder filled: the loader refuses the file in one line naming the file,
    the joint and the field, and saying where the value is found; robot check lists it, exit 2."""
    robot_toml = tmp_path / "ur10.toml"
    robot_toml.write_text(fill(init(capsys, "--from", "ur10", "--tool", "tool0"), skip=(3, field)))
    motion = DATA / "ur10" / "ur10_rest_to_rest.csv"
    assert main(["evaluate", "--robot", str(robot_toml), "--motion", str(motion)]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error
    assert str(robot_toml) in error and "'elbow_joint'" in error and f"field '{field}'" in error
    assert "datasheet" in error
    assert main(["robot", "check", str(robot_toml), "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["unfilled"] == [
        {"table": "[[joint]] #3 ('elbow_joint')" + (" [joint.reducer]" if field in REDUCER_FIELDS else ""),
         "field": field, "note": "FILL: " + {**DRIVE_FIELDS, **REDUCER_FIELDS}[field]}]


def test_an_unknown_tool_frame_is_named_with_the_nearest(example_robot_data, capsys):
    assert main(["robot", "init", "--from", "panda", "--tool", "panda_hand_tpc"]) == 2
    error = capsys.readouterr().err
    assert "--tool 'panda_hand_tpc' is not a frame of the URDF" in error and "'panda_hand_tcp'" in error


def test_a_tool_frame_named_like_a_link_and_its_joint_is_the_link(example_robot_data, tmp_path, capsys):
    """The Unitree Z1's gripperStator is a link and the fixed joint that carries it: pinocchio's
    getFrameId refuses such a name without a frame type, and init and check raised its
    ValueError as a traceback. The link is meant; init, check and the loaded robot agree."""
    robot_toml = tmp_path / "z1.toml"
    urdf = example_robot_data / "z1_description" / "urdf" / "z1.urdf"
    init(capsys, str(urdf), "--tool", "gripperStator", "-o", str(robot_toml))
    robot_toml.write_text(fill(robot_toml.read_text()))
    assert main(["robot", "check", str(robot_toml)]) == 0
    robot = RobotModel.from_toml(robot_toml)
    assert robot.model.frames[robot.tool_frame_id].type == pin.FrameType.BODY


def test_an_unknown_robot_name_lists_the_ones_there_are(example_robot_data, capsys):
    assert main(["robot", "init", "--from", "ur11", "--tool", "tool0"]) == 2
    error = capsys.readouterr().err
    assert "'ur11'" in error and "did you mean 'ur10'?" in error
    assert all(name in error for name in ("panda", "ur5", "ur10", "xarm7"))


def test_a_urdf_file_is_named_relative_to_the_toml(example_robot_data, tmp_path, capsys):
    """A URDF given as a file: the TOML (-o) names it relative to its own folder, as the loader
    reads it, so the pair can be moved together."""
    folder = tmp_path / "robot"
    (folder / "urdf").mkdir(parents=True)
    urdf = folder / "urdf" / "arm.urdf"
    urdf.write_text((example_robot_data / "ur_description" / "urdf" / "ur10_robot.urdf").read_text())
    out = folder / "config" / "arm.toml"
    out.parent.mkdir()
    assert main(["robot", "init", str(urdf), "--tool", "tool0", "-o", str(out)]) == 0
    assert tomllib.loads(out.read_text())["robot"]["urdf"] == "../urdf/arm.urdf"
    out.write_text(fill(out.read_text()))
    assert RobotModel.from_toml(out).n_joints == 6


def _filled_ur10(tmp_path, capsys, torque_max_nm: dict[str, float] | None = None) -> Path:
    """The UR10 from robot init, filled in, with these joints' torque limits written instead."""
    blocks = fill(init(capsys, "--from", "ur10", "--tool", "tool0")).split("[[joint]]\n")
    for name, value in (torque_max_nm or {}).items():
        k = next(k for k, block in enumerate(blocks) if block.startswith(f'name = "{name}"'))
        blocks[k] = re.sub(r"^torque_max_nm = .*$", f"torque_max_nm = {value!r}", blocks[k], count=1, flags=re.M)
    robot_toml = tmp_path / "ur10.toml"
    robot_toml.write_text("[[joint]]\n".join(blocks))
    return robot_toml


def test_check_flags_a_torque_limit_in_kn_m(example_robot_data, tmp_path, capsys):
    """shoulder_lift's 330 N m written as 0.33 (kN m): gravity at the home pose (the arm
    stretched out) needs more than that limit, and it is out of scale with the arm's moving weight."""
    robot_toml = _filled_ur10(tmp_path, capsys, {"shoulder_lift_joint": 0.33})
    assert main(["robot", "check", str(robot_toml)]) == 1
    flags = [line for line in capsys.readouterr().out.splitlines() if line.startswith("FLAG")]
    assert len(flags) == 2 and all("shoulder_lift_joint" in flag and "kN m" in flag for flag in flags)


def test_check_flags_a_torque_limit_in_n_mm(example_robot_data, tmp_path, capsys):
    """wrist_3's 54 N m written as 54000 (N mm): far above any torque gravity can exert."""
    robot_toml = _filled_ur10(tmp_path, capsys, {"wrist_3_joint": 54000.0})
    assert main(["robot", "check", str(robot_toml), "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    assert len(record["flags"]) == 1
    assert record["flags"][0].startswith("wrist_3_joint:") and "N mm" in record["flags"][0]


def test_check_reports_what_the_loader_made_of_the_file(example_robot_data, tmp_path, capsys):
    """Limits, lambda from the rating, the gravity ratio at a pose given with --q (against an
    RNEA of our own), the locked fingers of the Panda."""
    robot_toml = _filled_ur10(tmp_path, capsys)
    q = [0.0, -1.57, 1.2, -1.0, -1.57, 0.0]
    assert main(["robot", "check", str(robot_toml), "--json", "--q", ",".join(map(str, q))]) == 0
    record = json.loads(capsys.readouterr().out)
    robot = RobotModel.from_toml(robot_toml)
    gravity = robot.gravity_nm(q)
    for joint, g, limit in zip(record["joints"], gravity, robot.torque_max_nm, strict=True):
        assert joint["gravity_nm"] == pytest.approx(g) and joint["gravity_ratio"] == pytest.approx(abs(g) / limit)
        rating = joint["reducer"]["rating"]
        assert joint["reducer"]["life_lambda"] == pytest.approx(
            rating["life_h"] * rating["speed_rpm"] * 2 * math.pi / 60 * rating["torque_nm"] ** 3)
    assert record["joints"][0]["speed_max_rad_s"] == pytest.approx(2.16)   # the URDF's, below 3000 rpm / 100
    assert main(["robot", "check", str(robot_toml), "--q", "0,0"]) == 2
    assert "--q: give 6 finite angles" in capsys.readouterr().err
    assert main(["robot", "check", str(DATA / "panda" / "panda.toml")]) == 0
    text = capsys.readouterr().out
    assert "locked joints: panda_finger_joint1 = 0.02 m, panda_finger_joint2 = 0.02 m" in text
    assert "given as life_lambda" in text and "payload: 1 kg" in text


def test_robot_init_imports_no_solver(example_robot_data, tmp_path):
    """`pathlife robot init` on the 7-joint Panda in a fresh interpreter imports no solver
    back-end (casadi, numba, cvxpy, toppra) nor pandas: their imports are what would make it
    slow (its time is measured by hand, not asserted on a shared machine)."""
    probe = ("import sys; sys.argv = ['pathlife', 'robot', 'init', '--from', 'panda', '--tool', "
             "'panda_hand_tcp', '-o', sys.argv[1]]\n"
             "from pathlife.cli.entry import main\n"
             "code = main()\n"
             "heavy = sorted(m for m in ('casadi', 'numba', 'cvxpy', 'toppra', 'pandas') if m in sys.modules)\n"
             "print(heavy); sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", probe, str(tmp_path / "panda.toml")], capture_output=True,
                          text=True, env=os.environ, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
    assert tomllib.loads((tmp_path / "panda.toml").read_text())["robot"]["tool_frame"] == "panda_hand_tcp"


@pytest.mark.parametrize(("edit", "message"), [
    (lambda text: text.replace("life_exponent = 3.0", "life_exponent = 3.0\nlife_lambda = 1e9", 1), "not both"),
    (lambda text: re.sub(r"^rated_life_h = .*\n", "", text, count=1, flags=re.M), "missing rated_life_h"),
])
def test_a_reducer_is_given_by_lambda_or_by_a_whole_rating(edit, message, example_robot_data, tmp_path, capsys):
    robot_toml = _filled_ur10(tmp_path, capsys)
    robot_toml.write_text(edit(robot_toml.read_text()))
    with pytest.raises(ModelError, match=f"'shoulder_pan_joint'.*{message}"):
        RobotModel.from_toml(robot_toml)


def test_from_without_the_package_says_how_to_install_it(monkeypatch, capsys):
    def not_installed(name):
        raise importlib.metadata.PackageNotFoundError(name)
    monkeypatch.setattr(importlib.metadata, "distribution", not_installed)
    assert main(["robot", "init", "--from", "ur10", "--tool", "tool0"]) == 2
    assert 'needs the example-robot-data package: pip install "pathlife[robots]"' in capsys.readouterr().err
