"""Every available back-end against the convex optimum, on both embedded cases (written once,
cvxpy-style; the helper is tests/solver_agreement.py). A new back-end must add its settings here."""

import pytest
from solver_agreement import assert_agrees_with_convex

from pathlife.solvers import available_solvers

#: (K, relative tolerance below the optimum, options) per back-end and case, with the reason.
SETTINGS = {
    # the convex reference itself on a coarser grid: its own discretisation (measured 0.06 %)
    ("convex", "planar2-swing"): (60, 0.005, {}),
    ("convex", "m16ib-xz"): (60, 0.005, {}),
    # the DP: its level grid (measured 0.14 % and 0.3 %)
    ("dp", "planar2-swing"): (60, 0.01, {"levels": 60}),
    ("dp", "m16ib-xz"): (60, 0.01, {"levels": 60}),
    # time-grid back-ends: measured 0.07 % (sqp-sparse, K = 40) and 0.2 % (slsqp, K = 20); on
    # m16ib-xz sqp-sparse 0.34 % at K = 50 (41.20 kh from the DP's timing; 0.77 % from the original),
    # slsqp 0.42 % at K = 50 (41.17 kh in 40 s; at K = 20 the coarse grid left it 3.3 % below)
    ("sqp-sparse", "planar2-swing"): (40, 0.005, {}),
    ("slsqp", "planar2-swing"): (20, 0.005, {}),
    ("sqp-sparse", "m16ib-xz"): (50, 0.005, {}),
    # slsqp on m16ib-xz needs more than its default 500 iterations per run since the still J4
    # lost its Coulomb chatter (the NLP is a little different; the optimum is the same)
    ("slsqp", "m16ib-xz"): (50, 0.01, {"maxiter": 1000}),
    # the dense-BFGS SQP: measured 0.2 % (planar2, K = 20) and 0.63 % (m16ib, K = 50: 41.08 kh in
    # 37 s; at K = 20 the coarse grid left it 2.9 % below)
    ("sqp-dense", "planar2-swing"): (20, 0.005, {}),
    ("sqp-dense", "m16ib-xz"): (50, 0.01, {}),
    # IPOPT: measured 0.2 % (planar2, K = 20) and 0.65 % (m16ib, K = 50)
    ("ipopt", "planar2-swing"): (20, 0.005, {}),
    ("ipopt", "m16ib-xz"): (50, 0.01, {}),
}


#: The dense back-ends at K = 50 on the M-16iB take tens of seconds each: the slow tier.
SLOW = {("sqp-dense", "m16ib-xz"), ("slsqp", "m16ib-xz"), ("ipopt", "m16ib-xz")}


@pytest.mark.parametrize("solver, case", [
    pytest.param(solver, case, id=f"{solver}-{case}", marks=[pytest.mark.slow] if (solver, case) in SLOW else [])
    for solver in available_solvers() for case in ("planar2-swing", "m16ib-xz")])
def test_back_end_reaches_the_convex_optimum(solver, case):
    """Every available back-end on both cases; one without settings here fails."""
    if (solver, case) not in SETTINGS:
        pytest.fail(f"back-end {solver!r} has no agreement settings for {case!r}: add them to SETTINGS")
    K, rtol, options = SETTINGS[(solver, case)]
    assert_agrees_with_convex(case, solver, K=K, rtol=rtol, **options)
