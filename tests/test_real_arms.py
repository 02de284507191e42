"""Robot descriptions as they ship (example-robot-data), with invented drive data: the UR10
and the Panda with its hand, fingers and mimic joint (tests/data/ur10, tests/data/panda)."""

import json

import numpy as np
import pinocchio as pin

from pathlife.cli.entry import main
from pathlife.problems import Problem, evaluate
from pathlife.problems.motion import load_motion_csv


def test_the_panda_drives_its_seven_arm_joints_and_carries_its_locked_hand(panda, example_robot_data):
    """The fingers are locked, not dropped: the reduced model's mass is the URDF's plus the
    payload, and the arm's gravity torques include the hand and fingers."""
    full = pin.buildModelFromUrdf(str(example_robot_data / "panda_description" / "urdf" / "panda.urdf"))
    assert full.nq == 9
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.n_joints == 7
    mass_kg = sum(inertia.mass for inertia in panda.model.inertias)
    assert np.isclose(mass_kg, sum(inertia.mass for inertia in full.inertias) + 1.0)


def test_the_real_arms_motions_are_feasible(ur10_toml, panda_toml, real_arm_motions, capsys):
    """Every motion the tests bring for the real arms is within the limits as given, and the
    moving-ends segment does move at both ends (what it is there for)."""
    for arm, toml, n_joints in (("ur10", ur10_toml, 6), ("panda", panda_toml, 7)):
        for kind, csv in real_arm_motions[arm].items():
            assert main(["evaluate", "--robot", str(toml), "--motion", str(csv), "--json"]) == 0
            verdict = json.loads(capsys.readouterr().out)
            assert verdict["feasible"], (arm, kind, verdict)
            assert len(verdict["max_torque_ratio"]) == n_joints
        q = np.loadtxt(real_arm_motions[arm]["moving_ends"], delimiter=",", skiprows=1)[:, 1:]
        assert np.abs(q[1] - q[0]).max() > 1e-3 and np.abs(q[-1] - q[-2]).max() > 1e-3


def test_the_locked_panda_has_the_full_models_torques(panda, panda_motion_csv, example_robot_data):
    """An independent check of the reduction: pinocchio's full 9-joint Panda, fingers held at
    0.02 m (zero finger speed and acceleration) and the 1 kg payload appended by hand, gives the
    evaluator's reducer torques on the seven arm joints along the whole 1 kHz trace."""
    full = pin.buildModelFromUrdf(str(example_robot_data / "panda_description" / "urdf" / "panda.urdf"))
    tcp = full.frames[full.getFrameId("panda_hand_tcp")]
    full.appendBodyToJoint(tcp.parentJoint, pin.Inertia(1.0, np.zeros(3), 0.001 * np.eye(3)), tcp.placement)
    data = full.createData()
    problem = Problem(panda, load_motion_csv(panda_motion_csv, panda.n_joints))
    trace = evaluate(problem, problem.original_retiming()).trace
    fingers = np.full(2, 0.02)
    for k in range(0, len(trace.t_s), 10):
        tau = pin.rnea(full, data, np.r_[trace.q_rad[k], fingers], np.r_[trace.qd_rad_s[k], 0.0, 0.0],
                       np.r_[trace.qdd_rad_s2[k], 0.0, 0.0])
        assert np.allclose(tau[:7], trace.tau_out_nm[k], rtol=1e-9, atol=1e-9), k
