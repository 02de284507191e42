"""Drive-torque-rate limits in the time-grid back-ends (issue 21, item 3): the grid's rate rows
against the evaluator's differences, their derivatives against finite differences, the CasADi
copy against the grid, and sqp-sparse (and ipopt) against convex under the limits at 1x the
original's peak, alone and with jerk limits at 1x (what `--jerk-limit original` will mean)."""

import casadi as ca
import numpy as np
import pytest
from nlp_checks import assert_lagrangian_blocks_match
from solver_agreement import assert_agrees_with_convex_either_way

from pathlife.problems import Problem, load_problem
from pathlife.problems.sampling import sample
from pathlife.problems.smoothness import limited_to_original
from pathlife.problems.time_grid import TimeGrid
from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers import SOLVERS, solve
from pathlife.solvers.ipopt_casadi import IpoptCasadi


@pytest.fixture(scope="module")
def rate_limited(planar):
    """planar2-swing with every joint's torque-rate limit at 1x the original's peak."""
    return limited_to_original(planar, torque_rate_factor=1.0)


def _timing(nlp: TimeGridNLP, rng, spread: float = 0.05) -> np.ndarray:
    """A perturbed original timing that meets the dynamics E x = e (TimeGridNLP.start projects it),
    so that grid.retiming(x) is the very motion whose rows are computed, with a varied jerk."""
    x = nlp.grid.initial_guess()
    for k in (1, 2, 3):
        x[k::4] += rng.normal(0.0, spread, x[k::4].size)
    return nlp.start(x)[:nlp.n_x]


def _clear_of_kinks(grid: TimeGrid, rng) -> np.ndarray:
    """A perturbed timing whose rate points all lie in s in (0.02, 0.98) and at least 3e-6 (three
    difference steps) from the path's knots (f^(5) jumps there) and from the projected dynamics'
    spline nodes (m''', c''', g''' jump there): a difference across a jump is no derivative."""
    problem = grid.problem
    kinks = np.concatenate([problem.path.s_knots, problem.dynamics.s_nodes])
    for _ in range(200):
        x = grid.initial_guess()
        for k in (1, 2, 3):
            x[k::4] += rng.normal(0.0, 0.05, x[k::4].size)
        x[0::4] = np.linspace(0.02, 0.98, grid.K + 1) + rng.uniform(0.0, 1e-4)
        S = grid._kinematic_states(x, grid.kinematic_points("jerk"))[0]
        if S.min() > 0.02 and S.max() < 0.98 and np.abs(S[:, None] - kinks[None, :]).min() > 3e-6:
            return x
    raise AssertionError("no perturbed timing clear of the kinks")


# --- the rows ---------------------------------------------------------------------------------
def test_the_rate_rows_are_the_evaluators_torque_rate(rate_limited, rng):
    """On a timing of the grid, the analytic d tau_drv/dt at the midpoint of every 1 kHz sample
    pair equals the evaluator's difference of its RNEA drive torques (Coulomb left out in both)
    within 1e-4 of the peak rate, away from the knots, where the jerk jumps; and the grid's
    peak matches the evaluator's within 0.5 %."""
    nlp = TimeGridNLP(rate_limited, 20, 3, "epigraph")
    grid = nlp.grid
    x = _timing(nlp, rng)
    trace = sample(rate_limited, grid.retiming(x))
    measured = trace.torque_rate_nm_s
    middle = 0.5 * (trace.t_s[1:] + trace.t_s[:-1]) / grid.T0           # scaled time
    step = np.minimum((middle / grid.dt).astype(int), grid.K - 1)
    tau = middle - step * grid.dt
    rate, _ = grid.torque_rate_values(x, grid.points_at(step, tau))
    half_sample = 0.5e-3 / grid.T0
    smooth = (tau > half_sample) & (tau < grid.dt - half_sample)
    peak = np.abs(measured).max(axis=0)
    assert smooth.mean() > 0.9
    assert np.all(np.abs(rate - measured)[smooth] <= 1e-4 * peak)
    assert np.abs(rate).max(axis=0) == pytest.approx(peak, rel=5e-3)


def test_the_rate_gradients_and_hessians_match_finite_differences(rate_limited, rng):
    grid = TimeGrid(rate_limited, 6, 3)
    x = _clear_of_kinks(grid, rng)
    points = grid.kinematic_points("jerk")
    rate, drate = grid.torque_rate_values(x, points)
    assert rate.shape == (points[0].size, rate_limited.robot.n_joints)
    jac = grid.chain_sparse(drate, points).toarray()
    h = 1e-6
    numeric = np.array([(grid.torque_rate_values(x + h * e, points)[0]
                         - grid.torque_rate_values(x - h * e, points)[0]).ravel() / (2 * h)
                        for e in np.eye(grid.n_x)]).T
    assert np.allclose(numeric, jac, rtol=1e-5, atol=1e-6 * np.abs(jac).max())
    for joint in range(rate_limited.robot.n_joints):
        blocks = grid.step_blocks(grid.torque_rate_hessians(x, points)[:, joint], points=points)
        analytic = np.zeros((grid.n_x, grid.n_x))
        for k in range(grid.K):
            analytic[4 * k:4 * k + 4, 4 * k:4 * k + 4] = blocks[k]

        def gradient(xx, joint=joint):
            g = grid.chain_sparse(grid.torque_rate_values(xx, points)[1], points).toarray()
            return g[joint::rate_limited.robot.n_joints].sum(axis=0)      # summed over the points
        numeric_h = np.array([(gradient(x + h * e) - gradient(x - h * e)) / (2 * h) for e in np.eye(grid.n_x)]).T
        assert np.abs(analytic).max() > 0
        assert np.allclose(numeric_h, analytic, rtol=1e-4, atol=1e-5 * np.abs(analytic).max()), joint


def test_the_nlp_has_rate_rows_and_their_lagrangian_blocks(rate_limited, rng):
    """The epigraph NLP's Jacobian by differences, and the Hessian blocks of mu . c for
    multipliers on the torque-rate rows only (the last limit rows), against differences of J^T mu."""
    nlp = TimeGridNLP(rate_limited, 6, 1, "epigraph")
    x = _clear_of_kinks(nlp.grid, rng)
    y = np.append(x, 1.0)
    c, J = nlp.inequalities(y)
    n, n_points = rate_limited.robot.n_joints, nlp.grid.step.size
    n_rate = 2 * nlp.grid.kinematic_points("jerk")[0].size * n
    first = 3 * n_points * n
    assert c.size == first + n_rate + len(rate_limited.life_joints) + nlp.G.shape[0]
    rate, _ = nlp.grid.torque_rate_values(x, nlp.grid.kinematic_points("jerk"))
    limit = rate_limited.robot.torque_rate_max_nm_s
    assert np.allclose(c[first:first + n_rate // 2], (rate / limit - 1.0).ravel())
    assert np.allclose(c[first + n_rate // 2:first + n_rate], (-rate / limit - 1.0).ravel())
    h = 1e-6
    numeric = np.array([(nlp.inequalities(y + h * e)[0] - nlp.inequalities(y - h * e)[0]) / (2 * h)
                        for e in np.eye(nlp.n)]).T
    smooth = np.abs(numeric - J.toarray()).max(axis=1) < 1e3   # Coulomb flips are steps, not slopes
    assert smooth[first:first + n_rate].all()
    assert np.allclose(numeric[smooth], J.toarray()[smooth], rtol=1e-5, atol=1e-6 * abs(J).max())
    mu = np.zeros(c.size)
    mu[first:first + n_rate] = rng.uniform(0.0, 1.0, n_rate)
    assert_lagrangian_blocks_match(nlp, y, mu, h)


def test_the_dense_check_sees_the_torque_rate(rate_limited, rng):
    """With the limits at a tenth of a timing's peak rate, the dense check reports a ratio near
    10 (the torque and speed ratios stay near 1) and the points where the rate breaks."""
    nlp = TimeGridNLP(rate_limited, 10, 3, "epigraph")
    x = _timing(nlp, rng)
    grid = nlp.grid
    fine = np.linspace(0.0, grid.dt, 401)
    step = np.repeat(np.arange(grid.K), fine.size)
    peak = np.abs(grid.torque_rate_values(x, grid.points_at(step, np.tile(fine, grid.K)))[0]).max(axis=0)
    tenth = Problem(rate_limited.robot.with_limits(torque_rate_max_nm_s=list(0.1 * peak)), rate_limited.path)
    steps, _, worst = TimeGrid(tenth, 10, 3).worst_violations(x)
    assert worst == pytest.approx(10.0, rel=1e-3)
    assert steps.size > 0


def test_the_casadi_rate_rows_match_the_shared_nlp(rate_limited, rng):
    """IPOPT's own statement of the rows, at a timing, equals the shared NLP's torque-rate rows."""
    backend = IpoptCasadi(rate_limited, 10, **IpoptCasadi.default_options)
    nlp = backend.nlp
    y = np.append(_timing(nlp, rng), 1.0)
    step, theta = backend._locate(y[:nlp.n_x])
    g = np.asarray(ca.Function("g", [backend._model["x"], backend._model["p"]], [backend._model["g"]])(
        backend._lifted(y, theta), backend._coulomb(y, step))).ravel()
    n, n_jerk = rate_limited.robot.n_joints, nlp.grid.kinematic_points("jerk")[0].size
    rows = g[-2 * n * n_jerk:].reshape(n_jerk, 2, n)     # per point: rate up, rate down
    c, _ = nlp.inequalities(y)
    first = 3 * n * nlp.grid.step.size
    up, down = c[first:first + 2 * n * n_jerk].reshape(2, n_jerk, n)
    assert np.allclose(rows[:, 0], up, atol=1e-6) and np.allclose(rows[:, 1], down, atol=1e-6)


# --- the back-ends ----------------------------------------------------------------------------
def test_the_time_grid_back_ends_impose_torque_rate_limits(rate_limited):
    for name, cls in SOLVERS.items():
        if cls.transcription == "time grid":
            assert cls.imposes_torque_rate_limits and cls.supports(rate_limited) == "", name



def _limited(case: str, jerk: bool) -> Problem:
    """`case` with torque-rate limits at 1x the original's peak, and jerk limits at 1x too if `jerk`."""
    return limited_to_original(load_problem(case), jerk_factor=1.0 if jerk else None, torque_rate_factor=1.0)


def _assert_no_rougher(solution, jerk: bool) -> None:
    """Feasible at 1 kHz, and every peak torque rate (and jerk) within 1.001 of the original's."""
    evaluation = solution.evaluate()
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    ratios = evaluation.torque_rate_vs_original + (evaluation.jerk_vs_original if jerk else [])
    assert max(r for r in ratios if r is not None) <= 1.001, ratios


#: (case, jerk limits too, K, marks). sqp-sparse starts from the convex timing at its K, as under
#: jerk limits alone (tests/test_convex_jerk.py): its own start here is the original timing.
AGREEMENT = [("planar2-swing", False, 40, (pytest.mark.slow,)), ("planar2-swing", True, 40, (pytest.mark.slow,)),
             ("m16ib-xz", False, 50, (pytest.mark.slow,)), ("m16ib-xz", True, 50, (pytest.mark.slow,))]


@pytest.mark.parametrize(("case", "jerk", "K"), [pytest.param(c, j, k, marks=m) for c, j, k, m in AGREEMENT])
def test_convex_and_sqp_sparse_agree_under_torque_rate_limits(case, jerk, K):
    """Both no rougher than the original at 1 kHz, the worst lives of sqp-sparse and of the convex
    reference within 0.5 % of the better one (convex's rate restriction is conservative: on
    planar2-swing sqp-sparse ends above it)."""
    limited = _limited(case, jerk)
    start = solve(limited, "convex", K=K)
    _assert_no_rougher(start, jerk)
    sqp = assert_agrees_with_convex_either_way(limited, "sqp-sparse", K=K, rtol=0.005, x0=start.retiming)
    _assert_no_rougher(sqp, jerk)


@pytest.mark.slow
def test_ipopt_agrees_under_torque_rate_limits():
    limited = _limited("planar2-swing", jerk=False)
    start = solve(limited, "convex", K=40)
    ipopt = assert_agrees_with_convex_either_way(limited, "ipopt", K=40, rtol=0.005, x0=start.retiming)
    _assert_no_rougher(ipopt, False)
