"""The IPOPT peer (CasADi, exact Hessians) on the shared time-grid NLP."""

import numpy as np
import pytest

from pathlife.problems import evaluate, load_problem
from pathlife.solvers import SolverOptionError, Status, solve
from pathlife.solvers.ipopt_casadi import IpoptCasadi


@pytest.fixture(scope="module")
def planar():
    return load_problem("planar2-swing")


def test_ipopt_and_the_sparse_sqp_reach_the_same_point_of_the_same_nlp(planar):
    """Same NLP, two methods: the evaluated lives agree within 0.1 % (measured 0.00 %)."""
    ipopt = solve(planar, "ipopt", K=20)
    sqp = solve(planar, "sqp-sparse", K=20)
    assert ipopt.success and sqp.success
    assert evaluate(planar, ipopt.retiming).worst_life_kh == pytest.approx(
        evaluate(planar, sqp.retiming).worst_life_kh, rel=1e-3)


def test_the_casadi_model_matches_the_shared_nlp(planar):
    """The CasADi constraint function, at a random timing, equals the shared NLP's limit rows."""
    backend = IpoptCasadi(planar, 10, **IpoptCasadi.default_options)
    nlp = backend.nlp
    rng = np.random.default_rng(3)
    y = nlp.start(None)
    y[:nlp.n_x] += 0.01 * rng.standard_normal(nlp.n_x)
    step, theta = backend._locate(y[:nlp.n_x])
    import casadi as ca
    g = np.asarray(ca.Function("g", [backend._model["x"], backend._model["p"]], [backend._model["g"]])(
        backend._lifted(y, theta), backend._coulomb(y, step))).ravel()
    n, n_p = planar.robot.n_joints, nlp.grid.step.size
    limits = g[-4 * n * n_p:].reshape(n_p, 4, n)
    c, _ = nlp.inequalities(y)
    up, down, speed = c[:3 * n * n_p].reshape(3, n_p, n)
    assert np.allclose(limits[:, 0], up, atol=1e-6) and np.allclose(limits[:, 1], down, atol=1e-6)
    assert np.allclose(np.maximum(limits[:, 2], limits[:, 3]), speed, atol=1e-6)


def test_refinement_pins_points_at_the_kinks_of_the_m16ib_path():
    """Fixed-time points let the optimum slide a torque kink into another gap; pinned-in-s
    points hold it: the result passes the dense check and the 1 kHz evaluator. (K = 20: two
    rounds, three points pinned; at K = 10 IPOPT's point has needed none since the path rows
    stopped repeating the knots' equalities and bounds.)"""
    problem = load_problem("m16ib-xz")
    solution = solve(problem, "ipopt", K=20)
    assert solution.success, solution.message
    assert evaluate(problem, solution.retiming).feasible
    assert solution.refine_rounds >= 1


def test_a_non_converged_ipopt_says_so_and_keeps_the_original(planar):
    solution = solve(planar, "ipopt", K=20, maxiter=3)
    assert solution.status is Status.MAX_ITER
    assert solution.retiming.duration_s == pytest.approx(planar.original_cycle_time_s)
    assert "Maximum_Iterations_Exceeded" in solution.message


def test_ipopt_options_must_be_a_dict(planar):
    with pytest.raises(SolverOptionError, match="dict of IPOPT options"):
        solve(planar, "ipopt", K=10, ipopt="mumps")
