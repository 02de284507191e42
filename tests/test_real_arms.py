"""Robot descriptions as they ship (example-robot-data), with invented drive data: the UR10
and the Panda with its hand, fingers and mimic joint (tests/data/ur10, tests/data/panda)."""

import json

import numpy as np
import pinocchio as pin

from pathlife.bench.cli import main


def test_the_panda_drives_its_seven_arm_joints_and_carries_its_locked_hand(panda, example_robot_data):
    """The fingers are locked, not dropped: the reduced model's mass is the URDF's plus the
    payload, and the arm's gravity torques include the hand and fingers."""
    full = pin.buildModelFromUrdf(str(example_robot_data / "panda_description" / "urdf" / "panda.urdf"))
    assert full.nq == 9
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.n_joints == 7
    mass_kg = sum(inertia.mass for inertia in panda.model.inertias)
    assert np.isclose(mass_kg, sum(inertia.mass for inertia in full.inertias) + 1.0)


def test_the_real_arms_rest_to_rest_motions_are_feasible(ur10_toml, ur10_motion_csv, panda_toml, panda_motion_csv,
                                                         capsys):
    for toml, csv, n_joints in ((ur10_toml, ur10_motion_csv, 6), (panda_toml, panda_motion_csv, 7)):
        assert main(["evaluate", "--robot", str(toml), "--motion", str(csv), "--json"]) == 0
        verdict = json.loads(capsys.readouterr().out)
        assert verdict["feasible"], (toml, verdict)
        assert len(verdict["max_torque_ratio"]) == n_joints
