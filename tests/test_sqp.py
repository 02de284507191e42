"""The time-grid back-ends: the paper's sparse SQP, the dense-BFGS SQP and scipy's SLSQP."""

import numpy as np
import pytest
from nlp_checks import first_qp_data
from scipy.interpolate import make_interp_spline
from solver_agreement import assert_agrees_with_convex

from pathlife.models import RobotModel
from pathlife.problems import Problem, evaluate, load_problem
from pathlife.problems.path import JointPath
from pathlife.problems.retiming import REST_TOLERANCE
from pathlife.problems.smoothness import limited_to_original
from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers import SolverOptionError, Status, solve
from pathlife.solvers._qp_solvers import QP_SOLVERS
from pathlife.solvers._sqp_hessian import block_diagonal, positive_definite
from pathlife.solvers._sqp_qp import ELASTIC_EQUALITY_TOL, SCREEN_MARGIN, _solve_qp_rows, solve_qp
from pathlife.solvers._sqp_refine import stretched_rest
from pathlife.solvers._start import BROKEN_START_VIOLATION, fallback_start, s_grid_start, solved_from_start
from pathlife.solvers.base import RawResult
from pathlife.solvers.convex_clarabel import ConvexClarabel
from pathlife.solvers.sqp_dense import DampedBFGS
from pathlife.solvers.sqp_sparse import SparseSQP


def test_sqp_epigraph_form_agrees(planar):
    """The epigraph form (no fixed worst joint) reaches the paper form's point (measured: both
    7.352 kh; it stopped at 7.129 kh before the merit's penalty stopped counting slack prices)."""
    paper = evaluate(planar, solve(planar, "sqp-sparse", K=20, form="paper").retiming).worst_life_kh
    epigraph = solve(planar, "sqp-sparse", K=20)   # form="auto": the epigraph form for the worst life
    assert epigraph.extras.get("worst_joint_switches") is not None
    assert epigraph.success
    assert evaluate(planar, epigraph.retiming).worst_life_kh == pytest.approx(paper, rel=2e-3)


def test_sqp_is_never_worse_than_its_start(planar):
    solution = solve(planar, "sqp-sparse", K=20)
    assert solution.success
    assert solution.history[-1].objective <= solution.history[0].objective
    # the cross-layer contracts are typed fields, not extras
    assert solution.refine_rounds is not None and solution.start in ("dp", "original")
    assert not {"x", "last_retiming", "refine_rounds", "start"} & set(solution.extras)
    start = evaluate(planar, planar.original_retiming()).worst_life_kh
    assert evaluate(planar, solution.retiming).worst_life_kh >= start


def test_the_dp_start_reaches_a_longer_life_than_the_papers_start():
    """m16ib-xz at K = 50: from the coarse DP's timing the sparse SQP ends at 41.20 kh, from the
    original timing (the paper's start) at 41.02 kh, another local optimum (measured)."""
    problem = load_problem("m16ib-xz")
    from_dp = solve(problem, "sqp-sparse", K=50)
    from_original = solve(problem, "sqp-sparse", K=50, start="original")
    assert from_dp.success and from_original.success
    assert (from_dp.start, from_original.start) == ("dp", "original")
    assert from_dp.evaluate().feasible
    assert from_dp.evaluate().worst_life_kh > from_original.evaluate().worst_life_kh


def test_a_failed_solve_from_the_dp_start_falls_back_to_the_convex_then_the_original(planar):
    """Whatever goes wrong from the DP's timing, the convex back-end's timing is tried next, then
    the original timing; the message says why each was passed over, and every solve's
    iterations count."""
    nlp = TimeGridNLP(planar, 20, 3, "paper")
    original = nlp.start()
    starts = []

    def solve_from(y0):
        starts.append(y0)
        if not np.array_equal(y0, original):
            return RawResult(Status.MAX_ITER, None, nit=7, message="stopped")
        return RawResult(Status.OPTIMAL, planar.original_retiming(), nit=3, message="converged")

    raw = solved_from_start(nlp, s_grid_start(planar, "dp"), "dp", solve_from)
    assert len(starts) == 3 and np.array_equal(starts[2], original)
    assert not np.allclose(starts[0], starts[1])   # the two s-grid timings differ
    assert raw.status is Status.OPTIMAL and raw.nit == 17 and raw.start == "original"
    assert ("the solve from the DP's timing ended max_iter; the solve from the convex back-end's timing "
            "ended max_iter") in raw.message


def test_the_convex_start_takes_over_where_the_dp_start_fails(planar):
    """The fallback is the convex back-end on the DP's nodes, and a success from it says so."""
    nlp = TimeGridNLP(planar, 20, 3, "paper")
    dp = s_grid_start(planar, "dp")
    fallback = fallback_start(dp)
    assert isinstance(fallback, ConvexClarabel) and fallback.grid.n_nodes == dp.grid.n_nodes
    assert fallback_start(fallback) is None
    starts = []

    def solve_from(y0):
        starts.append(y0)
        status = Status.OPTIMAL if len(starts) == 2 else Status.MAX_ITER
        return RawResult(status, planar.original_retiming(), nit=5, message="done")

    raw = solved_from_start(nlp, dp, "dp", solve_from)
    assert raw.status is Status.OPTIMAL and raw.start == "convex" and raw.nit == 10
    assert "started from the convex back-end's timing (the solve from the DP's timing ended max_iter" in raw.message


def test_a_grid_too_coarse_for_the_dp_timing_starts_from_the_convex_one():
    """m16ib-xz at K = 10: sampled on the time grid the DP's timing has 12 times the original's
    worst damage (measured), so it is no start; the convex back-end's timing is."""
    solution = solve(load_problem("m16ib-xz"), "sqp-sparse", K=10)
    assert solution.success and solution.start == "convex", solution.message
    assert "the DP's timing is worse than the original" in solution.message


def test_the_constructor_refuses_an_unknown_option_name(planar):
    """The one option check is the back-end's own: set up directly, it refuses a name it lacks."""
    with pytest.raises(SolverOptionError, match=r"'sqp-sparse' has no option\(s\) \['verify_rounds'\]"):
        SparseSQP(planar, 10, verify_rounds=2)


def test_an_unknown_start_is_refused(planar):
    with pytest.raises(SolverOptionError, match="start must be one of"):
        solve(planar, "sqp-sparse", K=10, start="convex")


def test_a_shorter_feasible_cycle_time_still_solves(planar):
    faster = planar.replace(cycle_time_s=0.9 * planar.cycle_time_s)
    solution = solve(faster, "sqp-sparse", K=20)
    evaluation = evaluate(faster, solution.retiming)
    assert solution.success and evaluation.feasible
    assert evaluation.motion_time_s == pytest.approx(faster.cycle_time_s)


@pytest.mark.parametrize("name, K", [("planar2-swing", 10), ("m16ib-xz", 20)])
def test_the_evaluator_catches_the_knot_only_violation(name, K):
    """The paper's formulation (interior = 0, no refinement) meets the limits at the knots only;
    at 1 kHz its solution exceeds the torque limit (measured 2.26x on planar2 at K = 10; on m16ib
    at K = 20 1.073x at the converged knot-only point, 1.72x at the iterate where the SQP used to
    stop before Clarabel's stronger equilibration), so the back-end does not call it a success."""
    problem = load_problem(name)
    solution = solve(problem, "sqp-sparse", K=K, interior=0, refine_rounds=0)
    assert not solution.success  # "limits still exceeded between points after 0 refinement rounds"
    knot_only = evaluate(problem, solution.last_retiming)
    assert not knot_only.feasible and max(knot_only.max_torque_ratio) > 1.05


def test_a_non_converged_sqp_says_so_and_returns_the_original(planar):
    solution = solve(planar, "sqp-sparse", K=20, maxiter=3)
    assert solution.status is Status.MAX_ITER
    assert solution.retiming.duration_s == pytest.approx(planar.original_cycle_time_s)


@pytest.mark.parametrize("K", [20, pytest.param(50, marks=pytest.mark.slow)])
def test_the_three_time_grid_back_ends_agree(planar, K):
    """Sparse SQP, dense-BFGS SQP and SLSQP on the same NLP: evaluated worst lives within 0.5 %
    (K = 50, measured: 7.3701, 7.3701, 7.3696 kh; SLSQP needs 823 iterations there, more than
    its default budget of 500, so it is given 2000)."""
    lives = {}
    for solver, options in (("sqp-sparse", {}), ("sqp-dense", {}), ("slsqp", {"maxiter": 2000})):
        solution = solve(planar, solver, K=K, **options)
        assert solution.success, (solver, solution.message)
        lives[solver] = evaluate(planar, solution.retiming).worst_life_kh
    assert max(lives.values()) <= min(lives.values()) * 1.005, lives


def test_damped_bfgs_stays_positive_definite_under_negative_curvature(planar):
    """Powell's damping: a step along which the gradient falls (s.r < 0) still leaves B > 0."""
    bfgs = DampedBFGS(type("NLP", (), {"n": 6, "form": "paper"})())
    rng = np.random.default_rng(0)
    for _ in range(20):
        s = rng.standard_normal(6)
        bfgs._update(s, -s + 0.1 * rng.standard_normal(6))
        assert np.linalg.eigvalsh(0.5 * (bfgs.B + bfgs.B.T)).min() > 0


@pytest.fixture(scope="module")
def planar_sum(planar):
    return planar.replace(objective="sum")


def test_the_sum_objective_gradient_matches_finite_differences(planar_sum, rng):
    nlp = TimeGridNLP(planar_sum, 10, 3, "paper")
    y = nlp.start()
    y[1::4][1:-1] *= 1.0 + rng.normal(0, 0.05, y[1::4][1:-1].size)
    f, g, _ = nlp.objective(y)
    h = 1e-6
    for i in rng.choice(nlp.n_x, 12, replace=False):
        e = np.zeros(nlp.n)
        e[i] = h
        numeric = (nlp.objective(y + e)[0] - nlp.objective(y - e)[0]) / (2 * h)
        assert numeric == pytest.approx(g[i], rel=1e-4, abs=1e-9)
    assert f == pytest.approx(-np.sum(1.0 / nlp.damages(y)[0]) / nlp.sum_ref)


def test_every_time_grid_back_end_maximises_the_sum_of_lives(planar, planar_sum):
    """sqp-sparse, sqp-dense, slsqp and IPOPT on the sum objective, planar2 K = 20: the same
    evaluated sum of lives (measured 26.2900 kh, all four within 1e-6), more than the worst-life
    optimum's sum (25.46 kh) and the original's (20.31 kh), at a lower worst life than the
    worst-life optimum's (6.99 vs 7.35 kh): each objective wins on its own measure."""
    by_worst = evaluate(planar, solve(planar, "sqp-sparse", K=20).retiming)
    sums = {}
    for solver in ("sqp-sparse", "sqp-dense", "slsqp", "ipopt"):
        solution = solve(planar_sum, solver, K=20)
        assert solution.success, (solver, solution.message)
        evaluation = evaluate(planar_sum, solution.retiming)
        assert evaluation.feasible, (solver, evaluation.violations)
        assert evaluation.worst_life_kh < by_worst.worst_life_kh
        sums[solver] = evaluation.sum_life_kh
    assert max(sums.values()) <= min(sums.values()) * 1.001, sums
    assert min(sums.values()) > 1.02 * by_worst.sum_life_kh
    original = evaluate(planar, planar.original_retiming())
    assert min(sums.values()) > 1.2 * original.sum_life_kh


def test_the_sum_objective_has_no_epigraph_form(planar_sum):
    with pytest.raises(SolverOptionError, match="epigraph form is for the worst life"):
        solve(planar_sum, "sqp-sparse", K=10, form="epigraph")


def test_the_screened_qp_is_the_whole_qp(planar, rng):
    """solve_qp gives Clarabel only the rows near their limits at first; its step solves the QP
    with every row (a relaxed QP's solution that meets the rows left out solves the whole one):
    it meets every row and reaches the same QP objective. (The steps themselves differ by up to
    1e-5: the Hessian's floor 1e-6 makes the QP flat in some directions, where that changes the
    objective by 1e-16 and Clarabel's tolerance decides.)"""
    nlp = TimeGridNLP(planar, 20, 3, "paper")
    y = nlp.start()
    y[1:-3:4] *= 1.0 + rng.normal(0.0, 0.02, y[1:-3:4].size)      # off the start, still feasible-ish
    y = nlp.start(y)
    damages = nlp.damages(y)
    f, g, worst = nlp.objective(y, damages)
    c, J = nlp.inequalities(y, damages)
    H = block_diagonal(nlp, positive_definite(nlp.lagrangian_blocks(y, np.zeros(c.size), worst), 1e-6), 1e-6)
    for radius in (0.1, 1.0, 10.0):
        screened = solve_qp(nlp, y, H, g, c, J, radius, 10.0)
        whole = _solve_qp_rows(nlp, y, H, g, c, J, radius, 10.0, np.arange(c.size))
        assert np.count_nonzero(c > -SCREEN_MARGIN) < c.size / 2        # the screen leaves most rows out
        assert (c + J @ screened.step).max() <= 1e-8
        model = [g @ qp.step + 0.5 * qp.step @ (H @ qp.step) for qp in (screened, whole)]
        assert model[0] == pytest.approx(model[1], rel=1e-7, abs=1e-10)
        left_out = c <= -SCREEN_MARGIN
        assert np.all(screened.multipliers[left_out] == 0.0) and whole.multipliers[left_out].max() <= 1e-6


def test_only_the_equalities_the_iterate_misses_get_slacks(planar, monkeypatch):
    """The elastic QP puts slacks p, n on a dynamics row only where E y = e is missed by more than
    ELASTIC_EQUALITY_TOL: a residual the QP solver's own accuracy leaves adds no columns, and a
    row broken by more gets its two slacks, which the step then uses to meet it exactly."""
    nlp = TimeGridNLP(planar, 20, 3, "paper")
    y, H, g, c, J = first_qp_data(nlp)
    seen = []
    monkeypatch.setitem(QP_SOLVERS, "recording", lambda P, q, A, b, n_eq: seen.append(A.shape) or
                        QP_SOLVERS["clarabel"](P, q, A, b, n_eq))
    keep = np.arange(c.size)
    n_w = np.count_nonzero(c > 0.0)
    below = y.copy()
    below[5] += 0.1 * ELASTIC_EQUALITY_TOL          # one dynamics row missed by rounding only
    broken = y.copy()
    broken[5] += 1e-3                                # rows missed by more than the tolerance
    missed = np.flatnonzero(np.abs(nlp.E @ broken - nlp.e) > ELASTIC_EQUALITY_TOL)
    for point in (y, below, broken):
        qp = _solve_qp_rows(nlp, point, H, g, c, J, 1.0, 10.0, keep, "recording")
        assert qp.step is not None
        assert np.abs(nlp.E @ (point + qp.step) - nlp.e).max() <= 1e-7
    assert 0 < missed.size < nlp.E.shape[0]
    assert [cols for _, cols in seen] == [nlp.n + n_w, nlp.n + n_w, nlp.n + n_w + 2 * missed.size]


def _resting_start(nlp, rest_steps):
    """x that rests for rest_steps steps, then moves rest-to-rest to s = 1 with a jerk of
    +a, -a, -a, +a over four equal quarters of the remaining steps, through the NLP's own exact
    dynamics (rows 3k..3k+2 of E x = e: A z_k + B U_k - z_{k+1} = 0)."""
    K = nlp.grid.K
    quarter = (K - rest_steps) // 4
    assert rest_steps + 4 * quarter == K
    x = np.zeros(nlp.n_x)
    x[3::4] = np.concatenate([np.zeros(rest_steps), np.repeat([1.0, -1.0, -1.0, 1.0], quarter)])
    for k in range(K):                         # z_{k+1} is still 0 here, so the rows give A z_k + B U_k
        x[4 * k + 4:4 * k + 7] = nlp.E_x[3 * k:3 * k + 3] @ x
    return x / x[-3]                           # the dynamics are linear: scaled to s_K = 1


def test_a_resting_iterate_moves_to_its_stretched_motion(planar):
    """stretched_rest: an iterate that waits 4 of 24 steps at s = 0 moves to the same motion
    stretched over the cycle (no rest, exact dynamics, no worse); one that does not rest stays."""
    slow = planar.replace(cycle_time_s=2.5 * planar.cycle_time_s)   # the S-curve's peak speed is twice its mean
    nlp = TimeGridNLP(slow, 24, 3, "paper")
    rested = _resting_start(nlp, 4)
    assert nlp.violation(rested) <= 1e-7 and rested[4] == 0.0
    moved = stretched_rest(nlp, rested, nlp.damages(rested), 1e-7)
    assert moved is not None
    y, damages = moved
    assert y[4] > 100 * REST_TOLERANCE                     # it moves in the first step
    assert nlp.violation(y) <= 1e-7
    assert nlp.goal(y, damages) < nlp.goal(rested, nlp.damages(rested))
    assert stretched_rest(nlp, y, damages, 1e-7) is None
    assert stretched_rest(nlp, nlp.start(), nlp.damages(nlp.start()), 1e-7) is None


#: A UR10 move through a via point (rad): J2 and J3 turn back at it.
VIA_MOVE = np.array([[0.0, -1.6, 1.6, -1.5, -1.57, 0.0], [0.9, -1.1, 1.0, -1.3, -1.57, 0.3],
                     [1.8, -1.5, 1.5, -1.5, -1.57, 0.6]])


def ur10_via_problem(ur10: RobotModel, duration_s: float, warp: float = 0.0) -> Problem:
    """The via move as a controller would export it (125 Hz): a quintic through the three poses,
    at rest at both ends, passing the via point without stopping, timed along
    sigma(u) = u - warp sin(2 pi u) / (2 pi) (warp 0: evenly; near 1: slow, rushed, slow)."""
    spline = make_interp_spline([0.0, 0.5, 1.0], VIA_MOVE, k=5, bc_type=([(1, np.zeros(6)), (2, np.zeros(6))],
                                                                          [(1, np.zeros(6)), (2, np.zeros(6))]))
    t = np.arange(0.0, duration_s + 1e-9, 1.0 / 125.0)
    u = t / duration_s
    return Problem(ur10, JointPath.from_samples(t, spline(u - warp * np.sin(2 * np.pi * u) / (2 * np.pi))))


@pytest.mark.slow
def test_a_near_tie_of_the_worst_joint_no_longer_stalls_the_sparse_sqp(ur10):
    """On the UR10 via move J2's and J3's lives nearly tie at the optimum (convex at K = 50:
    87.58 and 87.62 kh, measured). The paper form's fixed worst joint flips between them almost
    every iteration (measured: 73 times in 100) and never converges; the epigraph form, now the
    default, succeeds and reaches the convex optimum within the agreement tolerance of
    test_agreement.py."""
    problem = ur10_via_problem(ur10, 2.4)
    paper = solve(problem, "sqp-sparse", K=50, form="paper", maxiter=100)
    assert paper.status is Status.MAX_ITER and paper.extras["worst_joint_switches"] > 20
    assert_agrees_with_convex(problem, "sqp-sparse", K=50, rtol=0.005)


def test_an_original_that_breaks_the_limits_yields_to_the_dps_timing(ur10):
    """The via move rushed through its middle breaks the speed and torque limits; even with
    start="original" the time-grid back-ends then start from the DP's (feasible) timing, and say
    why; the DP is set up for it."""
    problem = ur10_via_problem(ur10, 1.2, warp=0.9)
    assert not evaluate(problem, problem.original_retiming()).feasible
    nlp = TimeGridNLP(problem, 20, 3, "auto")
    original = nlp.start()
    assert nlp.violation(original) > BROKEN_START_VIOLATION
    starts = []

    def solve_from(y0):
        starts.append(y0)
        return RawResult(Status.OPTIMAL, problem.original_retiming(), nit=1, message="converged")

    raw = solved_from_start(nlp, None, "original", solve_from)
    assert len(starts) == 1 and nlp.violation(starts[0]) < nlp.violation(original)
    assert raw.start == "dp" and "the original timing breaks the limits" in raw.message


@pytest.mark.parametrize(("factors", "K"), [({"jerk_factor": 1.5}, 100), ({"torque_rate_factor": 1.0}, 10)],
                         ids=["jerk", "torque-rate"])
def test_a_rate_limited_problem_starts_from_the_convex_timing(planar, factors, K):
    """The DP's s grid cannot impose jerk or torque-rate limits; the convex back-end's linear
    acceleration can, so its timing on the same coarse grid is the s-grid start there."""
    limited = limited_to_original(planar, **factors)
    assert isinstance(s_grid_start(limited, "dp"), ConvexClarabel)
    solution = solve(limited, "sqp-sparse", K=K)
    assert solution.success and solution.start == "convex", solution.message
    assert "the DP cannot impose" in solution.message


class _FixedBlocks:
    """A stand-in for TimeGridNLP with the given one-step blocks at every point."""

    def __init__(self, blocks: np.ndarray):
        self.blocks = blocks
        self.grid = type("Grid", (), {"K": blocks.shape[0]})()
        self.n = 4 * blocks.shape[0] + 3

    def lagrangian_blocks(self, y, mu, worst):
        return self.blocks


@pytest.mark.parametrize("curvature, expected", [(2.0, 1.0), (0.5, 0.5), (-1.0, None)])
def test_the_sparse_hessian_keeps_the_exact_curvature_along_the_last_move(curvature, expected):
    """sqp-sparse's Hessian is the convexified blocks P scaled by the exact over the convexified
    curvature along the last move, within [CURVATURE_SCALE_MIN, 1]: the paper's P where the
    blocks are convex along it (its eigenvalue 2 here), half of P where the exact curvature is
    half of P's (an eigenvalue 0.5 against a floor of 1 on the move's direction), the least
    share where it is negative; P itself at the first point of a run."""
    from pathlife.solvers.sqp_sparse import CURVATURE_SCALE_MIN, _CurvatureScaled

    K, floor = 3, 1.0
    blocks = np.tile(np.diag([curvature, 5.0, 5.0, 5.0]), (K, 1, 1))   # the move is along each block's first axis
    nlp = _FixedBlocks(blocks)
    convex = block_diagonal(nlp, positive_definite(blocks, floor), floor).toarray()
    hessian = _CurvatureScaled(nlp, floor)
    y = np.zeros(nlp.n)
    assert np.allclose(hessian(y, None, 0).toarray(), convex)
    moved = y.copy()
    moved[0:4 * K:4] = 0.1
    scale = CURVATURE_SCALE_MIN if expected is None else expected
    assert np.allclose(hessian(moved, None, 0).toarray(), scale * convex)
    assert np.allclose(hessian(moved, None, 0).toarray(), scale * convex)   # asked again at the same point
    hessian.restart()   # a new SQP run: the paper's blocks again, whatever the last run's moves
    assert np.allclose(hessian(y, None, 0).toarray(), convex)


@pytest.mark.slow
def test_sqp_sparse_converges_on_a_ur10_move_whose_lagrangian_is_indefinite(ur10_toml, real_arm_motions):
    """The UR10 rest-to-rest move at K = 100, where the convexified blocks alone converged
    linearly to the iteration limit (docs/sqp.md): OPTIMAL, feasible at 1 kHz, within 0.1 % of
    convex's life on the same K."""
    from pathlife.problems.source import problem_from_source

    problem = problem_from_source(robot=str(ur10_toml), motion=str(real_arm_motions["ur10"]["rest_to_rest"]))
    sqp, reference = solve(problem, "sqp-sparse", K=100), solve(problem, "convex", K=100)
    assert sqp.status is Status.OPTIMAL, sqp.message
    evaluation = sqp.evaluate()
    assert evaluation.feasible
    assert evaluation.worst_life_kh == pytest.approx(reference.evaluate().worst_life_kh, rel=1e-3)
