"""The convex back-end's linear acceleration and its jerk and torque-rate limits (issue 21,
items 1 and 3): a continuous along s, the retiming reproduces the optimised b(s), and the
1 kHz evaluator finds every rate within its limit."""

import dataclasses

import numpy as np
import pytest
from conic_reference import assert_direct_model_meets_cvxpy, solve_statement
from solver_agreement import assert_agrees_with_convex

from pathlife.problems import evaluate, load_problem
from pathlife.problems.retiming import Retiming
from pathlife.problems.s_grid import SGrid
from pathlife.problems.sampling import sample
from pathlife.problems.smoothness import limited_to_original, roughness_factors
from pathlife.problems.source import named_problem
from pathlife.solvers import SolverOptionError, Status, convex_clarabel, solve
from pathlife.solvers.convex_clarabel import (
    ELASTIC_PRICE,
    MODEL_TIME_PIECES,
    MODEL_TIME_POINTS,
    SCREEN_TOL,
    ConvexClarabel,
)


@pytest.fixture(scope="module")
def planar_jerk(planar):
    return limited_to_original(planar, jerk_factor=1.0)


def _largest_torque_step_nm(problem, retiming) -> float:
    """The largest change of the drive torque, Coulomb term included (the step a drive sees),
    between 1 kHz samples."""
    return float(np.abs(np.diff(sample(problem, retiming).tau_drv_nm, axis=0)).max())


def _profile(grid: SGrid, b_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """A linear-acceleration profile (b, a) at the nodes from rest, a > 0 varying along s:
    b_0 = 0, b_{i+1} = b_i + ds (a_i + a_{i+1})."""
    a = b_scale * (1.0 + 0.5 * np.cos(np.pi * grid.s))
    return np.concatenate([[0.0], np.cumsum(grid.ds * (a[:-1] + a[1:]))]), a


def test_the_linear_retiming_reproduces_b_of_s(planar):
    """s(t) built from a linear acceleration has sd^2 = b(s) and sdd = a(s) of the grid's own
    formulas, at a rest start too, and lasts the grid's motion time."""
    grid = SGrid(planar, 12, acceleration="linear")
    b, a = _profile(grid, 1.0 / planar.original_cycle_time_s ** 2)
    retiming = grid.retiming(b, a)
    assert retiming.duration_s == pytest.approx(grid.motion_time(b, a), rel=1e-12)
    s, sd, sdd = retiming.sample(np.linspace(0.0, retiming.duration_s, 4001))
    i = np.minimum((s / grid.ds).astype(int), grid.n_nodes - 2)
    b_s, a_s, _ = grid.state_at(b, a, i, s / grid.ds - i)
    assert np.abs(sd ** 2 - b_s).max() <= 1e-6 * b.max()
    assert np.abs(sdd - a_s).max() <= 1e-4 * np.abs(a).max()


def test_the_quintic_hermite_meets_its_samples_and_is_c2():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.1, 0.3, 7))
    t -= t[0]
    s, sd, sdd = np.cumsum(rng.uniform(0.1, 1, 7)), rng.uniform(0.5, 2, 7), rng.normal(size=7)
    retiming = Retiming.quintic_hermite(t, s, sd, sdd)
    got = retiming.sample(t)
    for want, value in zip((s, sd, sdd), got, strict=True):
        assert value == pytest.approx(want, rel=1e-10, abs=1e-10)


def test_the_constant_acceleration_stays_the_default_without_rate_limits(planar, planar_jerk):
    assert not ConvexClarabel(planar, 10).grid.linear
    assert ConvexClarabel(planar_jerk, 10).grid.linear
    assert ConvexClarabel(planar, 10, acceleration="linear").grid.linear
    with pytest.raises(SolverOptionError, match="acceleration='linear'"):
        ConvexClarabel(planar_jerk, 10, acceleration="constant")
    with pytest.raises(SolverOptionError, match="acceleration"):
        solve(planar, "convex", K=10, acceleration="cubic")


def _torque_jump_nm(problem, retiming) -> float:
    """The largest change of the drive torque across the retiming's breakpoints (1e-9 s either
    side): the step an s-grid timing has at its nodes."""
    breaks = retiming.s_of_t.x[1:-1]
    before, after = (retiming.sample(breaks + d) for d in (-1e-9, 1e-9))
    tau = [problem.dynamics.at(s).tau_drv(sd, sdd) for s, sd, sdd in (before, after)]
    return float(np.abs(tau[1] - tau[0]).max())


def test_the_linear_acceleration_has_no_torque_steps(planar):
    """Asked for without a rate limit: the drive torque is continuous across the nodes, where
    the constant acceleration's steps."""
    constant = solve(planar, "convex", K=40)
    linear = solve(planar, "convex", K=40, acceleration="linear")
    assert linear.success and linear.evaluate().feasible, (linear.message, linear.evaluate().violations)
    assert _torque_jump_nm(planar, linear.retiming) <= 1e-3
    assert _torque_jump_nm(planar, constant.retiming) > 1.0


def test_the_linear_conic_model_reaches_cvxpys_optimum(planar_jerk):
    """The linear acceleration's zero rows, pins and rate rows assembled for Clarabel and stated
    in cvxpy have the same optimum (as test_convex's check of the constant one)."""
    assert_direct_model_meets_cvxpy(ConvexClarabel(planar_jerk, 20))


@pytest.mark.parametrize(("name", "factor", "K"), [("planar2-swing", 1.0, 40), ("m16ib-xz", 2.0, 30)])
def test_the_linear_step_the_scp_does_not_take_would_not_gain(name, factor, K):
    """With the linear acceleration the SCP may also stop on the priced gap, which then counts
    the rate rows' and the time row's relaxation (ConvexClarabel._tangent_gap): one more step,
    the restriction at the final solution with its time correction, on the final check
    points, improves the objective by at most scp_tol (first order; twice it allowed)."""
    problem = limited_to_original(load_problem(name), jerk_factor=factor)
    backend = ConvexClarabel(problem, K)
    raw = backend.solve()
    assert raw.status is Status.OPTIMAL, raw.message
    final = raw.objective / backend.d_ref
    backend._b_tangent, backend._a_tangent = raw.extras["b"], raw.extras["a"]
    further = backend.conic_model().solve(backend._settings)
    assert further.status is Status.OPTIMAL
    assert further.objective >= final * (1.0 - 2.0 * backend.options["scp_tol"])


def test_the_capped_intervals_reach_cvxpys_optimum(xz):
    """m16ib-xz rides the path-speed cap near its rests: the capped intervals' cones (b below
    the cap on the whole interval) assembled for Clarabel and stated in cvxpy agree."""
    backend = ConvexClarabel(xz, 30, acceleration="linear")
    assert np.any(backend._held[2] > 0)   # some intervals capped, besides b >= 0 on all
    assert_direct_model_meets_cvxpy(backend)


def test_a_capped_interval_stays_below_the_cap_between_its_check_points(xz):
    """The linear acceleration's b is quadratic on an interval: where the optimum rides the
    path-speed cap, its check points alone let b bulge over the cap between them (up to the
    dense check's tolerance). The capped intervals' cones hold it below the cap everywhere,
    to Clarabel's accuracy."""
    backend = ConvexClarabel(xz, 100, acceleration="linear")
    solution = backend.solve()
    assert solution.status is Status.OPTIMAL, solution.message
    grid, (held, _, side) = backend.grid, backend._held
    capped = held[side > 0]
    theta = np.linspace(0.0, 1.0, 201)
    b_p = grid.state_at(solution.extras["b"], solution.extras["a"], np.repeat(capped, theta.size),
                        np.tile(theta, capped.size))[0]
    cap_sq = xz.path_speed_max ** 2
    assert b_p.max() >= cap_sq * (1.0 - 1e-6)   # the optimum does ride the cap there
    assert b_p.max() <= cap_sq * (1.0 + 1e-7)


@pytest.mark.parametrize("jerk_factor", [None, 1.0])
def test_a_coarse_linear_grid_fits_its_cycle(xz, jerk_factor):
    """m16ib-xz at K = 10 with the linear acceleration, with and without the original's jerk
    and torque rate as limits. Two regressions: an iterate's quadratic b dipped below 0
    between the check points and solve() raised ProblemError; then, with the chord sum as
    the model's time, the first-order time correction swung a from node to node with a
    growing amplitude and the SCP ended MAX_ITER, never fitting the cycle. Now it converges,
    its motion lasts at most the cycle time and the 1 kHz evaluator finds no limit broken."""
    problem = xz if jerk_factor is None else limited_to_original(xz, jerk_factor=jerk_factor,
                                                                 torque_rate_factor=jerk_factor)
    solution = solve(problem, "convex", K=10, acceleration="linear")
    assert solution.status is Status.OPTIMAL, solution.message
    assert solution.retiming.duration_s <= problem.cycle_time_s * (1.0 + 1e-9)
    assert solution.evaluate().feasible


def test_the_linear_b_stays_nonnegative_between_its_check_points(planar):
    """The held intervals' b >= 0 cones: sampled densely, every interval's quadratic b of a
    solved linear timing from rest stays >= 0 (to Clarabel's accuracy), not only at the check
    points."""
    backend = ConvexClarabel(planar, 12, acceleration="linear")
    solution = backend.solve()
    assert solution.status is Status.OPTIMAL, solution.message
    grid, theta = backend.grid, np.linspace(0.0, 1.0, 401)
    n_int = grid.n_nodes - 1
    b_p = grid.state_at(solution.extras["b"], solution.extras["a"], np.repeat(np.arange(n_int), theta.size),
                        np.tile(theta, n_int))[0]
    assert b_p.min() >= -1e-9 * b_p.max()


def test_the_time_rows_multiplier_prices_the_cycle_time(planar_jerk):
    """ConicSolution.time_dual is the cycle-time row's multiplier: relaxing the cycle by d
    lowers the optimum by about time_dual d (the gap stop, _tangent_gap, prices the time
    row's relaxation with it)."""
    model = ConvexClarabel(planar_jerk, 20).conic_model()
    settings = ConvexClarabel(planar_jerk, 20)._settings
    base = model.solve(settings)
    assert base.status is Status.OPTIMAL and base.time_dual > 0.0
    step = 1e-4 * model.cycle
    relaxed = dataclasses.replace(model, cycle=model.cycle + step).solve(settings)
    assert (base.objective - relaxed.objective) / step == pytest.approx(base.time_dual, rel=0.05)


def test_the_time_row_with_its_first_order_correction_reaches_cvxpys_optimum(planar_jerk):
    """The time row carrying the linear acceleration's time excess to first order (set at a
    solved step by _correct_time) is the same in the direct assembly and in cvxpy."""
    backend = ConvexClarabel(planar_jerk, 20)
    solution = backend.solve()
    assert solution.status.success
    backend._correct_time(solution.extras["b"], solution.extras["a"])
    assert np.any(backend._time_slope)
    assert_direct_model_meets_cvxpy(backend)


def test_the_motion_time_gradient_is_its_finite_difference(planar):
    """SGrid.quadrature_time's gradient against central differences of SGrid.motion_time, on a
    linear-acceleration profile away from rest (where the slope in b is finite); its value
    is motion_time's (the same quadrature), and a coarse one's within a small share of it."""
    grid = SGrid(planar, 12, acceleration="linear")
    b, a = _profile(grid, 0.5 / planar.cycle_time_s ** 2)
    b = b + 0.3 / planar.cycle_time_s ** 2
    seconds, d_b, d_a = grid.quadrature_time(b, a)
    assert seconds == pytest.approx(grid.motion_time(b, a), rel=1e-12)
    coarse = grid.quadrature_time(b, a, pieces=MODEL_TIME_PIECES, points=MODEL_TIME_POINTS)[0]
    assert coarse == pytest.approx(seconds, rel=1e-3)   # the convex model's own quadrature
    for value, slope in ((b, d_b), (a, d_a)):
        h = 1e-6 * np.abs(value).max()
        for i in range(grid.n_nodes):
            up, down = value.copy(), value.copy()
            up[i], down[i] = up[i] + h, down[i] - h
            pair = (grid.motion_time(up, a), grid.motion_time(down, a)) if value is b else \
                (grid.motion_time(b, up), grid.motion_time(b, down))
            assert slope[i] == pytest.approx((pair[0] - pair[1]) / (2 * h), rel=1e-5, abs=1e-9 * np.abs(slope).max())


def test_jerk_no_rougher_than_the_original_on_m16ib_xz():
    """The done-when of issue 21 through the Python API: jerk limits at the original's peak,
    every 1 kHz jerk ratio within 1.001 and no drive-torque step above the original's largest
    (Coulomb left out, a step can exceed the original's: that needs a torque-rate limit too)."""
    xz = load_problem("m16ib-xz")
    limited = limited_to_original(xz, jerk_factor=1.0)
    solution = solve(limited, "convex", K=40)
    evaluation = solution.evaluate()
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    assert max(r for r in evaluation.max_jerk_ratio if r is not None) <= 1.001
    assert _largest_torque_step_nm(xz, solution.retiming) <= _largest_torque_step_nm(xz, xz.original_retiming())
    assert evaluation.worst_life_kh > evaluate(xz, xz.original_retiming()).worst_life_kh


def test_the_jerk_limit_binds_and_costs_life(planar, planar_jerk):
    free = solve(planar, "convex", K=20, acceleration="linear").evaluate()
    limited = solve(planar_jerk, "convex", K=20)
    evaluation = limited.evaluate()
    assert limited.success and evaluation.feasible, (limited.message, evaluation.violations)
    assert max(evaluation.max_jerk_ratio) > 0.99
    assert evaluation.worst_life_kh < free.worst_life_kh


def test_torque_rate_limits_hold_at_1khz(planar):
    limited = limited_to_original(planar, torque_rate_factor=1.0)
    solution = solve(limited, "convex", K=20)
    evaluation = solution.evaluate()
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    assert 0.99 < max(r for r in evaluation.max_torque_rate_ratio if r is not None) <= 1.001


#: (case, jerk factor, K, marks): sqp-sparse from its own start (the convex timing on a coarse
#: grid, solvers/_start.py, where the DP cannot impose the limits).
AGREEMENT = [("planar2-swing", 1.0, 40, ()), ("planar2-swing", 2.0, 40, ()),
             ("m16ib-xz", 1.0, 50, (pytest.mark.slow,)), ("m16ib-xz", 2.0, 50, (pytest.mark.slow,)),
             ("m16ib-xz", 2.0, 100, (pytest.mark.slow,))]


@pytest.mark.parametrize(("case", "factor", "K"), [pytest.param(c, f, k, marks=m) for c, f, k, m in AGREEMENT])
def test_convex_and_sqp_sparse_agree_under_jerk_limits(case, factor, K):
    """Both feasible at 1 kHz including the jerk, sqp-sparse within 0.5 % of the convex optimum
    (the helper also holds it to at most 0.1 % above: the better one is the reference)."""
    limited = limited_to_original(load_problem(case), jerk_factor=factor)
    assert_agrees_with_convex(limited, "sqp-sparse", K=K, rtol=0.005)


@pytest.fixture(scope="module")
def ur10_moving_ends(ur10_toml, real_arm_motions):
    """The UR10's moving-ends segment (its viscous friction's torque rate runs against the
    dynamic one at the original timing)."""
    return named_problem(motion=str(real_arm_motions["ur10"]["moving_ends"]), robot=str(ur10_toml))


def test_the_rate_restriction_keeps_a_start_whose_rates_cancel(ur10_moving_ends):
    """The split of each rate limit is signed per side, so the first restriction contains the
    original timing wherever it meets the limits, also where sd R and V cancel: there
    sd |R| + |V| is far above the limit, and a split of |V| left the restriction empty (convex
    ended INFEASIBLE although the original meets the limits)."""
    limited = limited_to_original(ur10_moving_ends, jerk_factor=1.05, torque_rate_factor=1.05)
    backend = ConvexClarabel(limited, 50)
    grid = backend.grid
    ch, b0 = backend.checks, grid.original_b()
    sd_r, v = grid.rates(ch, np.zeros(len(ch)), np.zeros(len(ch)), b0[ch.interval])
    assert np.all(np.abs(sd_r + v) <= grid.rate_limits), "the original must meet the limits at the check points"
    assert np.max((np.abs(sd_r) + np.abs(v)) / grid.rate_limits) > 1.5, "the case must have cancelling rates"
    backend._b_tangent, backend._a_tangent = b0, None   # the SCP's first iterate: the original
    model = backend.conic_model()
    x = np.zeros(model.n_core)
    x[:model.n_nodes] = b0 / backend.b_ref
    x[model.n_nodes + model.n_accel:] = np.sqrt(x[:model.n_nodes])
    assert np.max(model.limit_rows @ x - model.limit_bound) <= 1e-9


def test_the_am_gm_row_implies_the_rate_limit_and_is_exact_at_its_tangent():
    """The product row c rho^2 / 2 + beta / (2 c) + nu <= 1 (convex_clarabel._product_tangent's
    c) implies sqrt(beta) rho + nu <= 1 wherever it holds, whatever the point, and at the
    iterate's own beta = x it is exact where rho is at least PRODUCT_TANGENT_SHARE of the rho
    that binds there: the restriction admits every trade of R against V and b along the limit
    to first order, where the split froze V at the iterate's (docs/solvers.md)."""
    rng = np.random.default_rng(7)
    rho_k, nu_k, x = rng.uniform(0.01, 2.0, 400), rng.uniform(-1.0, 0.9, 400), rng.uniform(0.05, 3.0, 400)
    c = convex_clarabel._product_tangent(rho_k, nu_k, x)
    assert np.all(np.isfinite(c)) and np.all(c > 0.0)
    value = convex_clarabel._product_value
    # anywhere: the row holding implies the limit (AM-GM: sqrt(beta) rho <= c rho^2 / 2 + beta / (2 c))
    for _ in range(5):   # points around each row's own iterate, some holding the row and some not
        rho, nu, beta = rho_k * rng.uniform(-2.0, 2.0, 400), rng.uniform(-1.0, 1.0, 400), x * rng.uniform(0.0, 3.0, 400)
        holds = value(c, rho, nu, beta) <= 0.0
        assert 50 < holds.sum() < 400
        assert np.all(np.sqrt(beta[holds]) * rho[holds] + nu[holds] <= 1.0 + 1e-12)
    # at the iterate: the row holds where it meets the limit, exactly where rho_k is the tangent's
    exact = np.sqrt(x) * rho_k + nu_k
    assert np.all(value(c, rho_k, nu_k, x)[exact <= 1.0] <= 1e-12)
    tangent = rho_k >= convex_clarabel.PRODUCT_TANGENT_SHARE * (1.0 - nu_k) / np.sqrt(x)
    assert tangent.sum() > 50
    assert value(c, rho_k, nu_k, x)[tangent] == pytest.approx(exact[tangent] - 1.0, abs=1e-12)
    # no row where R pulls away from this side: sqrt(beta) rho is not below a bound of that form there
    assert np.all(np.isnan(convex_clarabel._product_tangent(-rho_k, nu_k, x)))


def test_the_am_gm_rows_reach_cvxpys_optimum(planar):
    """A model with product rows (the drive-torque rate's sides near their limit at the original
    timing) assembled for Clarabel and stated in cvxpy has the same optimum, plainly and in the
    elastic form, where the product rows stretch with the others."""
    backend = ConvexClarabel(limited_to_original(planar, jerk_factor=1.0, torque_rate_factor=1.0), 20)
    assert backend.conic_model().n_products > 0
    assert_direct_model_meets_cvxpy(backend)
    elastic = dataclasses.replace(backend.conic_model(), elastic_price=ELASTIC_PRICE)
    direct = elastic.solve(backend._settings)
    statement, _, _, _, _ = elastic.as_cvxpy()
    assert direct.status is Status.OPTIMAL and solve_statement(statement) == "optimal"
    assert direct.objective + ELASTIC_PRICE * direct.stretch == pytest.approx(statement.value, rel=1e-6)


def test_the_am_gm_rows_multipliers_price_their_relaxation(planar):
    """Each product row's SOC multiplier z prices a relaxation of its Q (what the priced gap
    takes, ConvexClarabel._tangent_gap): loosening every row's Q by d_r lowers the optimum by
    sum (z_0 + z_1) d_r to first order."""
    backend = ConvexClarabel(limited_to_original(planar, jerk_factor=1.0, torque_rate_factor=1.0), 20)
    model = backend.conic_model()
    base = model.solve(backend._settings)
    assert base.status is Status.OPTIMAL and base.product_duals.shape == (model.n_products, 3)
    price = base.product_duals[:, 0] + base.product_duals[:, 1]
    assert price.max() > 0.0, "some product row must bind"
    d = 1e-4 * np.abs(model.products.q_0)
    looser = dataclasses.replace(model, products=dataclasses.replace(model.products, q_0=model.products.q_0 + d))
    relaxed = looser.solve(backend._settings)
    assert relaxed.status is Status.OPTIMAL
    assert base.objective - relaxed.objective == pytest.approx(float(price @ d), rel=0.05)


@pytest.mark.parametrize("share", [convex_clarabel.RATE_SCREEN_SHARE, 2.0])
def test_the_screened_step_solves_the_whole_restriction(planar, share, monkeypatch):
    """A step solved on the rate rows' working set reaches the optimum of the whole
    restriction and meets all of its rows; with a share no rate reaches (an empty first
    working set) only the rows its answers broke are added, and the answer is the same."""
    monkeypatch.setattr(convex_clarabel, "RATE_SCREEN_SHARE", share)
    problem = limited_to_original(planar, jerk_factor=1.0, torque_rate_factor=1.0)
    backend = ConvexClarabel(problem, 30)
    backend._b_tangent, backend._a_tangent = backend.grid.original_b(), None
    backend._screen_resolves, backend._clarabel_s = 0, 0.0   # the counters _solve starts
    model = backend.conic_model()
    whole = model.solve(backend._settings)
    screened = backend._screened_solve(model)
    assert whole.status is Status.OPTIMAL and screened.status is Status.OPTIMAL
    assert backend._kept_rows.sum() < model.limit_rows.shape[0]
    assert screened.objective == pytest.approx(whole.objective, rel=1e-6)
    core = screened.x[:model.n_core]
    assert (model.limit_rows @ core - model.limit_bound).max() <= SCREEN_TOL
    assert model.n_products > 0
    assert (0.5 * backend._product_c * model.products.excess(core)).max() <= SCREEN_TOL
    if share > 1.0:
        assert backend._screen_resolves >= 1


def test_an_empty_restriction_is_an_error_not_a_proof(planar):
    """A jerk limit far below the original's: the restriction at the original timing is empty,
    which shows nothing about the problem (a restriction is part of the feasible set): ERROR
    with that reason, never INFEASIBLE; the original timing is returned."""
    solution = solve(limited_to_original(planar, jerk_factor=0.05), "convex", K=20)
    assert solution.status is Status.ERROR and "restriction" in solution.message
    assert solution.retiming.duration_s == pytest.approx(planar.original_cycle_time_s)


def test_the_elastic_form_solves_an_empty_restriction_as_cvxpy_states_it(planar):
    """Where the restriction at an iterate is empty, the step's elastic form (one shared
    stretch of the limit rows, priced in the objective) has a solution, with a stretch, and the
    direct assembly and its cvxpy statement reach the same optimum."""
    backend = ConvexClarabel(limited_to_original(planar, jerk_factor=0.05), 20)
    backend._b_tangent, backend._a_tangent = backend.grid.original_b(), None
    model = backend.conic_model()
    assert model.solve(backend._settings).status is Status.INFEASIBLE
    elastic = dataclasses.replace(model, elastic_price=ELASTIC_PRICE)
    direct = elastic.solve(backend._settings)
    statement, _, _, _, _ = elastic.as_cvxpy()
    assert direct.status is Status.OPTIMAL and solve_statement(statement) == "optimal"
    assert direct.stretch > 1.0
    assert direct.objective + ELASTIC_PRICE * direct.stretch == pytest.approx(statement.value, rel=1e-6)


def test_the_relaxation_of_an_empty_restriction_is_a_feasibility_model(planar):
    """The relaxation that decides whether an empty restriction proves INFEASIBLE keeps only
    the exact rows and no damage terms: where a timing exists it is OPTIMAL (t = 0, in the
    direct assembly and in cvxpy's statement alike); where the cycle time is out of reach of
    the speed limits (constant acceleration) it is INFEASIBLE."""
    backend = ConvexClarabel(limited_to_original(planar, jerk_factor=0.05), 20)
    backend._b_tangent, backend._a_tangent = backend.grid.original_b(), None
    model = backend.conic_model()
    relaxation = backend._relaxation(model)
    assert relaxation.damage == () and relaxation.limit_rows.shape[0] == backend._n_exact_rows
    assert (relaxation.limit_rows != model.limit_rows[:backend._n_exact_rows]).nnz == 0
    direct = relaxation.solve(backend._settings)
    statement, _, _, _, _ = relaxation.as_cvxpy()
    assert direct.status is Status.OPTIMAL and solve_statement(statement) == "optimal"
    assert direct.objective == pytest.approx(0.0, abs=1e-8) and statement.value == pytest.approx(0.0, abs=1e-8)
    rushed = ConvexClarabel(planar.replace(cycle_time_s=0.3 * planar.cycle_time_s), 20)
    rushed._b_tangent, rushed._a_tangent = rushed.grid.original_b(), None
    assert rushed._relaxation(rushed.conic_model()).solve(rushed._settings).status is Status.INFEASIBLE


@pytest.mark.slow
@pytest.mark.parametrize("jerk_limit", ["original", "2x"])
def test_no_rougher_than_the_original_on_a_ur10_with_moving_ends(ur10_moving_ends, jerk_limit):
    """--jerk-limit (jerk and torque rate) on a real arm's segment with moving ends, where the
    original meets the limits: convex succeeds, feasible at 1 kHz, and reaches sqp-sparse's
    life within 0.5 % (either way: its rate limits are a restriction)."""
    factor = roughness_factors(jerk_limit, None)
    limited = limited_to_original(ur10_moving_ends, jerk_factor=factor[0], torque_rate_factor=factor[1])
    lives = {}
    for solver in ("convex", "sqp-sparse"):
        solution = solve(limited, solver, K=50)
        evaluation = solution.evaluate()
        assert solution.success and evaluation.feasible, (solver, solution.message, evaluation.violations)
        lives[solver] = evaluation.worst_life_kh
    assert abs(lives["convex"] - lives["sqp-sparse"]) <= 0.005 * max(lives.values()), lives
