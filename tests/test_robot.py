import shutil
import tomllib
from importlib import resources

import numpy as np
import pinocchio as pin
import pytest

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


def _write_robot(tmp_path, joint_edit=None, n_joints=6):
    """A user's robot folder: the M-16iB URDF and a TOML written out from the embedded one."""
    base = resources.files("pathlife.models") / "m16ib"
    shutil.copy(base / "m16ib.urdf", tmp_path / "m16ib.urdf")
    spec = tomllib.loads((base / "m16ib.toml").read_text())
    lines = ['[robot]\nurdf = "m16ib.urdf"\ntool_frame = "tool0"\n']
    for i, joint in enumerate(spec["joint"][:n_joints]):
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


def test_missing_robot_file(tmp_path):
    with pytest.raises(ModelError, match="not found"):
        RobotModel.from_toml(tmp_path / "nope.toml")
