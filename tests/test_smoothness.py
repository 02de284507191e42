"""Roughness (issue 21): the torque-rate limit in the robot file, the original's peaks as the
controller sees them, and "no rougher than the original" limits built from them."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_joint_limits import _toml_with

import pathlife.problems.source as source
from pathlife.batch.jobs import JobError, load_jobs
from pathlife.batch.run import execute_job
from pathlife.bench.smoothness import run_smoothness, write_smoothness
from pathlife.cli.entry import main
from pathlife.models import ModelError, RobotModel
from pathlife.models.errors import ProblemError
from pathlife.problems import evaluate
from pathlife.problems.smoothness import limited_to_original, original_roughness, parse_factor, roughness_factors
from pathlife.problems.source import problem_from_source
from pathlife.solvers import SOLVERS, SolverOptionError, solve

PLANAR_TOML = Path(__file__).parents[1] / "models" / "planar2" / "planar2.toml"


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


def test_a_moving_end_at_the_peak_keeps_the_original_within_its_own_limits(planar):
    """A segment that starts moving with its largest torque rate at the start: the 1 kHz
    differences stop half a sample short of it, so a limit of 1x their peak was broken by the
    original itself at its pinned start, and every back-end failed (an xArm7 sine segment). The
    limit takes the exact value at a moving end: the original meets it on the s grid there, and
    convex re-times the segment feasibly at 1 kHz."""
    from pathlife.problems.path import JointPath
    from pathlife.problems.problem import Problem
    from pathlife.problems.s_grid import SGrid
    from pathlife.problems.smoothness import moving_end_rates
    T = 1.2
    t = np.linspace(0.0, T, 241)
    phase = 0.25 * np.pi * t / T   # q = c + A sin(phase): moving at both ends, the peak jerk at t = 0
    q = np.column_stack([-0.6 + 0.8 * np.sin(phase), 1.2 - 0.7 * np.sin(phase)])
    segment = Problem(planar.robot, JointPath.from_samples(t, q), name="planar2 segment")
    assert not segment.path.starts_at_rest and not segment.path.ends_at_rest
    differences = original_roughness(segment)
    assert np.any(moving_end_rates(segment)[1] > differences.peak_torque_rate_nm_s)   # they miss it

    def original_ratio(problem):
        grid = SGrid(problem, 40, 3, "linear")
        return grid.limit_ratios(grid.regular_points(), grid.original_b(), np.zeros(grid.n_nodes)).max()
    from_differences = segment.with_limits(jerk_max_rad_s3=list(differences.peak_jerk_rad_s3),
                                           torque_rate_max_nm_s=list(differences.peak_torque_rate_nm_s))
    assert original_ratio(from_differences) > 1.0 + 1e-4
    limited = limited_to_original(segment, jerk_factor=1.0, torque_rate_factor=1.0)
    assert original_ratio(limited) <= 1.0 + 1e-6
    solution = solve(limited, "convex", K=40)
    assert solution.success and solution.evaluate().feasible, solution.message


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
    with pytest.raises(ProblemError, match=r"^--jerk-limit: give 'original' or a factor > 0 "):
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


# --- the command line and the batch jobs ------------------------------------------------------
def test_solve_no_rougher_than_twice_the_original_at_500_hz(tmp_path, capsys):
    """--jerk-limit 2x at --export-rate-hz 500: the verdict, taken at 500 Hz, keeps every joint's
    peak jerk within 2x the original's there; the CSV is named for its rate and carries qddd,
    the very differences the verdict judged."""
    code = main(["solve", "--problem", "planar2-swing", "--solver", "sqp-sparse", "--K", "20", "--jerk-limit", "2x",
                 "--export-rate-hz", "500", "--json", "--out", str(tmp_path)])
    record = json.loads(capsys.readouterr().out)
    assert code == 0, record["message"]
    verdict = record["optimized"]
    assert verdict["rate_hz"] == 500.0 and record["original"]["rate_hz"] == 500.0 and verdict["feasible"]
    assert max(verdict["jerk_vs_original"]) <= 2.0 * (1 + 1e-3)
    assert max(verdict["torque_rate_vs_original"]) <= 2.0 * (1 + 1e-3)
    assert max(verdict["max_jerk_ratio"]) <= 1 + 1e-3
    assert record["original"]["jerk_vs_original"] == [1.0, 1.0]
    assert (tmp_path / "trajectory_500hz.csv").exists() and not (tmp_path / "trajectory_1khz.csv").exists()
    frame = pd.read_csv(tmp_path / "trajectory_500hz.csv")
    assert frame["t_s"].diff().iloc[1:].max() <= 1 / 500 + 1e-12
    for j in (1, 2):
        qdd, qddd = frame[f"qdd{j}_rad_s2"].to_numpy(), frame[f"qddd{j}_rad_s3"].to_numpy()
        assert qddd[:-1] == pytest.approx(np.diff(qdd) / np.diff(frame["t_s"].to_numpy()), rel=1e-9, abs=1e-9)
        assert np.abs(qddd).max() == pytest.approx(verdict["peak_jerk_rad_s3"][j - 1], rel=1e-12)


@pytest.mark.parametrize("flag, value", [("--jerk-limit", "twice"), ("--torque-rate-limit", "0x")])
def test_a_bad_roughness_setting_exits_2_with_one_line(flag, value, capsys):
    assert main(["solve", "--problem", "planar2-swing", flag, value]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err


def test_a_bad_export_rate_exits_2_naming_the_option(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["solve", "--problem", "planar2-swing", "--export-rate-hz", "0"])
    assert stop.value.code == 2 and "--export-rate-hz" in capsys.readouterr().err.splitlines()[-1]


def test_a_batch_job_asks_for_the_originals_roughness(tmp_path, monkeypatch):
    """The job's fields reach limited_to_original as factors (seen by a stand-in that returns
    the problem as it is, so that the job runs through), and a bad one stops the loading."""
    jobs = tmp_path / "jobs.toml"
    jobs.write_text("[[job]]\nname = 'j'\nproblem = 'planar2-swing'\nK = 10\njerk_limit = 'original'\n"
                    "torque_rate_limit = '1.5x'\n")
    job, = load_jobs(jobs, tmp_path / "out")
    asked = []
    monkeypatch.setattr(source, "limited_to_original", lambda problem, **factors: asked.append(factors) or problem)
    assert execute_job(job)["status"] == "optimal"
    assert asked == [{"jerk_factor": 1.0, "torque_rate_factor": 1.5, "rate_hz": 1000.0}]
    jobs.write_text("[[job]]\nname = 'j'\nproblem = 'planar2-swing'\njerk_limit = '2'\n")
    with pytest.raises(JobError, match=r"job #1 \('j'\): jerk_limit: give 'original' or a factor"):
        load_jobs(jobs, tmp_path / "out")


def test_a_jerk_limit_caps_the_torque_rate_at_the_same_multiple_unless_told(planar):
    """No rougher than the original is one promise about the jerk and the drive-torque rate:
    --jerk-limit alone sets both; --torque-rate-limit gives the rate its own factor or none."""
    peaks = original_roughness(planar)
    limited = problem_from_source(problem="planar2-swing", jerk_limit="2x", limit_rate_hz=1000.0)
    assert limited.robot.jerk_max_rad_s3 == pytest.approx(2.0 * peaks.peak_jerk_rad_s3, rel=1e-12)
    assert limited.robot.torque_rate_max_nm_s == pytest.approx(2.0 * peaks.peak_torque_rate_nm_s, rel=1e-12)
    own = problem_from_source(problem="planar2-swing", jerk_limit="2x", torque_rate_limit="3x")
    assert own.robot.torque_rate_max_nm_s == pytest.approx(3.0 * peaks.peak_torque_rate_nm_s, rel=1e-12)
    jerk_only = problem_from_source(problem="planar2-swing", jerk_limit="original", torque_rate_limit="none")
    assert jerk_only.robot.has_jerk_limits and not jerk_only.robot.has_torque_rate_limits
    rate_only = problem_from_source(problem="planar2-swing", torque_rate_limit="original")
    assert rate_only.robot.has_torque_rate_limits and not rate_only.robot.has_jerk_limits


def test_none_is_a_torque_rate_setting_only():
    assert roughness_factors(None, "none") == (None, None)
    with pytest.raises(ProblemError, match=r"^--jerk-limit: give 'original' or a factor > 0 "):
        roughness_factors("none", None)


@pytest.mark.slow
def test_no_rougher_than_the_original_with_the_default_back_end(capsys):
    """Issue 21's test: `pathlife solve --problem m16ib-xz --jerk-limit original` succeeds with the
    default back-end, every joint's peak jerk within 1.001 of the original's, and no torque step
    between the 1 kHz samples larger than the original's largest."""
    code = main(["solve", "--problem", "m16ib-xz", "--jerk-limit", "original", "--json"])
    record = json.loads(capsys.readouterr().out)
    assert code == 0 and record["solver"] == "convex", record["message"]
    verdict, original = record["optimized"], record["original"]
    assert verdict["feasible"] and verdict["rate_hz"] == 1000.0
    assert max(r for r in verdict["jerk_vs_original"] if r is not None) <= 1.001
    assert max(verdict["max_torque_step_nm"]) <= max(original["max_torque_step_nm"])
    assert max(r for r in verdict["torque_step_vs_original"] if r is not None) <= 1.001


# --- the price of smoothness, on a tiny sweep ------------------------------------------------------
def test_the_smoothness_report_on_a_tiny_sweep(tmp_path):
    """K = 10 on planar2-swing, no limit and 2x: a back-end that cannot impose jerk limits is a
    skipped row with its reason; the others keep the jerk within 2x the original's."""
    run = run_smoothness(["planar2-swing", "not-embedded"], ["convex", "sqp-sparse", "dp"], K=10, factors=(None, 2.0))
    written = write_smoothness(tmp_path, run)
    assert {p.name for p in written} == {"smoothness.md", "smoothness.csv", "smoothness_convex_planar2-swing.png",
                                         "smoothness_sqp-sparse_planar2-swing.png"}
    rows = pd.read_csv(tmp_path / "smoothness.csv")
    assert list(rows["solver"]) == ["original", "convex", "sqp-sparse", "convex", "sqp-sparse"]
    text = (tmp_path / "smoothness.md").read_text()
    for row in rows[rows["jerk_limit"] == "2x"].to_dict("records"):
        if SOLVERS[row["solver"]].imposes_jerk_limits:
            assert row["status"] == "optimal" and row["feasible"] and row["jerk_vs_original"] <= 2.0 * (1 + 1e-3)
            assert row["torque_rate_vs_original"] <= 2.0 * (1 + 1e-3)
        else:
            assert row["status"] == "skipped" and "cannot impose" in row["message"] and row["message"] in text
    unlimited = rows[rows["jerk_limit"] == "none"]
    assert unlimited["feasible"].all() and (unlimited["gain"] > 0).all()
    assert run_smoothness(["planar2-swing"], ["dp"]) is None and write_smoothness(tmp_path, None) == []


# --- the samples' digits ----------------------------------------------------------------------
def _motion_csv(folder: Path, name: str, t: np.ndarray, q: np.ndarray, digits_format: str) -> Path:
    path = folder / f"{name}_{digits_format.strip('%.')}.csv"
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header="t,q1,q2", comments="", fmt=digits_format)
    return path


def _quintic_samples(noise_rad: float = 0.0, still_second: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """A rest-to-rest quintic spline through three waypoints of planar2's joints, over 2 s at
    500 Hz (a new user's planner output), with Gaussian noise of noise_rad; with still_second
    the second joint only wanders by a few 1e-9 rad, as IK noise does."""
    from scipy.interpolate import make_interp_spline
    zero = np.zeros(2)
    spline = make_interp_spline([0.0, 0.9, 2.0], [[0.0, 0.0], [0.25, -0.2], [0.4, 0.1]], k=5,
                                bc_type=([(1, zero), (2, zero)], [(1, zero), (2, zero)]))
    t = np.linspace(0.0, 2.0, 1001)
    rng = np.random.default_rng(7)
    q = spline(t) + noise_rad * rng.standard_normal((t.size, 2))
    if still_second:
        q[:, 1] = 0.1 + 4e-9 * rng.standard_normal(t.size)
    return t, q


def _quintic_coefficients(qa, va, qb, vb, T) -> np.ndarray:
    """Per joint (columns), the coefficients c0..c5 of the quintic in tau from (qa, va, 0 accel)
    to (qb, vb, 0 accel) over T."""
    A = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, T, T ** 2, T ** 3, T ** 4, T ** 5], [0, 1, 2 * T, 3 * T ** 2, 4 * T ** 3, 5 * T ** 4],
                  [0, 0, 2, 6 * T, 12 * T ** 2, 20 * T ** 3]])
    return np.linalg.solve(A, np.array([qa, va, np.zeros_like(qa), qb, vb, np.zeros_like(qa)]))


def _via_motion(via_s: float = 1.0, derivative: int = 0):
    """Two quintics joined at a via point passed at speed with no acceleration at t = via_s
    (2 s at 500 Hz, planar2's joints), where the jerk jumps: (t, q) of the samples, or with
    derivative = 3 the exact jerk as a function of t."""
    q0, qv, q1, zero = np.array([0.0, 0.0]), np.array([0.2, -0.1]), np.array([0.4, 0.1]), np.zeros(2)
    v = (q1 - q0) / 2.0
    pieces = (_quintic_coefficients(q0, zero, qv, v, via_s), _quintic_coefficients(qv, v, q1, zero, 2.0 - via_s))

    def value(t):
        first = t <= via_s
        local = np.where(first, t, t - via_s)
        polyval, polyder = np.polynomial.polynomial.polyval, np.polynomial.polynomial.polyder
        return np.column_stack([np.where(first, polyval(local, polyder(pieces[0][:, j], derivative)),
                                         polyval(local, polyder(pieces[1][:, j], derivative))) for j in range(2)])
    if derivative:
        return value
    t = np.linspace(0.0, 2.0, 1001)
    return t, value(t)


def _planar_problem(folder: Path, name: str, samples, digits_format: str):
    from pathlife.problems.source import named_problem
    return named_problem(robot=str(PLANAR_TOML), motion=str(_motion_csv(folder, name, *samples, digits_format)))


def test_rounded_samples_get_a_path_within_their_last_digit(tmp_path):
    """The same quintics written with all their digits and with 9 decimals (5e-10 rad): the
    first's spline is the interpolant, with a jerk smooth across every sample interval; the
    second's interpolant zigzags (JointPath.jerk_jitter above JERK_JITTER_SHARE), so its path
    is the rounding fit: within one unit of every sample, exactly at rest at its ends, its jerk
    smooth and within a thousandth of the full-precision path's."""
    from pathlife.problems.path import JERK_JITTER_SHARE
    from pathlife.problems.smoothness import jerk_jitter_note, rounding_fit_note
    full, rounded = (_planar_problem(tmp_path, "quintic", _quintic_samples(), fmt) for fmt in ("%.17g", "%.9f"))
    assert not full.path.rounding_fit and full.path.jerk_jitter().max() < 0.1 * JERK_JITTER_SHARE
    assert rounded.path.rounding_fit and np.allclose(rounded.path.sample_units_rad, 1e-9)
    assert np.abs(rounded.path.q(rounded.path.s_knots) - rounded.path.q_knots).max() <= 1e-9
    assert rounded.path.jerk_jitter().max() < 0.1 * JERK_JITTER_SHARE
    for end in (0.0, 1.0):
        assert not np.any(rounded.path.dq_ds(end)) and not np.any(rounded.path.d2q_ds2(end))
    s = np.linspace(0.0, 1.0, 4001)
    jerk_full, jerk_rounded = full.path.d3q_ds3(s), rounded.path.d3q_ds3(s)
    assert np.abs(jerk_rounded - jerk_full).max() <= 1e-3 * np.abs(jerk_full).max()
    assert "rounded (to 1e-09 rad" in rounding_fit_note(rounded) and rounding_fit_note(full) == ""
    assert jerk_jitter_note(limited_to_original(rounded, jerk_factor=1.0)) == ""


def test_a_still_joint_does_not_keep_the_rounding_fit_away(tmp_path):
    """A joint that only wanders by IK noise is held at its mean, which is no whole number of the
    samples' last decimal; the decimals are read from the samples as written, so the fit still
    comes, and holds that joint still."""
    rounded = _planar_problem(tmp_path, "still", _quintic_samples(still_second=True), "%.9f")
    assert rounded.path.rounding_fit
    assert not np.any(rounded.path.dq_ds(np.linspace(0.0, 1.0, 101))[:, 1])


@pytest.mark.parametrize("via_s", [1.0, 0.9871])
def test_a_rounded_via_point_gets_a_fit_whose_jerk_jumps_there(tmp_path, via_s):
    """A via point joining two quintics, at a sample and between two, written with 9 decimals:
    the fit finds the one jerk step (within a tenth of a sample of the via point), lets the
    jerk jump there by the motion's own jump, stays within one unit of every sample and follows
    the exact jerk elsewhere, so the jitter that stalled the time-grid back-ends is gone."""
    from pathlife.problems.path import JERK_JITTER_SHARE
    from pathlife.problems.smoothness import jerk_jitter_note, rounding_fit_note
    problem = _planar_problem(tmp_path, f"via{via_s}", _via_motion(via_s), "%.9f")
    path, T, h = problem.path, 2.0, 1.0 / 1000
    assert path.rounding_fit and path.jerk_steps_s.size == 1
    step = float(path.jerk_steps_s[0])
    assert abs(step - via_s / T) <= 0.1 * h
    assert np.abs(path.q(path.s_knots) - path.q_knots).max() <= 1e-9
    assert path.jerk_jitter().max() < 0.1 * JERK_JITTER_SHARE
    exact = _via_motion(via_s, derivative=3)
    s = np.linspace(0.0, 1.0, 8001)
    away = np.abs(s - step) > 2 * h
    jerk_exact = exact(s * T) * T ** 3
    assert np.abs(path.d3q_ds3(s[away]) - jerk_exact[away]).max() <= 1e-3 * np.abs(jerk_exact).max()
    jump = path.d3q_ds3(step + 1e-9) - path.d3q_ds3(step - 1e-9)
    true_jump = (exact(np.array([via_s + 1e-9])) - exact(np.array([via_s - 1e-9])))[0] * T ** 3
    assert np.abs(jump - true_jump).max() <= 0.01 * np.abs(true_jump).max()
    assert f"jump of the jerk at t = {step * T:.4f} s of the original" in rounding_fit_note(problem)
    assert jerk_jitter_note(limited_to_original(problem, jerk_factor=1.0)) == ""


def test_where_no_fit_exists_the_jitter_is_named_where_jerk_is_limited(tmp_path):
    """Two cases keep the interpolant: noise larger than the samples' last decimal (no spline
    within it fits them, even with jerk steps) and noise written with all its digits (no last
    decimal). A solve with jerk limits hears which joint's jerk zigzags, with advice for each;
    without them it hears nothing."""
    from pathlife.problems.smoothness import jerk_jitter_note
    coarse = _planar_problem(tmp_path, "coarse", _quintic_samples(noise_rad=2e-8), "%.9f")
    noisy = _planar_problem(tmp_path, "noisy", _quintic_samples(noise_rad=1e-9), "%.17g")
    for problem, advice in ((coarse, "write them with all their digits"), (noisy, "smooth the samples")):
        assert not problem.path.rounding_fit and jerk_jitter_note(problem) == ""
        note = jerk_jitter_note(limited_to_original(problem, jerk_factor=1.0))
        worst = problem.robot.joint_names[int(np.argmax(problem.path.jerk_jitter()))]
        assert note.startswith(f"{worst}'s jerk zigzags") and advice in note


def test_a_rounded_s_curve_keeps_every_phase_and_jerks_no_more_than_the_interpolant(monkeypatch):
    """An S-curve's jerk jumps at each of its six inner phase boundaries, several of them at
    whole samples, where a finest fit with a knot there follows the jump closely enough not to
    miss the samples written with 9 decimals; with the finest fits on the even and on the odd
    samples every boundary gets its step, and the fit's peak jerk is the exact one, never
    above the interpolant's (a fit that is, from a missed step, is not taken). The jitter
    threshold is lowered so that the fit is tried on these samples."""
    from scipy.interpolate import make_interp_spline

    import pathlife.problems.path as path_module
    from pathlife.problems.cartesian import scurve
    arc = scurve(1.0, 0.8, 2.0, 10.0)
    T, rate = arc.x[-1], 500.0
    t = np.append(np.arange(0.0, T, 1 / rate), T)
    q = np.round(np.column_stack([0.3 + 0.8 * arc(t), -0.2 + 0.5 * arc(t)]), 9)
    monkeypatch.setattr(path_module, "JERK_JITTER_SHARE", 0.0)
    path = path_module.JointPath.from_samples(t, q)
    assert path.rounding_fit
    assert path.jerk_steps_s.size == arc.x.size - 2
    assert np.abs(path.jerk_steps_s * T - arc.x[1:-1]).max() <= 0.01 / rate
    exact_peak = np.abs(arc.derivative(3)(arc.x[:-1])).max() * np.array([0.8, 0.5]) * T ** 3
    assert np.allclose(path.peak_jerk(), exact_peak, rtol=1e-3)
    rest = [(1, np.zeros(2)), (2, np.zeros(2))]
    through = path_module.JointPath(make_interp_spline(path.s_knots, path.q_knots, k=5, bc_type=(rest, rest), axis=0),
                                    T, path.s_knots, path.q_knots, True, True)
    assert np.all(path.peak_jerk() <= through.peak_jerk())


def test_the_projected_dynamics_slopes_jump_at_a_jerk_step_without_ringing(tmp_path):
    """Across the fit's jerk step c(s) has a kink (it carries f''); one spline across it rang in
    its slope, which the torque-rate rows carry, by a tenth of its scale on the new user's arm.
    Each stretch between steps has its own spline: near the step, on both sides, the slope of
    c is that of RNEA's c along the path (central differences that do not cross the step)."""
    problem = _planar_problem(tmp_path, "via", _via_motion(0.9871), "%.9f")
    path, robot = problem.path, problem.robot
    step = float(path.jerk_steps_s[0])
    s = step + np.concatenate([-np.geomspace(2e-3, 2e-5, 25), np.geomspace(2e-5, 2e-3, 25)])

    def c(s):
        q, zero = path.q(s), np.zeros((s.size, path.n_joints))
        return robot.rnea(q, path.dq_ds(s), path.d2q_ds2(s)) - robot.rnea(q, zero, zero)

    delta = 1e-7
    slope = (c(s + delta) - c(s - delta)) / (2 * delta)
    _, dc, _ = problem.dynamics.slopes_at(s)
    assert np.abs(dc - slope).max() <= 1e-4 * np.abs(slope).max()
