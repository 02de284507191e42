"""Roughness (issue 21): the torque-rate limit in the robot file, the original's peaks as the
controller sees them, and "no rougher than the original" limits built from them."""

from pathlib import Path

import numpy as np
import pytest

from pathlife.models import ModelError, RobotModel
from pathlife.models.errors import ProblemError
from pathlife.problems import evaluate, load_problem
from pathlife.problems.smoothness import limited_to_original, original_roughness, parse_factor
from pathlife.solvers import SOLVERS, SolverOptionError, solve

PLANAR_TOML = Path(__file__).parents[1] / "models" / "planar2" / "planar2.toml"


@pytest.fixture(scope="module")
def planar():
    return load_problem("planar2-swing")


def _toml_with(tmp_path, extra: str) -> Path:
    """planar2's TOML with `extra` lines added to its first [[joint]] table."""
    text = PLANAR_TOML.read_text().replace('urdf = "planar2.urdf"', f'urdf = "{PLANAR_TOML.with_name("planar2.urdf")}"')
    text = text.replace('viscous_friction_nm_s_per_rad = 8.0', 'viscous_friction_nm_s_per_rad = 8.0\n' + extra, 1)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


# --- the robot file -------------------------------------------------------------------------
def test_the_toml_reads_a_torque_rate_limit(tmp_path):
    robot = RobotModel.from_toml(_toml_with(tmp_path, "torque_rate_max_nm_s = 9000.0"))
    assert robot.torque_rate_max_nm_s.tolist() == [9000.0, np.inf]
    assert robot.has_torque_rate_limits
    assert not RobotModel.from_toml(PLANAR_TOML).has_torque_rate_limits


def test_a_bad_torque_rate_limit_names_the_field_and_its_unit(tmp_path):
    with pytest.raises(ModelError, match=r"torque_rate_max_nm_s.*> 0.*N m/s"):
        RobotModel.from_toml(_toml_with(tmp_path, "torque_rate_max_nm_s = 0.0"))
    with pytest.raises(ModelError, match=r"torque_rate_max_nm_s: give 2 values"):
        RobotModel.from_toml(PLANAR_TOML).with_limits(torque_rate_max_nm_s=[1.0])


# --- the original's peaks -------------------------------------------------------------------
def test_the_original_peak_jerk_is_the_paths_third_derivative(planar):
    """On s = t / T the jerk is f'''(s) / T^3 exactly: the 1 kHz differences must match it."""
    T = planar.original_cycle_time_s
    exact = np.abs(planar.path.d3q_ds3(np.linspace(0.0, 1.0, 20001))).max(axis=0) / T ** 3
    peaks = original_roughness(planar).peak_jerk_rad_s3
    assert peaks == pytest.approx(exact, rel=1e-2)


def test_the_original_torque_rate_is_the_difference_of_its_torques(planar):
    """Peak drive-torque rate without the Coulomb term (it steps by fc where a joint starts,
    whatever the timing), from RNEA at neighbouring instants, computed here directly."""
    T, dt = planar.original_cycle_time_s, 1e-3
    t = np.linspace(0.0, T, int(round(T / dt)) + 1)
    s, sd = t / T, np.full(t.shape, 1.0 / T)
    q, d1, d2 = planar.path.q(s), planar.path.dq_ds(s), planar.path.d2q_ds2(s)
    qd, qdd = d1 * sd[:, None], d2 * sd[:, None] ** 2
    tau = planar.robot.tau_out(q, qd, qdd) + planar.robot.reflected_inertia_kgm2 * qdd \
        + planar.robot.viscous_friction_nm_s_per_rad * qd
    rough = original_roughness(planar)
    assert rough.peak_torque_rate_nm_s == pytest.approx(np.abs(np.diff(tau, axis=0)).max(axis=0) / dt, rel=1e-6)
    assert rough.max_torque_step_nm == pytest.approx(rough.peak_torque_rate_nm_s * dt, rel=1e-6)
    assert original_roughness(planar, 4000.0).max_torque_step_nm == pytest.approx(rough.max_torque_step_nm / 4,
                                                                                   rel=2e-2)


# --- limits built from them -----------------------------------------------------------------
def test_limits_at_the_originals_peaks_leave_it_just_feasible(planar):
    rough = original_roughness(planar)
    limited = limited_to_original(planar, jerk_factor=1.0, torque_rate_factor=1.0)
    assert limited.robot.jerk_max_rad_s3 == pytest.approx(rough.peak_jerk_rad_s3, rel=1e-12)
    assert limited.robot.torque_rate_max_nm_s == pytest.approx(rough.peak_torque_rate_nm_s, rel=1e-12)
    assert limited.cycle_time_s == planar.cycle_time_s and limited.name == planar.name
    e = evaluate(limited, limited.original_retiming())
    assert e.feasible and max(e.max_jerk_ratio) == pytest.approx(1.0, rel=1e-9)
    assert max(e.max_torque_rate_ratio) == pytest.approx(1.0, rel=1e-9)


def test_a_torque_rate_below_the_originals_is_a_violation_naming_the_joint(planar):
    half = limited_to_original(planar, torque_rate_factor=0.5)
    assert not half.robot.has_jerk_limits
    e = evaluate(half, half.original_retiming())
    assert any(v.startswith("J1 torque rate at 2.0000") for v in e.violations)
    assert any(v.startswith("J2 torque rate at 2.0000") for v in e.violations)


def test_a_tighter_limit_in_the_robot_file_is_kept(planar):
    peak = original_roughness(planar).peak_jerk_rad_s3
    tight = planar.with_limits(jerk_max_rad_s3=[0.5 * peak[0], None])
    limited = limited_to_original(tight, jerk_factor=2.0)
    assert limited.robot.jerk_max_rad_s3 == pytest.approx([0.5 * peak[0], 2.0 * peak[1]], rel=1e-12)


def test_a_joint_the_path_does_not_move_gets_no_jerk_limit(xz):
    still = np.abs(xz.path.dq_ds(np.linspace(0.0, 1.0, 2001))).max(axis=0) == 0.0
    assert still.any()
    limited = limited_to_original(xz, jerk_factor=1.0)
    assert np.isinf(limited.robot.jerk_max_rad_s3[still]).all()
    assert np.isfinite(limited.robot.jerk_max_rad_s3[~still]).all()


@pytest.mark.parametrize("text, factor", [("original", 1.0), ("2x", 2.0), ("0.5x", 0.5), (" 1.5 x ", 1.5),
                                          ("1e1x", 10.0)])
def test_factors_read_as_written(text, factor):
    assert parse_factor(text, "--jerk-limit") == factor


@pytest.mark.parametrize("text", ["2", "x", "-1x", "0x", "twice", "infx", "", None, 2.0])
def test_a_bad_factor_names_the_option(text):
    with pytest.raises(ProblemError, match=r"^--jerk-limit: give 'original' or a factor"):
        parse_factor(text, "--jerk-limit")


def test_a_bad_factor_argument_is_refused(planar):
    with pytest.raises(ProblemError, match="jerk_max_rad_s3: the factor"):
        limited_to_original(planar, jerk_factor=0.0)


def test_a_back_end_that_cannot_impose_torque_rate_limits_refuses_them(planar):
    limited = limited_to_original(planar, torque_rate_factor=2.0)
    for name, cls in SOLVERS.items():
        if not cls.imposes_torque_rate_limits:
            with pytest.raises(SolverOptionError, match=rf"solver '{name}' cannot impose the robot's torque-rate"):
                solve(limited, name, 10)
