import numpy as np
import pytest

from pathlife.models import ProblemError
from pathlife.problems import JointPath, Problem
from pathlife.problems.path import STILL_SHARE


def _direct(robot, path, s, sd, sdd):
    """Reference: pinocchio RNEA on q = f(s), qd = f' sd, qdd = f'' sd^2 + f' sdd; a joint the
    path holds still there (JointPath.coulomb_sign = 0) has no friction, as in the evaluator."""
    q, d1, d2 = path.q(s), path.dq_ds(s), path.d2q_ds2(s)
    qd, qdd = d1 * sd[:, None], d2 * sd[:, None] ** 2 + d1 * sdd[:, None]
    tau_out = robot.tau_out(q, qd, qdd)
    return tau_out, tau_out + robot.drive_losses_nm(np.where(path.coulomb_sign(s) == 0.0, 0.0, qd), qdd)


def test_projected_dynamics_match_direct_rnea(xz, rng):
    """At 500 random (s, sd, sdd) the splined coefficients reproduce RNEA to 1e-6 of the torque
    limit. (Pointwise relative error is undefined where a torque crosses zero, so the error is
    measured against the limit; the default 16001-node spline measured 2.4e-7.)"""
    n = 500
    s = rng.uniform(0, 1, n)
    sd = rng.uniform(0, xz.path_speed_max, n)
    sdd = rng.uniform(-3, 3, n)
    ref_out, ref_drv = _direct(xz.robot, xz.path, s, sd, sdd)
    coeff = xz.dynamics.at(s)
    limit = xz.robot.torque_max_nm
    assert np.all(np.abs(coeff.tau_out(sd, sdd) - ref_out).max(axis=0) / limit < 1e-6)
    assert np.all(np.abs(coeff.tau_drv(sd, sdd) - ref_drv).max(axis=0) / limit < 1e-6)


def test_without_drive_losses_projected_torques_coincide(xz, rng):
    bare = Problem(xz.robot.without_drive_losses(), xz.path, dynamics_nodes=2001)
    s, sd, sdd = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50), rng.uniform(-1, 1, 50)
    coeff = bare.dynamics.at(s)
    assert np.array_equal(coeff.tau_drv(sd, sdd), coeff.tau_out(sd, sdd))


def test_coulomb_sign_is_exact_at_a_reversal(xz):
    """The Coulomb term flips with sign(f'(s)), read from the path, never smoothed; it is 0 only
    where the path holds the joint still (|f'| within STILL_SHARE of its peak: near the rest ends
    and on J4, which the path does not move)."""
    s = np.linspace(0, 1, 20001)
    d1 = xz.path.dq_ds(s)
    coeff = xz.dynamics.at(s)
    still = np.abs(d1) <= STILL_SHARE * np.abs(d1).max(axis=0)
    assert np.array_equal(coeff.coulomb_nm, xz.robot.coulomb_friction_nm * np.where(still, 0.0, np.sign(d1)))
    assert np.all(still[:, 3]) and not np.any(still[100:-100, :3])


def test_replace_shares_dynamics_and_validates(xz):
    faster = xz.replace(cycle_time_s=0.9 * xz.cycle_time_s)
    assert faster.dynamics is xz.dynamics and faster.cycle_time_s == pytest.approx(0.9 * xz.cycle_time_s)
    with pytest.raises(ProblemError, match="cannot change"):
        xz.replace(robot=None)


@pytest.mark.parametrize("kwargs, message", [
    (dict(cycle_time_s=-1.0), "positive number of seconds"),
    (dict(cycle_time_s=float("nan")), "positive number of seconds"),
    (dict(objective="mean"), "objective must be one of"),
    (dict(life_joints=(3,)), "no reducer data"),
    (dict(path_speed_cap=0.5), "kappa"),
])
def test_bad_problem_input_is_refused(xz, kwargs, message):
    with pytest.raises(ProblemError, match=message):
        xz.replace(**kwargs)


def test_joint_count_and_joint_limits_are_checked(m16ib):
    t = np.linspace(0, 1, 20)
    with pytest.raises(ProblemError, match="2 joints .* 6"):
        Problem(m16ib, JointPath.from_samples(t, 0.1 * np.outer(t, [1.0, 1.0])))
    q = np.zeros((20, 6))
    q[:, 1] = np.linspace(0, 3.0, 20)  # joint_2 upper limit is 2.7925 rad
    with pytest.raises(ProblemError, match="joint limits of joint_2"):
        Problem(m16ib, JointPath.from_samples(t, q))


def test_a_path_on_which_no_life_joint_moves_is_refused(m16ib):
    t = np.linspace(0, 1, 20)
    q = np.zeros((20, 6))
    q[:, 4] = np.linspace(-1.5, -1.0, 20)  # only the wrist (no reducer data) moves
    with pytest.raises(ProblemError, match="none of the life joints"):
        Problem(m16ib, JointPath.from_samples(t, q))
