"""Property tests over generated problems (hypothesis): random 2-6 joint arms, rest-to-rest
paths, limits and cycle times. No crash; every success passes the 1 kHz evaluator; at the
original cycle time or longer a success never shortens the worst life; two runs are identical."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from pathlife.models import RobotModel
from pathlife.models.reducer import Reducer
from pathlife.models.robot import RPM_TO_RAD_S, JointDrive
from pathlife.problems import JointPath, Problem, evaluate
from pathlife.solvers import solve

#: Fewer projected-dynamics nodes than the default: the generated paths are smooth and short.
DYNAMICS_NODES = 2001


def arm_urdf(lengths_m, masses_kg, axes) -> str:
    """A serial arm of revolute joints about the given axes ('y' or 'z'), links along x."""
    parts = ['<robot name="generated">', '<link name="base"/>']
    parent = "base"
    for i, (length, mass, axis) in enumerate(zip(lengths_m, masses_kg, axes, strict=False)):
        inertia = mass * length ** 2 / 12 + 1e-4
        parts += [f'<link name="l{i}"><inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>'
                  f'<inertia ixx="1e-4" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial></link>',
                  f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>'
                  f'<origin xyz="{lengths_m[i - 1] if i else 0} 0 0"/><axis xyz="0 {1 if axis == "y" else 0} '
                  f'{1 if axis == "z" else 0}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>']
        parent = f"l{i}"
    parts += ['<link name="tool"/>', f'<joint name="tool_joint" type="fixed"><parent link="{parent}"/>'
              f'<child link="tool"/><origin xyz="{lengths_m[-1]} 0 0"/></joint>', '</robot>']
    return "".join(parts)


@st.composite
def problems(draw):
    n = draw(st.integers(2, 6))
    lengths = draw(st.lists(st.floats(0.1, 0.6), min_size=n, max_size=n))
    masses = draw(st.lists(st.floats(0.5, 10.0), min_size=n, max_size=n))
    axes = draw(st.lists(st.sampled_from("yz"), min_size=n, max_size=n))
    q0 = np.array(draw(st.lists(st.floats(-1.2, 1.2), min_size=n, max_size=n)))
    dq = np.array(draw(st.lists(st.floats(0.05, 1.5), min_size=n, max_size=n)))
    dq *= np.where(draw(st.lists(st.booleans(), min_size=n, max_size=n)), 1.0, -1.0)
    duration = draw(st.floats(0.6, 2.0))
    torque_margin = np.array(draw(st.lists(st.floats(1.05, 2.5), min_size=n, max_size=n)))
    speed_margin = np.array(draw(st.lists(st.floats(1.05, 2.5), min_size=n, max_size=n)))
    cycle_factor = draw(st.floats(0.85, 1.3))
    model = pin.buildModelFromXML(arm_urdf(lengths, masses, axes))
    t = np.linspace(0.0, duration, int(duration * 200) + 1)
    u = t / duration
    q = q0 + np.outer(10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5, np.clip(q0 + dq, -2.5, 2.5) - q0)
    path = JointPath.from_samples(t, q, ends="rest")
    # limits from the original motion's own peaks, so that the original is feasible
    probe = RobotModel(model.copy(), [JointDrive(f"j{i}", 1e9, 1e9, 1.0, 0.0, 0.0, 0.0) for i in range(n)], "tool")
    qd = path.dq_ds(u) / duration
    qdd = path.d2q_ds2(u) / duration ** 2
    fc, fv = 0.02, 0.01
    peak_torque = np.abs(probe.tau_out(q, qd, qdd)).max(axis=0) + 1.0
    peak_speed = np.abs(qd).max(axis=0) + 1e-3
    drives = []
    for i in range(n):
        torque_max = float(peak_torque[i] * torque_margin[i] * (1 + fc + fv))
        speed_max = float(peak_speed[i] * speed_margin[i])
        drives.append(JointDrive(f"j{i}", torque_max, speed_max / RPM_TO_RAD_S * 50.0, 50.0, 0.0, fc * torque_max,
                                 fv * torque_max / speed_max, reducer=Reducer(
                                     life_lambda=6000.0 * math.pi / 2 * (0.5 * torque_max) ** (10 / 3),
                                     life_exponent=10 / 3)))
    robot = RobotModel(model, drives, "tool", f"generated {n}-joint arm")
    problem = Problem(robot, path, dynamics_nodes=DYNAMICS_NODES, name="generated")
    return problem.replace(cycle_time_s=cycle_factor * problem.original_cycle_time_s)


@pytest.mark.slow
@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(), solver=st.sampled_from(["convex", "dp"]))
def test_generated_problems(problem, solver):
    original = evaluate(problem.replace(cycle_time_s=problem.original_cycle_time_s), problem.original_retiming())
    assert original.feasible, original.violations   # the limits were drawn above the original's peaks
    options = {"levels": 20} if solver == "dp" else {}
    first = solve(problem, solver, K=20, **options)
    event(f"{solver}: {first.status.value}")
    if not first.success:
        return  # a status, not a crash: INFEASIBLE below T_min, or a stated failure
    evaluation = evaluate(problem, first.retiming)
    assert evaluation.feasible, (solver, first.message, evaluation.violations)
    if problem.cycle_time_s >= problem.original_cycle_time_s:
        assert evaluation.worst_life_kh >= original.worst_life_kh * (1 - 1e-9), (solver, first.message)
    second = solve(problem, solver, K=20, **options)
    t = np.linspace(0.0, problem.cycle_time_s, 101)
    assert second.status is first.status
    assert np.array_equal(second.retiming.sample(t)[0], first.retiming.sample(t)[0])
