import json
import shutil
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from test_bad_input import motion_rows, run_bad, write_csv

from pathlife.cli.entry import main
from pathlife.models import ModelError, RobotModel


def test_m16ib_gravity_matches_the_model_report(m16ib):
    """shared/m16ib/m16ib_model.md section 6: q = 0 holds -286.7 / 286.7 / 36.3 N m (J2, J3, J5)."""
    g = m16ib.gravity_nm(np.zeros(6))
    assert g[[1, 2, 4]] == pytest.approx([-286.66, 286.66, 36.30], abs=0.05)


def test_speed_limits_are_motor_over_ratio_capped_by_reducer(m16ib):
    rpm = np.array([4000, 4000, 5000, 5000, 5000, 5000]) / np.array(
        [145.454, 145.454, 171.43, 85.714, 88.236, 57.692])
    rpm[:3] = np.minimum(rpm[:3], [40.0, 50.0, 60.0])
    assert m16ib.speed_max_rad_s == pytest.approx(rpm * 2 * np.pi / 60)
    assert m16ib.speed_max_rad_s[:3] == pytest.approx([2.8798, 2.8798, 3.0543], abs=1e-4)  # ROS-I limits


def test_drive_torque_adds_reflected_inertia_and_friction(m16ib, rng):
    q, qd, qdd = rng.uniform(-1, 1, (3, 20, 6))
    expected = (m16ib.tau_out(q, qd, qdd) + m16ib.reflected_inertia_kgm2 * qdd
                + m16ib.coulomb_friction_nm * np.sign(qd) + m16ib.viscous_friction_nm_s_per_rad * qd)
    assert m16ib.tau_drv(q, qd, qdd) == pytest.approx(expected, rel=1e-12, abs=1e-9)
    assert m16ib.reflected_inertia_kgm2[0] == pytest.approx(24.7536, rel=1e-4)  # model report table


def test_without_drive_losses_the_two_torques_coincide(m16ib, rng):
    """The paper's single u: zero rotor inertia and friction make tau_drv == tau_out."""
    bare = m16ib.without_drive_losses()
    q, qd, qdd = rng.uniform(-1, 1, (3, 20, 6))
    assert np.array_equal(bare.tau_drv(q, qd, qdd), bare.tau_out(q, qd, qdd))
    assert not np.allclose(m16ib.tau_drv(q, qd, qdd), m16ib.tau_out(q, qd, qdd))


def test_tau_out_is_rnea_without_armature(m16ib, rng):
    q, qd, qdd = rng.uniform(-1, 1, (3, 6))
    with resources.as_file(resources.files("pathlife.models") / "m16ib" / "m16ib.urdf") as urdf:
        model = pin.buildModelFromUrdf(str(urdf))
    assert m16ib.tau_out(q, qd, qdd) == pytest.approx(pin.rnea(model, model.createData(), q, qd, qdd))


def test_ik_round_trip(m16ib, rng):
    for _ in range(5):
        q_true = rng.uniform(-0.8, 0.8, 6)
        target = m16ib.tool_pose(q_true)
        q = m16ib.inverse_kinematics(target, q_true + rng.uniform(-0.2, 0.2, 6))
        assert np.linalg.norm(m16ib.tool_pose(q).translation - target.translation) < 1e-6
        assert np.linalg.norm(pin.log3(m16ib.tool_pose(q).rotation.T @ target.rotation)) < 1e-6


def _write_robot(tmp_path, joint_edit=None, n_joints=6, order=None):
    """A user's robot folder: the M-16iB URDF and a TOML written out from the embedded one
    (order: the [[joint]] tables' order, as indices; None: the URDF's)."""
    base = resources.files("pathlife.models") / "m16ib"
    shutil.copy(base / "m16ib.urdf", tmp_path / "m16ib.urdf")
    spec = tomllib.loads((base / "m16ib.toml").read_text())
    lines = ['[robot]\nurdf = "m16ib.urdf"\ntool_frame = "tool0"\n']
    joints = spec["joint"][:n_joints]
    for i, joint in enumerate(joints if order is None else [joints[k] for k in order]):
        joint = dict(joint)
        if joint_edit and i == 0:
            joint_edit(joint)
        reducer = joint.pop("reducer", None)
        lines.append("[[joint]]")
        lines += [f"{k} = {v!r}".replace("'", '"') for k, v in joint.items()]
        if reducer:
            lines.append("[joint.reducer]")
            lines += [f"{k} = {v!r}".replace("'", '"') for k, v in reducer.items()]
    path = tmp_path / "robot.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_toml_round_trip_loads_the_same_robot(tmp_path, m16ib):
    robot = RobotModel.from_toml(_write_robot(tmp_path))
    assert robot.torque_max_nm == pytest.approx(m16ib.torque_max_nm)
    assert robot.life_joints == (0, 1, 2)


def test_missing_field_names_file_field_and_unit(tmp_path):
    path = _write_robot(tmp_path, lambda j: j.pop("torque_max_nm"))
    with pytest.raises(ModelError, match=r"robot\.toml.*'torque_max_nm'.*N m"):
        RobotModel.from_toml(path)


def test_negative_value_is_refused(tmp_path):
    with pytest.raises(ModelError, match="gear_ratio"):
        RobotModel.from_toml(_write_robot(tmp_path, lambda j: j.update(gear_ratio=-3.0)))


def test_a_joint_on_the_tool_chain_without_drive_data_is_named(tmp_path):
    """Five [[joint]] tables for six joints: the sixth moves the tool, so it is not locked by
    default; the error names it."""
    with pytest.raises(ModelError, match=r"joint_6 move the tool frame 'tool0' but have no \[\[joint\]\] table"):
        RobotModel.from_toml(_write_robot(tmp_path, n_joints=5))


def test_joint_tables_out_of_the_urdfs_order_are_named_with_the_file(tmp_path):
    """Two [[joint]] tables swapped: the error names the TOML the user has to fix (it named
    the robot), both joints, and the rule."""
    path = _write_robot(tmp_path, order=[1, 0, 2, 3, 4, 5])
    with pytest.raises(ModelError, match=r"robot\.toml: joint 'joint_2' does not match the URDF's joint 'joint_1'.*"
                                         r"order must follow the URDF"):
        RobotModel.from_toml(path)


def test_missing_robot_file(tmp_path):
    with pytest.raises(ModelError, match="not found"):
        RobotModel.from_toml(tmp_path / "nope.toml")


# --- robots as they ship: driven and locked joints (models/urdf.py), through the CLI ---------
PLANAR_DIR = resources.files("pathlife.models") / "planar2"
#: A finger on link 2, sliding along the link (x), and a second one that mimics it.
FINGERS = """
  <link name="finger_a"><inertial><origin xyz="0.05 0 0"/><mass value="2.0"/>
    <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <link name="finger_b"><inertial><origin xyz="0.05 0 0"/><mass value="1.5"/>
    <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="finger_a_joint" type="{kind}">
    <origin xyz="{xa} 0 0.1"/><parent link="link_2"/><child link="finger_a"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="50" velocity="0.2"/></joint>
  <joint name="finger_b_joint" type="{kind}">
    <origin xyz="{xb} 0 -0.1"/><parent link="link_2"/><child link="finger_b"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="50" velocity="0.2"/>{mimic}</joint>
</robot>"""


def _planar_variant(tmp_path, name: str, urdf_edit, toml_edit=lambda t: t) -> Path:
    """The 2-link arm with its URDF and TOML edited, written to tmp_path/name/."""
    folder = tmp_path / name
    folder.mkdir()
    (folder / "planar2.urdf").write_text(urdf_edit((PLANAR_DIR / "planar2.urdf").read_text()))
    toml = folder / "planar2.toml"
    toml.write_text(toml_edit((PLANAR_DIR / "planar2.toml").read_text()))
    return toml


def _with_fingers(kind: str, xa: float, xb: float, mimic: bool):
    tail = FINGERS.format(kind=kind, xa=xa, xb=xb, mimic='<mimic joint="finger_a_joint"/>' if mimic else "")
    return lambda urdf: urdf.replace("</robot>", tail)


def _verdict(capsys, toml, motion) -> dict:
    assert main(["evaluate", "--robot", str(toml), "--motion", str(motion), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_locked_fingers_load_the_arm_as_fixed_ones_would(tmp_path, capsys):
    """Prismatic fingers (one a mimic joint) not named in the TOML are locked: at their [locked]
    position the verdict equals that of a URDF whose fingers are fixed joints at that offset
    (lives and torque ratios), and differs from the bare arm's."""
    motion = write_csv(tmp_path / "m.csv", motion_rows())
    locked = _planar_variant(tmp_path, "locked", _with_fingers("prismatic", 0.8, 0.8, mimic=True),
                             lambda t: t.replace("[[joint]]", "[locked]\nfinger_a_joint = 0.03\n"
                                                              "finger_b_joint = 0.01\n\n[[joint]]", 1))
    fixed = _planar_variant(tmp_path, "fixed", _with_fingers("fixed", 0.83, 0.81, mimic=False))
    bare = _planar_variant(tmp_path, "bare", lambda u: u)
    by_lock, by_fixed, by_bare = (_verdict(capsys, toml, motion) for toml in (locked, fixed, bare))
    for key in ("max_torque_ratio", "life_kh"):
        assert by_lock[key] == pytest.approx(by_fixed[key], rel=1e-9)
    assert by_lock["worst_life_kh"] < 0.99 * by_bare["worst_life_kh"]


def test_unlisted_fingers_sit_at_zero_clamped_into_their_limits(tmp_path, capsys):
    motion = write_csv(tmp_path / "m.csv", motion_rows())
    default = _planar_variant(tmp_path, "default", _with_fingers("prismatic", 0.8, 0.8, mimic=True))
    fixed = _planar_variant(tmp_path, "fixed", _with_fingers("fixed", 0.8, 0.8, mimic=False))
    assert _verdict(capsys, default, motion)["life_kh"] == pytest.approx(_verdict(capsys, fixed, motion)["life_kh"],
                                                                         rel=1e-9)


def test_a_continuous_joint_is_one_angle_without_position_limits(tmp_path, capsys):
    """pinocchio would give a continuous joint (cos, sin); it is read as a revolute joint with
    limits -inf..inf: the verdict on a motion inside the old limits is the revolute arm's."""
    motion = write_csv(tmp_path / "m.csv", motion_rows())
    continuous = _planar_variant(tmp_path, "continuous", lambda u: u.replace(
        '<joint name="joint_2" type="revolute">', '<joint name="joint_2" type="continuous">').replace(
        '<limit lower="-2.8" upper="2.8" effort="200" velocity="3.14"/>', '<limit effort="200" velocity="3.14"/>'))
    robot = RobotModel.from_toml(continuous)
    assert robot.model.nq == robot.model.nv == 2
    assert robot.q_lower[1] == -np.inf and robot.q_upper[1] == np.inf
    revolute = _planar_variant(tmp_path, "revolute", lambda u: u)
    assert _verdict(capsys, continuous, motion)["life_kh"] == pytest.approx(
        _verdict(capsys, revolute, motion)["life_kh"], rel=1e-12)
    past_the_old_limit = write_csv(tmp_path / "far.csv", motion_rows(q_end=(0.5, 4.0)))
    assert main(["evaluate", "--robot", str(revolute), "--motion", str(past_the_old_limit)]) == 2
    assert "joint limits" in capsys.readouterr().err
    code = main(["evaluate", "--robot", str(continuous), "--motion", str(past_the_old_limit), "--json"])
    verdict = json.loads(capsys.readouterr().out)   # judged, not refused for its joint limits
    assert code == 1 and not verdict["feasible"] and any("speed" in v for v in verdict["violations"])


@pytest.mark.parametrize("urdf_edit, toml_edit, fragments", [
    (_with_fingers("prismatic", 0.8, 0.8, mimic=False),
     lambda t: t + '\n[[joint]]\nname = "finger_a_joint"\n' + t[t.rindex("torque_max_nm"):t.rindex("[joint.reducer]")],
     ["joint 'finger_a_joint' is prismatic; pathlife drives revolute joints only", "lock it in [locked]"]),
    (_with_fingers("prismatic", 0.8, 0.8, mimic=False),
     lambda t: t.replace("[[joint]]", "[locked]\nfinger_a_joint = 0.05\n\n[[joint]]", 1),
     ["[locked] finger_a_joint = 0.05 is outside the joint's limits [0, 0.04]"]),
    (lambda u: u, lambda t: t[:t.rindex("[[joint]]")],
     ["joint(s) joint_2 move the tool frame 'tool0' but have no [[joint]] table"]),
    (lambda u: u, lambda t: t.replace('tool_frame = "tool0"', 'tool_frame = "tool1"'),
     ["tool frame 'tool1' is not a frame of the URDF; did you mean 'tool0'?"]),
    (lambda u: u, lambda t: t.replace("[[joint]]", "[locked]\njoint_2 = 0.1\n\n[[joint]]", 1),
     ["joint(s) joint_2 are both driven ([[joint]]) and [locked]"]),
])
def test_a_joint_that_cannot_be_placed_is_named(tmp_path, capsys, urdf_edit, toml_edit, fragments):
    toml = _planar_variant(tmp_path, "robot", urdf_edit, toml_edit)
    argv = ["evaluate", "--robot", str(toml), "--motion", str(write_csv(tmp_path / "m.csv", motion_rows()))]
    run_bad(capsys, tmp_path, argv, str(toml), *fragments)
