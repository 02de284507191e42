"""The IPOPT peer (CasADi, exact Hessians) on the shared time-grid NLP."""

import numpy as np
import pytest

from pathlife.problems import evaluate, load_problem
from pathlife.solvers import SolverOptionError, Status, solve
from pathlife.solvers.ipopt_casadi import IpoptCasadi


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


def test_ipopts_local_infeasibility_is_an_error_not_a_proof(planar):
    """IPOPT's Infeasible_Problem_Detected is a point where it could not reduce the violation
    (seen: a segment with moving ends, under its original's jerk, whose original meets every
    limit): reported ERROR with that reason, never INFEASIBLE, which means proven."""
    backend = IpoptCasadi(planar, 10, **IpoptCasadi.default_options)
    y = backend.nlp.start(None)
    raw = backend._judge(y, "Infeasible_Problem_Detected", 7, (np.inf, np.inf))
    assert raw.status is Status.ERROR and "not a proof" in raw.message


def test_refinement_pins_points_at_the_kinks_of_the_m16ib_path():
    """Fixed-time points let the optimum slide a torque kink into another gap; pinned-in-s
    points hold it: the result passes the dense check and the 1 kHz evaluator after at least
    one refinement round (K = 20, from the default start)."""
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


def test_ipopt_starts_where_the_sparse_sqp_starts(planar):
    """Both sides of a ratio start from the same point: the DP's timing by default, the
    original with start="original" (the same option, values and default as sqp-sparse's)."""
    from pathlife.solvers.sqp_sparse import SparseSQP
    assert IpoptCasadi.default_options["start"] == SparseSQP.default_options["start"] == "dp"
    assert IpoptCasadi.option_rules["start"] == SparseSQP.option_rules["start"]
    from_dp, from_original = solve(planar, "ipopt", K=20), solve(planar, "ipopt", K=20, start="original")
    assert from_dp.success and from_original.success
    assert from_dp.start == "dp" and "started from the DP's timing" in from_dp.message
    assert from_original.start == "original"


def test_one_casadi_model_serves_every_solve_of_the_same_shape():
    """Coulomb updates change a parameter, not the model: a rebuild happens only when the
    shape changes (points pinned or added, or a pinned point's step moved), so no build is
    for the points and steps of the model before it."""
    problem = load_problem("m16ib-xz")
    backend = IpoptCasadi(problem, 20, **IpoptCasadi.default_options)
    shapes, build = [(backend.nlp.grid.step.size, 0, ())], backend._build     # the set-up's model

    def counted(pin_step):
        shapes.append((backend.nlp.grid.step.size, backend._pinned_s.size, tuple(pin_step)))
        build(pin_step)
    backend._build = counted
    solution = backend.solve()
    assert solution.status.success, solution.message
    assert all(a != b for a, b in zip(shapes, shapes[1:], strict=False)), shapes


def test_casadis_blas_runs_on_one_thread(planar):
    """MUMPS calls the OpenBLAS bundled with CasADi; after a solve it is set to one thread
    (read back from OpenBLAS itself)."""
    import ctypes
    from pathlib import Path

    import casadi as ca
    solve(planar, "ipopt", K=10)
    found = sorted(Path(ca.__file__).parent.glob("libcasadi-tp-openblas.so*"))
    if not found:
        pytest.skip("this CasADi build does not bundle OpenBLAS")
    assert ctypes.CDLL(str(found[0])).openblas_get_num_threads() == 1


def test_the_configuration_names_the_peers_settings():
    """One line for the bench's table: the settings a solve under these options would use."""
    import casadi as ca
    line = IpoptCasadi.configuration({})
    for part in ("MUMPS", "exact Hessian", "mu_init 0.0001", "bound_push 1e-08", "start dp", "BLAS threads 1",
                 f"CasADi {ca.__version__}", "IPOPT 3."):
        assert part in line, (part, line)
    assert "\n" not in line
    other = IpoptCasadi.configuration({"start": "original", "ipopt": {"linear_solver": "ma27", "mu_init": 0.1}})
    assert "start original" in other and "MA27" in other and "mu_init 0.1 (warm re-solves 0.1)" in other


@pytest.mark.parametrize("option, value", [("mu_init", 0.0), ("bound_push", -1e-8), ("bound_frac", 0.9)])
def test_barrier_settings_outside_ipopts_ranges_are_refused(planar, option, value):
    with pytest.raises(SolverOptionError, match=f"option {option} must be a finite number > 0"):
        solve(planar, "ipopt", K=10, **{option: value})
