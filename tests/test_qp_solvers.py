"""The QP-solver registry of sqp-sparse (solvers/_qp_solvers.py): every installed QP solver
solves a small QP to its known optimum and the SQP's own QP to Clarabel's objective; one that is
not installed is refused with what to install."""

import numpy as np
import pytest
import scipy.sparse as sp
from nlp_checks import first_qp_data

from pathlife.problems import load_problem
from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers import SolverOptionError, _qp_solvers, solve
from pathlife.solvers._qp_solvers import QP_SOLVERS, registry
from pathlife.solvers._sqp_qp import _solve_qp_rows

#: The accuracy every solver is asked for (1e-8) with room for the scaling of the rows.
TOL = 1e-6


def _small_qp():
    """min 1/2 (x0^2 + 2 x1^2 + 3 x2^2) - x0 - x1 - x2  s.t.  x0 + x1 + x2 = 1,  x0 <= 0.2,
    x1 <= 0.9, -x2 <= 5, in Clarabel's form (P upper triangle, equality first), and its optimum
    from the KKT system of the active set {equality, x0 <= 0.2}: x0 = 0.2, 2 x1 - 1 + y = 0,
    3 x2 - 1 + y = 0, x1 + x2 = 0.8 -> x1 = 0.48, x2 = 0.32, y = 0.04, z0 = 1 - 0.2 - y = 0.76."""
    P = sp.triu(sp.diags([1.0, 2.0, 3.0])).tocsc()
    q = -np.ones(3)
    A = sp.csc_matrix(np.array([[1.0, 1.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]))
    b = np.array([1.0, 0.2, 0.9, 5.0])
    return P, q, A, b, np.array([0.2, 0.48, 0.32]), np.array([0.76, 0.0, 0.0])


@pytest.mark.parametrize("name", sorted(QP_SOLVERS))
def test_each_installed_qp_solver_reaches_the_known_optimum(name):
    P, q, A, b, x_star, z_star = _small_qp()
    outcome = QP_SOLVERS[name](P, q, A, b, 1)
    assert outcome.usable, outcome.status
    np.testing.assert_allclose(outcome.x, x_star, atol=TOL)
    np.testing.assert_allclose(outcome.z[1:], z_star, atol=TOL)   # the inequality rows' multipliers


@pytest.fixture(scope="module")
def sqp_qp():
    """The first QP of the SQP on planar2-swing (K = 20), every row kept."""
    planar = load_problem("planar2-swing")
    nlp = TimeGridNLP(planar, 20, 3, "epigraph")
    return (nlp, *first_qp_data(nlp))


#: ProxQP stops short of 1e-8 on the SQP's QP (its status says so, and the SQP then retries in a
#: smaller trust region or ends with ERROR): it is offered, not recommended.
SHORT_OF_THE_SQP_QP = {"proxqp": "ProxQP does not reach 1e-8 on the SQP's QP (planar2-swing K = 20)"}


SQP_QP_CASES = [pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=SHORT_OF_THE_SQP_QP[name]))
                if name in SHORT_OF_THE_SQP_QP else name for name in sorted(QP_SOLVERS)]


@pytest.mark.parametrize("name", SQP_QP_CASES)
def test_each_installed_qp_solver_solves_the_sqp_qp_as_clarabel_does(name, sqp_qp):
    nlp, y, H, g, c, J = sqp_qp
    rows = np.arange(c.size)
    qp, reference = (_solve_qp_rows(nlp, y, H, g, c, J, 1.0, 10.0, rows, solver) for solver in (name, "clarabel"))
    assert qp.step is not None, qp.status
    model = [g @ r.step + 0.5 * r.step @ (H @ r.step) for r in (qp, reference)]
    assert model[0] == pytest.approx(model[1], rel=TOL, abs=1e-9)
    assert (c + J @ qp.step).max() <= TOL


def test_a_qp_solver_that_is_not_installed_is_refused_with_what_to_install(monkeypatch):
    found, missing = registry(lambda module: None if module == "piqp" else object())
    assert "piqp" not in found and missing["piqp"] == "qp_solver 'piqp' is not installed: pip install piqp"
    monkeypatch.setattr(_qp_solvers, "UNAVAILABLE_QP_SOLVERS", missing)
    with pytest.raises(SolverOptionError, match="pip install piqp"):
        solve(load_problem("planar2-swing"), "sqp-sparse", K=10, qp_solver="piqp")


def test_an_unknown_qp_solver_is_refused_with_the_choices():
    with pytest.raises(SolverOptionError, match="qp_solver.*one of"):
        solve(load_problem("planar2-swing"), "sqp-sparse", K=10, qp_solver="gurobi-ish")


def test_clarabel_takes_its_unrefined_answer_only_when_solved(sqp_qp, monkeypatch):
    """Clarabel's first try skips iterative refinement and is taken only when Solved; a first
    try that ends short of Solved (here: its iteration limit) is solved again with refinement,
    to the same QP objective as the refined solve alone."""
    nlp, y, H, g, c, J = sqp_qp
    rows = np.arange(c.size)

    def model(qp):
        return g @ qp.step + 0.5 * qp.step @ (H @ qp.step)
    unrefined, refined = _qp_solvers.CLARABEL_TRIES[0][0], _qp_solvers.CLARABEL_TRIES[1]
    assert unrefined["iterative_refinement_enable"] is False
    first = _solve_qp_rows(nlp, y, H, g, c, J, 1.0, 10.0, rows)
    monkeypatch.setattr(_qp_solvers, "CLARABEL_TRIES", (refined,))
    reference = _solve_qp_rows(nlp, y, H, g, c, J, 1.0, 10.0, rows)
    monkeypatch.setattr(_qp_solvers, "CLARABEL_TRIES", (({**unrefined, "max_iter": 2}, False), refined))
    fallback = _solve_qp_rows(nlp, y, H, g, c, J, 1.0, 10.0, rows)
    assert first.status == "Solved" and reference.status == fallback.status == "Solved"
    assert model(first) == pytest.approx(model(reference), rel=TOL, abs=1e-9)
    assert model(fallback) == model(reference)
