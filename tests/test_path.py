import numpy as np
import pytest

from pathlife.models import ProblemError
from pathlife.problems import JointPath


def _quintic_motion(n=201, duration=2.0):
    t = np.linspace(0.0, duration, n)
    x = t / duration
    blend = 10 * x**3 - 15 * x**4 + 6 * x**5  # rest to rest
    q = np.outer(blend, [1.0, -0.5]) + [0.1, 0.2]
    return t, q


def test_interpolates_the_samples_and_keeps_the_duration():
    t, q = _quintic_motion()
    path = JointPath.from_samples(t, q)
    assert path.original_duration_s == pytest.approx(2.0)
    assert path.q(t / 2.0) == pytest.approx(q, abs=1e-12)


def test_derivatives_follow_the_chain_rule_of_the_original():
    """f(s) = q_o(sT): f' = T qd_o, f'' = T^2 qdd_o, f''' = T^3 q'''_o (exact for a quintic)."""
    t, q = _quintic_motion()
    path = JointPath.from_samples(t, q)
    x = np.linspace(0.05, 0.95, 7)
    dq_dx = (30 * x**2 - 60 * x**3 + 30 * x**4)[:, None] * [1.0, -0.5]
    d3q_dx3 = (60 - 360 * x + 360 * x**2)[:, None] * [1.0, -0.5]
    assert path.dq_ds(x) == pytest.approx(dq_dx, rel=1e-6, abs=1e-8)
    assert path.d3q_ds3(x) == pytest.approx(d3q_dx3, rel=1e-4, abs=1e-6)


def test_rest_ends_are_detected_and_exact():
    t, q = _quintic_motion()
    path = JointPath.from_samples(t, q)
    assert path.starts_at_rest and path.ends_at_rest
    assert np.abs(path.dq_ds(np.array([0.0, 1.0]))).max() == pytest.approx(0.0, abs=1e-12)
    assert np.abs(path.d2q_ds2(np.array([0.0, 1.0]))).max() < 1e-9  # peak |f"| is 5.8


@pytest.mark.parametrize("rate_hz", [50, 250, 1000])
def test_an_end_that_leaves_rest_accelerating_is_at_rest_at_any_sampling_rate(rate_hz):
    """A trapezoidal profile leaves and reaches rest with its full acceleration: its first
    interval's mean speed is a / 2 per sample period, above 1e-3 of the peak at every rate
    here, and it counted as a moving end. The cubic through the end samples is exact there."""
    accel_s, cruise_s = 0.3, 0.4
    duration = 2 * accel_s + cruise_s
    t = np.linspace(0.0, duration, int(round(duration * rate_hz)) + 1)
    v = np.clip(np.minimum(t, t[-1] - t) / accel_s, 0.0, 1.0)
    q = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    path = JointPath.from_samples(t, np.stack([q, -0.5 * q], axis=1))
    assert path.starts_at_rest and path.ends_at_rest
    assert np.abs(path.dq_ds(np.array([0.0, 1.0]))).max() == pytest.approx(0.0, abs=1e-12)


def test_a_slow_moving_end_in_noisy_samples_stays_moving():
    """An end still moving at 0.5 % of the peak speed, with sample noise: neither the end
    interval's mean speed nor the cubic's speed passes it for rest."""
    t = np.linspace(0.0, 1.0, 251)
    q = 0.005 * t + 0.5 * (1.0 - np.cos(np.pi * t)) / np.pi * 2.0
    q = q + 1e-9 * np.random.default_rng(0).standard_normal(t.size)
    path = JointPath.from_samples(t, np.stack([q, 0.3 * q], axis=1))
    assert not path.starts_at_rest


def test_moving_ends_are_free():
    t = np.linspace(0, 1, 50)
    path = JointPath.from_samples(t, np.stack([t, t**2], axis=1))
    assert not path.starts_at_rest and not path.ends_at_rest
    assert path.dq_ds(np.array([0.0, 1.0])) == pytest.approx(np.array([[1.0, 0.0], [1.0, 2.0]]), abs=1e-9)


@pytest.mark.parametrize("edit, message", [
    (lambda t, q: (t, np.where(np.arange(len(t))[:, None] == 7, np.nan, q)), "NaN or inf at sample 7"),
    (lambda t, q: (np.where(np.arange(len(t)) == 9, t[8], t), q), "not strictly increasing at sample 9"),
    (lambda t, q: (t[:4], q[:4]), "at least 6"),
    (lambda t, q: (t, q[:-1]), "shape"),
])
def test_bad_samples_are_refused_with_the_reason(edit, message):
    t, q = _quintic_motion()
    with pytest.raises(ProblemError, match=message):
        JointPath.from_samples(*edit(t, q))


def test_a_joint_the_samples_barely_move_is_snapped_constant(rng):
    """IK noise of 1e-10 rad on a joint that does not move: its samples become exactly constant,
    so f' = 0 and its Coulomb sign is 0 everywhere; the moving joint keeps its samples."""
    t, q = _quintic_motion()
    q = np.column_stack([q[:, 0], 0.3 + 1e-10 * rng.standard_normal(t.size)])
    path = JointPath.from_samples(t, q)
    assert np.ptp(path.q_knots[:, 1]) == 0.0 and path.q_knots[0, 1] == pytest.approx(0.3, abs=1e-9)
    assert np.array_equal(path.q_knots[:, 0], q[:, 0])
    s = np.linspace(0.0, 1.0, 1001)
    assert np.all(path.dq_ds(s)[:, 1] == 0.0) and np.all(path.coulomb_sign(s)[:, 1] == 0.0)
    assert np.all(path.coulomb_sign(s[20:-20])[:, 0] == 1.0)


def test_a_small_real_motion_is_not_snapped():
    """A joint that moves 1e-4 of the largest joint's travel is a motion, not noise."""
    t, q = _quintic_motion()
    q = np.column_stack([q[:, 0], 0.3 + 1e-4 * (q[:, 0] - q[0, 0])])
    path = JointPath.from_samples(t, q)
    assert np.ptp(path.q_knots[:, 1]) > 0.0
    assert np.all(path.coulomb_sign(np.linspace(0.01, 0.99, 99))[:, 1] == 1.0)


def test_the_coulomb_sign_is_zero_where_a_moving_joint_stands_still():
    """Joint 2 moves in the first half and stands still (to spline precision) in the second."""
    t = np.linspace(0.0, 2.0, 401)
    x = np.clip(t / 1.0, 0.0, 1.0)
    q2 = 10 * x**3 - 15 * x**4 + 6 * x**5
    q = np.column_stack([t / 2.0, q2])
    path = JointPath.from_samples(t, q, ends="free")
    still = np.linspace(0.7, 0.95, 50)
    assert np.all(path.coulomb_sign(still)[:, 1] == 0.0)
    assert np.all(path.coulomb_sign(np.linspace(0.05, 0.45, 50))[:, 1] == 1.0)
