"""Optional per-joint acceleration and jerk limits (issue 7, item 4): read from the robot TOML,
measured by the evaluator, imposed by every back-end that can (acceleration: all; jerk: the
time-grid ones and convex), and refused with a clear error by those that cannot."""

from pathlib import Path

import numpy as np
import pytest
from nlp_checks import assert_lagrangian_blocks_match
from solver_agreement import assert_agrees_with_convex

from pathlife.cli.entry import main
from pathlife.models import ModelError, RobotModel
from pathlife.problems import Problem, evaluate, load_problem
from pathlife.problems.time_grid import TimeGrid
from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers import SolverOptionError, minimum_cycle_time, solve

PLANAR_TOML = Path(__file__).parents[1] / "models" / "planar2" / "planar2.toml"


@pytest.fixture(scope="module")
def original_peaks(planar):
    """Peak |qdd| [rad/s^2] and |jerk| [rad/s^3] per joint of the original motion at 1 kHz."""
    trace = evaluate(planar, planar.original_retiming()).trace
    return np.abs(trace.qdd_rad_s2).max(axis=0), np.abs(np.diff(trace.qdd_rad_s2, axis=0) * 1000.0).max(axis=0)


@pytest.fixture(scope="module")
def accel_limited(planar, original_peaks):
    """planar2-swing with acceleration limits at 1.5x the original's peaks: the original is
    feasible, the unlimited optimum (peaks near 20 rad/s^2 at the rest ends) is not."""
    robot = planar.robot.with_limits(accel_max_rad_s2=list(1.5 * original_peaks[0]))
    return Problem(robot, planar.path, name="planar2-accel")


@pytest.fixture(scope="module")
def jerk_limited(planar, original_peaks):
    robot = planar.robot.with_limits(jerk_max_rad_s3=list(1.5 * original_peaks[1]))
    return Problem(robot, planar.path, name="planar2-jerk")


def _toml_with(tmp_path, extra: str) -> Path:
    """planar2's TOML with `extra` lines added to its first [[joint]] table."""
    text = PLANAR_TOML.read_text().replace('urdf = "planar2.urdf"', f'urdf = "{PLANAR_TOML.with_name("planar2.urdf")}"')
    text = text.replace('viscous_friction_nm_s_per_rad = 8.0', 'viscous_friction_nm_s_per_rad = 8.0\n' + extra, 1)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


# --- the robot file -------------------------------------------------------------------------
def test_the_toml_reads_acceleration_and_jerk_limits(tmp_path):
    robot = RobotModel.from_toml(_toml_with(tmp_path, "accel_max_rad_s2 = 12.5\njerk_max_rad_s3 = 400.0"))
    assert robot.accel_max_rad_s2.tolist() == [12.5, np.inf]
    assert robot.jerk_max_rad_s3.tolist() == [400.0, np.inf]
    assert robot.has_accel_limits and robot.has_jerk_limits
    assert not RobotModel.from_toml(PLANAR_TOML).has_accel_limits


def test_a_bad_limit_names_the_field_and_its_unit(tmp_path):
    with pytest.raises(ModelError, match=r"accel_max_rad_s2.*> 0.*rad/s\^2"):
        RobotModel.from_toml(_toml_with(tmp_path, "accel_max_rad_s2 = -3.0"))
    with pytest.raises(ModelError, match=r"jerk_max_rad_s3.*rad/s\^3"):
        RobotModel.from_toml(_toml_with(tmp_path, 'jerk_max_rad_s3 = "fast"'))


# --- the evaluator --------------------------------------------------------------------------
def test_the_evaluator_reports_acceleration_and_jerk_ratios(planar, original_peaks):
    """On s = t / T (sd = 1 / T, sdd = 0) the jerk is f'''(s) / T^3 exactly; the evaluator's
    controller-rate difference of qdd must match it, and a limit below the peak is a violation."""
    accel_peak, _ = original_peaks
    robot = planar.robot.with_limits(accel_max_rad_s2=[0.5 * accel_peak[0], None], jerk_max_rad_s3=[None, 1e6])
    problem = Problem(robot, planar.path)
    e = evaluate(problem, problem.original_retiming())
    assert e.max_accel_ratio[0] == pytest.approx(2.0, rel=1e-12) and e.max_accel_ratio[1] is None
    assert e.max_jerk_ratio[0] is None
    T = problem.original_cycle_time_s
    exact = np.abs(planar.path.d3q_ds3(np.linspace(0.0, 1.0, 20001))[:, 1]).max() / T ** 3
    assert e.max_jerk_ratio[1] * 1e6 == pytest.approx(exact, rel=1e-2)
    assert not e.feasible and any("J1 acceleration at 2.0000" in v for v in e.violations)
    assert e.to_dict()["max_accel_ratio"][1] is None


# --- the time grid: values, gradients and Hessians of the new rows -----------------------------
def _perturbed(grid, rng):
    """A perturbed original timing whose knots lie in s in [0.02, 0.98], so that no point of it
    reaches the ends, where the path's splines are clipped, and off the path's own knots
    (multiples of 1/1400 on planar2), where f^(5) jumps: both give one-sided differences."""
    x = grid.initial_guess()
    for k in (1, 2, 3):
        x[k::4] += rng.normal(0, 0.05, x[k::4].size)
    x[0::4] = np.linspace(0.02, 0.98, grid.K + 1) + 1.7e-4
    return x


def test_kinematic_gradients_and_hessians_match_finite_differences(accel_limited, jerk_limited, rng):
    robot = accel_limited.robot.with_limits(jerk_max_rad_s3=list(jerk_limited.robot.jerk_max_rad_s3))
    grid = TimeGrid(Problem(robot, accel_limited.path), 6, 3)
    x = _perturbed(grid, rng)
    h = 1e-6
    for kind, pick in (("accel", 0), ("jerk", 2)):
        points = grid.kinematic_points(kind)
        values = grid.kinematic_values(x, points)
        jac = grid.chain_sparse(values[pick + 1], points).toarray()
        numeric = np.array([(grid.kinematic_values(x + h * e, points)[pick]
                             - grid.kinematic_values(x - h * e, points)[pick]).ravel() / (2 * h)
                            for e in np.eye(grid.n_x)]).T
        assert np.allclose(numeric, jac, rtol=1e-5, atol=1e-6 * np.abs(jac).max()), kind
        hess = grid.kinematic_hessians(x, points)[pick // 2][:, 1]        # joint 2, summed over points
        blocks = grid.step_blocks(hess, points=points)
        analytic = np.zeros((grid.n_x, grid.n_x))
        for k in range(grid.K):
            analytic[4 * k:4 * k + 4, 4 * k:4 * k + 4] = blocks[k]

        def gradient(xx, points=points, pick=pick):
            return grid.chain_sparse(grid.kinematic_values(xx, points)[pick + 1], points).toarray()[1::2].sum(axis=0)
        numeric_h = np.array([(gradient(x + h * e) - gradient(x - h * e)) / (2 * h) for e in np.eye(grid.n_x)]).T
        assert np.abs(analytic).max() > 0
        assert np.allclose(numeric_h, analytic, rtol=1e-4, atol=1e-5 * np.abs(analytic).max()), kind


def test_the_nlp_rows_and_their_lagrangian_blocks_include_the_new_limits(accel_limited, jerk_limited, rng):
    """The epigraph NLP's full Jacobian by differences, and the Hessian blocks of mu . c for
    multipliers on the acceleration and jerk rows only, against differences of J^T mu."""
    robot = accel_limited.robot.with_limits(jerk_max_rad_s3=list(jerk_limited.robot.jerk_max_rad_s3))
    nlp = TimeGridNLP(Problem(robot, accel_limited.path), 6, 1, "epigraph")
    y = np.append(_perturbed(nlp.grid, rng), 1.0)
    c, J = nlp.inequalities(y)
    h = 1e-6
    numeric = np.array([(nlp.inequalities(y + h * e)[0] - nlp.inequalities(y - h * e)[0]) / (2 * h)
                        for e in np.eye(nlp.n)]).T
    smooth = np.abs(numeric - J.toarray()).max(axis=1) < 1e3   # Coulomb flips are steps, not slopes
    assert smooth.mean() > 0.95
    assert np.allclose(numeric[smooth], J.toarray()[smooth], rtol=1e-5, atol=1e-6 * abs(J).max())
    n_points, n = nlp.grid.step.size, robot.n_joints
    first = 3 * n_points * n
    last = first + 2 * n_points * n + 2 * nlp.grid.kinematic_points("jerk")[0].size * n
    mu = np.zeros(c.size)
    mu[first:last] = rng.uniform(0.0, 1.0, last - first)
    assert_lagrangian_blocks_match(nlp, y, mu, h)


# --- the back-ends ------------------------------------------------------------------------------
#: (K, relative tolerance below the convex optimum, options) with acceleration limits, measured:
#: convex 0.15 %, ipopt 0.19 % at K = 40, sqp-sparse 0.19 % at K = 40 (after three restarts
#: from its rests; before the merit's penalty stopped counting slack prices Clarabel ended a QP
#: there AlmostDualInfeasible), sqp-dense 0.38 % at K = 20 (it stopped 0.78 % below before),
#: slsqp 0.23 % at K = 20 (after 5 refinement rounds; with its former budget of 4 the dense
#: check still found the limit exceeded by 0.08 %: MAX_ITER), the DP 0.99 % (its speed levels
#: make a staircase of the constant-acceleration arcs that a binding limit asks for).
ACCEL_SETTINGS = {
    "convex": (60, 0.005, {}),
    "dp": (60, 0.015, {"levels": 150}),
    "sqp-sparse": (40, 0.005, {}),
    "sqp-dense": (20, 0.005, {}),
    "slsqp": (20, 0.005, {}),
    "ipopt": (40, 0.005, {}),
}


#: SLSQP's dense Jacobians make its run the longest by far: the slow tier.
SLOW_ACCEL = {"slsqp"}


@pytest.mark.parametrize("solver", [pytest.param(name, marks=[pytest.mark.slow] if name in SLOW_ACCEL else [])
                                    for name in ACCEL_SETTINGS])
def test_every_back_end_meets_acceleration_limits_at_the_convex_optimum(accel_limited, solver):
    K, rtol, options = ACCEL_SETTINGS[solver]
    assert_agrees_with_convex(accel_limited, solver, K=K, rtol=rtol, **options)


def test_the_acceleration_limit_binds(planar, accel_limited):
    """The limited optimum gives up life to the limit and rides it (else the test shows nothing)."""
    free = evaluate(planar, solve(planar, "convex", K=60).retiming)
    limited = evaluate(accel_limited, solve(accel_limited, "convex", K=60).retiming)
    assert limited.worst_life_kh < 0.995 * free.worst_life_kh
    assert max(limited.max_accel_ratio) > 0.99
    assert not evaluate(accel_limited, solve(planar, "convex", K=60).retiming).feasible


@pytest.mark.parametrize("solver", ["sqp-sparse", "sqp-dense", "slsqp", "ipopt"])
def test_time_grid_back_ends_agree_under_jerk_limits(jerk_limited, planar, solver):
    """Measured at K = 20: all four reach 6.76140 kh (within 1e-6), against 7.35 kh without
    the jerk limit and 5.64 kh for the original; the limit is met at 1 kHz."""
    solution = solve(jerk_limited, solver, K=20)
    assert solution.success, solution.message
    e = evaluate(jerk_limited, solution.retiming)
    assert e.feasible, e.violations
    assert max(e.max_jerk_ratio) > 0.99
    reference = evaluate(jerk_limited, solve(jerk_limited, "ipopt", K=20).retiming).worst_life_kh
    assert e.worst_life_kh == pytest.approx(reference, rel=1e-4)
    free = evaluate(planar, solve(planar, "ipopt", K=20).retiming).worst_life_kh
    original = evaluate(planar, planar.original_retiming()).worst_life_kh
    assert original < e.worst_life_kh < 0.95 * free



def test_dp_refuses_jerk_limits_with_its_reason(jerk_limited):
    with pytest.raises(SolverOptionError, match=r"jerk limits \(its stages are the s nodes.*sqp-sparse.*convex"):
        solve(jerk_limited, "dp", K=20)


def test_the_cli_refuses_jerk_limits_on_the_dp_and_shows_the_ratios(tmp_path, capsys):
    robot = _toml_with(tmp_path, "jerk_max_rad_s3 = 500.0")
    motion = tmp_path / "motion.csv"
    problem = load_problem("planar2-swing")
    t = np.linspace(0.0, problem.original_cycle_time_s, 141)
    q = problem.path.q(t / t[-1])
    np.savetxt(motion, np.column_stack([t, q]), delimiter=",", header="t,q1,q2", comments="", fmt="%.10f")
    assert main(["solve", "--robot", str(robot), "--motion", str(motion), "--solver", "dp", "--K", "20"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[-1].startswith("pathlife: error:") and "jerk" in lines[-1]
    assert sum(line.startswith("pathlife: error:") for line in lines) == 1
    assert main(["evaluate", "--robot", str(robot), "--motion", str(motion)]) == 0
    assert "jerk/limit" in capsys.readouterr().out


def test_the_minimum_cycle_time_respects_acceleration_limits(planar, original_peaks):
    """toppra with the acceleration rows: a tighter limit, a longer T_min, and its timing meets
    the limit at 1 kHz and rides it."""
    free = minimum_cycle_time(planar)
    robot = planar.robot.with_limits(accel_max_rad_s2=list(2.0 * original_peaks[0]))
    limited_problem = Problem(robot, planar.path)
    limited = minimum_cycle_time(limited_problem)
    assert limited.cycle_time_s > 1.02 * free.cycle_time_s
    e = evaluate(limited_problem.replace(cycle_time_s=limited.cycle_time_s), limited.retiming)
    assert e.feasible, e.violations
    assert max(e.max_accel_ratio) > 0.99
