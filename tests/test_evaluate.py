import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PPoly

from pathlife.problems import Retiming, evaluate


def test_original_timing_reproduces_the_samples(xz):
    """s = t/T through f gives back the 1 kHz samples the path was built from."""
    evaluation = evaluate(xz, xz.original_retiming(), rate_hz=1000.0)
    q = evaluation.trace.q_rad
    assert q.shape == xz.path.q_knots.shape
    assert np.abs(q - xz.path.q_knots).max() < 1e-9


def test_lives_do_not_depend_on_the_rate(xz):
    slow = evaluate(xz, xz.original_retiming(), rate_hz=1000.0)
    fast = evaluate(xz, xz.original_retiming(), rate_hz=4000.0)
    for joint, life in slow.life_kh.items():
        assert fast.life_kh[joint] == pytest.approx(life, rel=1e-3)
    assert fast.max_torque_ratio == pytest.approx(slow.max_torque_ratio, rel=1e-3)


def test_lives_use_output_torque_and_limits_use_drive_torque(xz):
    e = evaluate(xz, xz.original_retiming())
    tr = e.trace
    reducer = xz.robot.reducers[2]
    damage = np.trapezoid(np.abs(tr.qd_rad_s[:, 2]) * np.abs(tr.tau_out_nm[:, 2]) ** (10 / 3), tr.t_s)
    assert e.life_kh["J3"] == pytest.approx(xz.cycle_time_s * reducer.life_lambda / damage / 1000, rel=1e-9)
    assert e.max_torque_ratio[2] == pytest.approx(np.abs(tr.tau_drv_nm[:, 2]).max() / 382.7, rel=1e-12)
    assert not np.allclose(tr.tau_drv_nm, tr.tau_out_nm)


def test_a_motion_that_ends_early_rests_until_the_cycle_time(xz):
    """Same motion 10 % faster, then a rest: the cycle time stays T and the rest adds no damage."""
    T = xz.cycle_time_s
    fast = Retiming.uniform(0.9 * T)
    e = evaluate(xz, fast)
    assert e.cycle_time_s == pytest.approx(T) and e.motion_time_s == pytest.approx(0.9 * T)
    assert e.trace.t_s[-1] == pytest.approx(T) and e.trace.s[-1] == 1.0
    assert np.all(e.trace.sd[e.trace.t_s > 0.9 * T] == 0.0)


def test_a_motion_without_its_rests_fills_the_cycle_and_wears_less(xz):
    """Rest 0.3 s, the original motion 20 % faster, rest to T: without_rests gives back s = t/T
    (the original), whose lives are longer; a motion with no rest gives None."""
    T = xz.cycle_time_s
    moving = 0.8 * T
    pp = PPoly(np.array([[0.0, 1.0 / moving, 0.0], [0.0, 0.0, 1.0]]), np.array([0.0, 0.3, 0.3 + moving, T]))
    rested = Retiming(pp)
    stretched = rested.without_rests(T)
    assert stretched.duration_s == pytest.approx(T)
    t = np.linspace(0.0, T, 9)
    for got, want in zip(stretched.sample(t), xz.original_retiming().sample(t), strict=False):
        assert got == pytest.approx(want, abs=1e-12)
    assert evaluate(xz, stretched).worst_life_kh > evaluate(xz, rested).worst_life_kh
    assert xz.original_retiming().without_rests(T) is None
    assert Retiming.uniform(0.9 * T).without_rests(T).duration_s == pytest.approx(T)


def test_too_slow_is_flagged(xz):
    e = evaluate(xz, Retiming.uniform(1.1 * xz.cycle_time_s))
    assert not e.feasible and any("longer than the cycle time" in v for v in e.violations)


def test_torque_violation_is_flagged(xz):
    e = evaluate(xz, Retiming.uniform(0.5 * xz.cycle_time_s))
    assert not e.feasible and any("torque" in v for v in e.violations)
    assert max(e.max_torque_ratio) > 1.0


def test_reversal_and_wrong_ends_are_flagged(xz):
    T = xz.cycle_time_s
    # s(t) = t/T + 0.2 sin(4 pi t / T) goes backwards in places; built as a dense cubic PPoly
    t = np.linspace(0, T, 401)
    wobble = CubicSpline(t, t / T + 0.2 * np.sin(4 * np.pi * t / T))
    e = evaluate(xz, Retiming(PPoly(wobble.c, wobble.x)))
    assert any("not monotone" in v for v in e.violations)
    short = Retiming(PPoly(np.array([[0.5 / T], [0.0]]), np.array([0.0, T])))  # stops at s = 0.5
    assert any("instead of 0 to 1" in v for v in evaluate(xz, short).violations)


def test_to_dict_has_the_cli_keys(xz):
    d = evaluate(xz, xz.original_retiming()).to_dict()
    for key in ("cycle_time_s", "life_kh", "worst_life_kh", "worst_joint", "max_torque_ratio",
                "max_speed_ratio", "feasible"):
        assert key in d
    assert set(d["life_kh"]) == {"J1", "J2", "J3"} and len(d["max_torque_ratio"]) == 6


def test_a_joint_the_path_does_not_move_gets_no_coulomb_chatter(xz):
    """M-16iB J4 on the tool-down move: its samples are IK noise; its drive torque is smooth
    (no +-fc between 1 kHz samples) and has no Coulomb term."""
    e = evaluate(xz, xz.original_retiming())
    tr, robot = e.trace, xz.robot
    assert np.all(tr.qd_rad_s[:, 3] == 0.0)
    losses = tr.tau_drv_nm[:, 3] - tr.tau_out_nm[:, 3]
    assert np.abs(losses - robot.reflected_inertia_kgm2[3] * tr.qdd_rad_s2[:, 3]).max() == 0.0
    assert np.abs(np.diff(tr.tau_drv_nm[:, 3])).max() < robot.coulomb_friction_nm[3]   # a flip is 2 fc
