"""Every available back-end against the convex optimum, on both embedded cases (written once,
cvxpy-style; the helper is tests/solver_agreement.py). A new back-end must add its settings here."""

import pytest

from pathlife.solvers import available_solvers

from solver_agreement import assert_agrees_with_convex

#: (K, relative tolerance below the optimum, options) per back-end and case, with the reason.
SETTINGS = {
    # the convex reference itself on a coarser grid: its own discretisation (measured 0.06 %)
    ("convex", "planar2-swing"): (60, 0.005, {}),
    ("convex", "m16ib-xz"): (60, 0.005, {}),
    # the DP: its level grid (measured 0.14 % and 0.3 %)
    ("dp", "planar2-swing"): (60, 0.01, {"levels": 60}),
    ("dp", "m16ib-xz"): (60, 0.01, {"levels": 60}),
    # time-grid back-ends: measured 0.07 % (sqp-sparse, K = 40) and 0.2 % (slsqp, K = 20); on
    # m16ib-xz sqp-sparse 0.34 % at K = 50 (41.20 kh from the DP's timing; 0.77 % from the original)
    ("sqp-sparse", "planar2-swing"): (40, 0.005, {}),
    ("slsqp", "planar2-swing"): (20, 0.005, {}),
    ("sqp-sparse", "m16ib-xz"): (50, 0.005, {}),
    ("slsqp", "m16ib-xz"): (20, 0.01, {}),
    # the dense-BFGS SQP: measured 0.2 % (planar2, K = 20)
    ("sqp-dense", "planar2-swing"): (20, 0.005, {}),
    ("sqp-dense", "m16ib-xz"): (20, 0.01, {}),
    # IPOPT: measured 0.2 % (planar2, K = 20) and 0.65 % (m16ib, K = 50)
    ("ipopt", "planar2-swing"): (20, 0.005, {}),
    ("ipopt", "m16ib-xz"): (50, 0.01, {}),
}
KNOWN_SHORTFALLS = {
    ("sqp-dense", "m16ib-xz"): "40.14 kh at K = 20 (after a restart from its rests), 2.9 % below the optimum: "
                               "the coarse time grid (the sparse SQP at K = 20: 40.49 kh, 2.1 % below) (issue 3)",
    ("slsqp", "m16ib-xz"): "39.97 kh at K = 20, 3.3 % below the optimum: the coarse time grid (K > 30 is too slow)",
}


def _cases():
    for solver in available_solvers():
        for case in ("planar2-swing", "m16ib-xz"):
            reason = KNOWN_SHORTFALLS.get((solver, case))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            yield pytest.param(solver, case, marks=marks, id=f"{solver}-{case}")


@pytest.mark.parametrize("solver, case", list(_cases()))
def test_back_end_reaches_the_convex_optimum(solver, case):
    """Runs every pair, the known shortfalls too (strict xfail: if one starts passing, the test
    says so and the entry must go)."""
    if (solver, case) not in SETTINGS:
        pytest.fail(f"back-end {solver!r} has no agreement settings for {case!r}: add them to SETTINGS")
    K, rtol, options = SETTINGS[(solver, case)]
    assert_agrees_with_convex(case, solver, K=K, rtol=rtol, **options)
