"""The convex reference (s grid, cvxpy + Clarabel)."""

import dataclasses

import numpy as np
import pytest
from conic_reference import assert_direct_model_meets_cvxpy

from pathlife.models import RobotModel
from pathlife.models.errors import ProblemError
from pathlife.problems import Problem, evaluate, load_problem
from pathlife.problems.s_grid import SGrid
from pathlife.solvers import SolverOptionError, Status, solve
from pathlife.solvers.convex_clarabel import ConvexClarabel


@pytest.fixture(scope="module")
def planar_solution(planar):
    return solve(planar, "convex", K=60)


def test_solution_is_feasible_at_1khz_and_better_than_the_original(planar, planar_solution):
    assert planar_solution.success, planar_solution.message
    evaluation = evaluate(planar, planar_solution.retiming)
    original = evaluate(planar, planar.original_retiming())
    assert evaluation.feasible, evaluation.violations
    assert evaluation.worst_life_kh > 1.2 * original.worst_life_kh  # measured +30.6 %
    assert evaluation.motion_time_s <= planar.cycle_time_s
    assert planar_solution.is_optimal()


def test_the_grid_damage_agrees_with_the_evaluator(planar, planar_solution):
    """The transcription's Simpson damage and the 1 kHz evaluator see the same lives (0.5 %)."""
    grid_life_kh = planar.cycle_time_s / planar_solution.extras["grid_damage"] / 1000.0
    evaluation = evaluate(planar, planar_solution.retiming)
    assert grid_life_kh == pytest.approx(list(evaluation.life_kh.values()), rel=5e-3)


def test_m16ib_xz_gain_and_limits(xz):
    solution = solve(xz, "convex", K=40)
    evaluation = evaluate(xz, solution.retiming)
    original = evaluate(xz, xz.original_retiming())
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    assert evaluation.worst_life_kh > 1.3 * original.worst_life_kh  # measured +37.6 % at K = 40
    assert max(evaluation.max_torque_ratio) > 0.99                  # it uses the torque it has


def test_viscous_friction_is_handled_by_scp(xz):
    """Each SCP step's restriction contains the previous iterate, so the objective never rises
    (m16ib-xz at K = 60: its torque limits bind where viscous friction acts, two steps)."""
    objectives = [h.objective for h in solve(xz, "convex", K=60).history]
    assert len(objectives) >= 2
    assert all(b <= a * (1 + 1e-6) for a, b in zip(objectives, objectives[1:], strict=False))


@pytest.mark.parametrize("K", [20, 60])
def test_the_step_the_scp_does_not_take_would_not_gain(xz, K):
    """The SCP stops when the priced tangent gap (ConvexClarabel._tangent_gap) is below scp_tol
    of the objective: one more step, the restriction at the final solution on the final check
    points, improves the objective by at most that (first order; twice it allowed)."""
    backend = ConvexClarabel(xz, K)
    raw = backend.solve()
    assert raw.status is Status.OPTIMAL, raw.message
    final = raw.objective / backend.d_ref
    backend._b_tangent, backend._a_tangent = raw.extras["b"], None
    further = backend.conic_model().solve(backend._settings)
    assert further.status is Status.OPTIMAL
    assert further.objective >= final * (1.0 - 2.0 * backend.options["scp_tol"])


def test_more_cycle_time_never_shortens_the_life(planar):
    lives = [evaluate(planar, solve(planar.replace(cycle_time_s=f * planar.cycle_time_s), "convex", K=40).retiming)
             .worst_life_kh for f in (0.9, 1.0, 1.2)]
    assert lives[0] <= lives[1] * (1 + 1e-4) and lives[1] <= lives[2] * (1 + 1e-4)


def test_a_shorter_feasible_cycle_still_solves(planar):
    faster = planar.replace(cycle_time_s=0.9 * planar.cycle_time_s)
    solution = solve(faster, "convex", K=40)
    evaluation = evaluate(faster, solution.retiming)
    assert solution.success and evaluation.feasible
    assert evaluation.motion_time_s <= faster.cycle_time_s


def test_an_impossible_cycle_time_is_a_status_and_returns_the_original(planar):
    rushed = planar.replace(cycle_time_s=0.3 * planar.cycle_time_s)
    solution = solve(rushed, "convex", K=30)
    assert solution.status is Status.INFEASIBLE and "cycle time" in solution.message
    assert solution.retiming.duration_s == pytest.approx(planar.original_cycle_time_s)


def test_a_load_beyond_the_torque_limit_is_infeasible_whatever_the_timing(planar):
    robot = planar.robot
    weak = RobotModel(robot.model.copy(), [dataclasses.replace(robot.drives[0], torque_max_nm=50.0),
                                           robot.drives[1]], robot.tool_frame, "weak")
    solution = solve(Problem(weak, planar.path), "convex", K=20)
    assert solution.status is Status.INFEASIBLE


@pytest.mark.parametrize("case", ["planar2-swing", "m16ib-xz"])
def test_the_direct_conic_model_reaches_cvxpys_optimum(case):
    """The model assembled directly for Clarabel (weight-folded power cones) and the same rows
    stated in cvxpy (its SOC forms and its exact SOC tower for |tau|^(10/3)) have the same
    optimum: objective within 1e-6 relative (measured 1e-9 and below), b within 1e-4 of its
    largest value (measured 2e-5; where the optimum is flat b is not unique to more)."""
    assert_direct_model_meets_cvxpy(ConvexClarabel(load_problem(case), 20))


#: Clarabel settings under which it stops early and calls it AlmostSolved (loose reduced
#: tolerances, few iterations).
EARLY_STOP = {"max_iter": 20, **{f"reduced_tol_{name}": 1e-1
                                 for name in ("gap_abs", "gap_rel", "feas", "ktratio", "infeas_abs", "infeas_rel")}}


def _early_settings():
    import clarabel

    early = clarabel.DefaultSettings()
    early.verbose = False
    for name, value in EARLY_STOP.items():
        setattr(early, name, value)
    return early


def test_an_almost_solved_answer_is_solved_again_through_cvxpy(planar):
    """A Clarabel try that ends AlmostSolved (here: stopped early, with loose reduced
    tolerances) is not kept as OPTIMAL_INACCURATE while the cvxpy form solves the model."""
    import clarabel

    model = ConvexClarabel(planar, 30).conic_model()
    early = _early_settings()
    assert clarabel.DefaultSolver(*model.clarabel_data(), early).solve().status == clarabel.SolverStatus.AlmostSolved
    answer = model.solve((early,))
    assert answer.status is Status.OPTIMAL and answer.settings is None   # the cvxpy form's


def test_an_almost_solved_answer_ends_the_tries_where_the_caller_allows_it(planar):
    """Where OPTIMAL_INACCURATE is accepted, the first AlmostSolved answer is kept as it is: no
    further try, no cvxpy form."""
    model = ConvexClarabel(planar, 30).conic_model()
    early = _early_settings()
    answer = model.solve((early,), accept=(Status.OPTIMAL, Status.OPTIMAL_INACCURATE))
    assert answer.status is Status.OPTIMAL_INACCURATE and answer.settings is early   # no cvxpy form


def test_the_scp_goes_on_from_almost_solved_steps_but_never_ends_on_one(planar, monkeypatch):
    """Under settings that leave every Clarabel try AlmostSolved, a step that cannot end the SCP
    (the first on its check points) goes on from that answer, and every step that could end it
    is solved on through the cvxpy form: the answer is OPTIMAL with the default run's life,
    and the cvxpy form is called for fewer steps than the SCP took."""
    from pathlife.solvers import _conic

    calls = []
    through_cvxpy = _conic.ConicModel._solve_through_cvxpy
    monkeypatch.setattr(_conic.ConicModel, "_solve_through_cvxpy",
                        lambda model, deadline: calls.append(1) or through_cvxpy(model, deadline))
    reference = solve(planar, "convex", K=30)
    calls.clear()
    lazy = solve(planar, "convex", K=30, clarabel=EARLY_STOP)
    assert reference.status is Status.OPTIMAL and lazy.status is Status.OPTIMAL
    assert 0 < len(calls) < lazy.nit
    assert lazy.evaluate().worst_life_kh == pytest.approx(reference.evaluate().worst_life_kh, rel=1e-5)


def test_a_try_that_solved_where_the_first_stopped_short_goes_first(planar):
    """Where the first try stops short (here: its iteration limit) and a later one solves the
    model, that later try leads for the next step's model (its neighbour), so the stopped try
    is not paid again at every step."""
    import clarabel

    backend = ConvexClarabel(planar, 30)
    short = clarabel.DefaultSettings()
    short.verbose, short.max_iter = False, 2
    solving = backend._setup_settings[0]
    backend._settings, backend._clarabel_s = (short, solving), 0.0   # as _solve sets them
    answer = backend._conic_solve(backend.conic_model())
    assert answer.status is Status.OPTIMAL and answer.settings is solving
    assert backend._settings == (solving, short)


def test_the_clarabel_option_applies_to_every_try_and_tries_it_makes_alike_run_once():
    """The `clarabel` option goes on top of each of TRIES; tries it makes identical, or alike
    but for settings that do nothing (the equilibration's passes where it is off), run once."""
    from pathlife.solvers._conic import TRIES, clarabel_settings

    assert len(clarabel_settings(None, False)) == len(TRIES)
    unequilibrated = [t for t in TRIES if t.get("equilibrate_enable", True) is False]
    off = clarabel_settings({"equilibrate_enable": False}, False)
    distinct = {tuple(sorted((k, v) for k, v in t.items() if not k.startswith("equilibrate_")))
                for t in TRIES}
    assert len(unequilibrated) < len(off) == len(distinct) < len(TRIES)
    assert all(not s.equilibrate_enable for s in off)
    fixed = clarabel_settings({"equilibrate_enable": False, "iterative_refinement_enable": True,
                               "max_step_fraction": 0.9}, False)
    assert len(fixed) == 1 and fixed[0].iterative_refinement_enable and fixed[0].max_step_fraction == 0.9


def test_an_unknown_clarabel_setting_is_a_clear_error(planar):
    with pytest.raises(SolverOptionError, match="no setting 'tol_gap'"):
        solve(planar, "convex", K=10, clarabel={"tol_gap": 1e-9})


def test_s_grid_refuses_bad_sizes(planar):
    with pytest.raises(ProblemError, match="odd"):
        SGrid(planar, 10, interior=2)


def test_s_grid_retiming_is_exact(planar):
    """On every interval s(t) is the exact quadratic: s at the breakpoints is the node."""
    grid = SGrid(planar, 15)
    b = np.linspace(1.0, 2.0, 15) / planar.cycle_time_s ** 2
    retiming = grid.retiming(b)
    s, sd, _ = retiming.sample(retiming.s_of_t.x)
    assert s == pytest.approx(grid.s, abs=1e-12)
    assert sd ** 2 == pytest.approx(b, rel=1e-9)


def test_the_default_points_per_interval_judge_the_life_as_finer_ones_do(planar):
    """interior_points(K) is chosen by the judged life: on a fine grid one interior point
    gives the life five points give, at 1 kHz, to 1e-4 relative."""
    from pathlife.solvers.convex_clarabel import FINE_GRID_NODES
    default = solve(planar, "convex", K=FINE_GRID_NODES)
    finer = solve(planar, "convex", K=FINE_GRID_NODES, interior=5)
    assert default.success and finer.success
    assert default.evaluate().feasible
    assert default.evaluate().worst_life_kh == pytest.approx(finer.evaluate().worst_life_kh, rel=1e-4)


def test_the_coarse_start_reaches_the_optimum_of_the_original_start(xz, monkeypatch):
    """From COARSE_START_MIN_NODES the SCP starts at a coarser grid's optimum: it reaches the
    optimum the start at the original timing reaches, to the SCP's tolerance (lowered here so
    that K = 100 takes that path, on 10 coarse nodes)."""
    from pathlife.solvers import convex_clarabel
    plain = solve(xz, "convex", K=100)
    monkeypatch.setattr(convex_clarabel, "COARSE_START_MIN_NODES", 100)
    coarse = solve(xz, "convex", K=100)
    assert plain.success and coarse.success, (plain.message, coarse.message)
    assert "started at the optimum on 10 nodes" in coarse.message
    assert "started at" not in plain.message
    assert coarse.objective == pytest.approx(plain.objective, rel=2.0 * ConvexClarabel.default_options["scp_tol"])
    assert coarse.evaluate().feasible
