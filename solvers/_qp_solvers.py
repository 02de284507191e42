"""The QP solvers sqp-sparse can hand its subproblem to, one function each with one signature.

Every function solves the same convex QP in Clarabel's form

    min 1/2 x^T P x + q^T x   s.t.   A[:n_eq] x = b[:n_eq],   A[n_eq:] x <= b[n_eq:]

with P the upper triangle of a symmetric positive semidefinite matrix (scipy.sparse CSC), and
returns a QPOutcome: the primal x, the duals z stacked like A's rows (z >= 0 on the inequality
rows), and a status whose `usable` says whether the step may be taken. QP_SOLVERS holds the
solvers installed here, filled at import; UNAVAILABLE_QP_SOLVERS names the others with the
reason they are missing, so an option asking for one is refused with that reason.

Clarabel is called directly (a chain of settings, CLARABEL_TRIES below); the others
through qpsolvers' `solve_problem`, which gives them one API, at the accuracy Clarabel stops at
by default (1e-8 absolute), so that a step does not change with the solver beyond it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib.util import find_spec

import numpy as np
import scipy.sparse as sp

from .base import SolverOptionError

#: A QP iterate a solver stopped on short of its tolerance (Clarabel's InsufficientProgress,
#: another solver's iteration limit) is still used as a step when it meets the QP's own
#: constraints to this accuracy (the SQP's line search then judges the step).
QP_FEASIBILITY_TOL = 1e-8

#: The absolute and relative accuracy asked of the solvers reached through qpsolvers: Clarabel's
#: default feasibility and gap tolerances, so that every solver stops at the same accuracy.
QP_ACCURACY = 1e-8


@dataclass
class QPOutcome:
    x: np.ndarray | None
    z: np.ndarray | None    # duals in A's row order (equalities first)
    status: str
    usable: bool


def feasible(A: sp.csc_matrix, b: np.ndarray, n_eq: int, x: np.ndarray) -> bool:
    """Whether x meets A x = b (first n_eq rows) and A x <= b (the rest) to QP_FEASIBILITY_TOL."""
    if x is None or not np.all(np.isfinite(x)):
        return False
    residual = A @ x - b
    return bool(np.abs(residual[:n_eq]).max(initial=0.0) <= QP_FEASIBILITY_TOL
                and residual[n_eq:].max(initial=0.0) <= QP_FEASIBILITY_TOL)


#: A strong Ruiz equilibration (50 passes, scalings in [1e-8, 1e8]): the limit rows' gradients
#: span many decades (a joint that barely moves next to one at its torque limit), and with
#: Clarabel's defaults it calls some box-bounded QPs of the embedded cases DualInfeasible.
STRONG_EQUILIBRATION = {"equilibrate_max_iter": 50, "equilibrate_min_scaling": 1e-8, "equilibrate_max_scaling": 1e8}

#: Clarabel's tries, in order: (settings, whether an answer short of Solved is taken).
#: The first uses no equilibration and no iterative refinement of the KKT solves, and is taken
#: only when Clarabel reports Solved (its residuals and gap within the same tolerances as with
#: refinement). On QPs dumped from sqp-sparse runs on the embedded cases and two arms it was
#: Solved far more often than with the strong equilibration or Clarabel's own, in less time:
#: the QP is already scaled by the NLP, and an equilibration on top mostly made its KKT solves
#: stall (NumericalError, AlmostSolved); the refinement was most of each solve's time, growing
#: with K (docs/sqp.md, "The QP's tries", has the counts). Otherwise the QP is solved again
#: with refinement, in the strong equilibration and then Clarabel's, whose AlmostSolved and
#: feasible InsufficientProgress answers are taken too. Taking the unrefined AlmostSolved
#: answers as well was faster on some grids and far slower on others (more SQP iterations).
CLARABEL_TRIES = (({"equilibrate_enable": False, "iterative_refinement_enable": False}, False),
                  (STRONG_EQUILIBRATION, True), ({}, True))


def clarabel_qp(P: sp.csc_matrix, q: np.ndarray, A: sp.csc_matrix, b: np.ndarray, n_eq: int) -> QPOutcome:
    """Clarabel (interior point, sparse LDL^T of the KKT system), each of CLARABEL_TRIES in turn."""
    import clarabel

    cones = [clarabel.ZeroConeT(n_eq), clarabel.NonnegativeConeT(A.shape[0] - n_eq)]
    for options, inexact_taken in CLARABEL_TRIES:
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        for name, value in options.items():
            setattr(settings, name, value)
        solution = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        status = str(solution.status)
        x = np.asarray(solution.x)
        if status == "InsufficientProgress" and feasible(A, b, n_eq, x):
            status = "InsufficientProgress (feasible iterate used)"
        if status == "Solved" or (inexact_taken and (status == "AlmostSolved"
                                                     or status.startswith("InsufficientProgress ("))):
            return QPOutcome(x, np.asarray(solution.z), status, True)
    return QPOutcome(None, None, status, False)


def _through_qpsolvers(solver: str, P, q, A, b, n_eq: int, **settings) -> QPOutcome:
    """The QP handed to `solver` through qpsolvers.solve_problem (full symmetric P, equalities
    and inequalities apart); a solution qpsolvers reports not found is still used when it is
    feasible (as Clarabel's InsufficientProgress is), else the QP counts as failed."""
    import qpsolvers

    A = sp.csc_matrix(A)
    full_P = sp.csc_matrix(P + sp.triu(P, k=1).T)
    problem = qpsolvers.Problem(full_P, q, G=A[n_eq:], h=b[n_eq:], A=A[:n_eq], b=b[:n_eq])
    solution = qpsolvers.solve_problem(problem, solver=solver, **settings)
    x = None if solution.x is None else np.asarray(solution.x)
    if not solution.found:
        if solution.z is None or solution.y is None or not feasible(A, b, n_eq, x):
            return QPOutcome(None, None, f"{solver}: not solved", False)
        return QPOutcome(x, np.concatenate([solution.y, solution.z]), f"{solver}: not solved (feasible iterate used)",
                         True)
    return QPOutcome(x, np.concatenate([solution.y, solution.z]), f"{solver}: solved", True)


def piqp_qp(P, q, A, b, n_eq: int) -> QPOutcome:
    """PIQP (proximal interior point, sparse LDL^T)."""
    return _through_qpsolvers("piqp", P, q, A, b, n_eq, backend="sparse", eps_abs=QP_ACCURACY, eps_rel=QP_ACCURACY)


def proxqp_qp(P, q, A, b, n_eq: int) -> QPOutcome:
    """ProxSuite's ProxQP (proximal augmented Lagrangian, sparse back-end). Its duality gap is
    checked too: by default it stops on the residuals alone, with an active row's slack 1e-6."""
    return _through_qpsolvers("proxqp", P, q, A, b, n_eq, backend="sparse", eps_abs=QP_ACCURACY, eps_rel=0.0,
                              check_duality_gap=True, eps_duality_gap_abs=QP_ACCURACY, eps_duality_gap_rel=0.0)


def osqp_qp(P, q, A, b, n_eq: int) -> QPOutcome:
    """OSQP (ADMM, one sparse factorisation), polished to the active set's exact solution."""
    return _through_qpsolvers("osqp", P, q, A, b, n_eq, eps_abs=QP_ACCURACY, eps_rel=QP_ACCURACY, polishing=True,
                              max_iter=100_000)


def qpalm_qp(P, q, A, b, n_eq: int) -> QPOutcome:
    """QPALM (proximal augmented Lagrangian, sparse LDL^T updates)."""
    return _through_qpsolvers("qpalm", P, q, A, b, n_eq, eps_abs=QP_ACCURACY, eps_rel=QP_ACCURACY)


def highs_qp(P, q, A, b, n_eq: int) -> QPOutcome:
    """HiGHS (active-set QP)."""
    return _through_qpsolvers("highs", P, q, A, b, n_eq, primal_feasibility_tolerance=QP_ACCURACY,
                              dual_feasibility_tolerance=QP_ACCURACY)


QPSolver = Callable[[sp.csc_matrix, np.ndarray, sp.csc_matrix, np.ndarray, int], QPOutcome]

#: name: (the function, {Python module it imports: the pip package that brings it})
_THROUGH_QPSOLVERS = {"qpsolvers": "qpsolvers"}
_CANDIDATES: dict[str, tuple[QPSolver, dict[str, str]]] = {
    "clarabel": (clarabel_qp, {"clarabel": "clarabel"}),
    "piqp": (piqp_qp, {"piqp": "piqp", **_THROUGH_QPSOLVERS}),
    "proxqp": (proxqp_qp, {"proxsuite": "proxsuite", **_THROUGH_QPSOLVERS}),
    "osqp": (osqp_qp, {"osqp": "osqp", **_THROUGH_QPSOLVERS}),
    "qpalm": (qpalm_qp, {"qpalm": "qpalm", **_THROUGH_QPSOLVERS}),
    "highs": (highs_qp, {"highspy": "highspy", **_THROUGH_QPSOLVERS}),
}

#: Every QP solver this module knows, installed or not (the option's allowed words).
QP_SOLVER_NAMES = tuple(_CANDIDATES)


def registry(installed=find_spec) -> tuple[dict[str, QPSolver], dict[str, str]]:
    """The known QP solvers split into those whose modules `installed` finds (name: function)
    and the others (name: what to pip install)."""
    found, missing = {}, {}
    for name, (function, needs) in _CANDIDATES.items():
        absent = [package for module, package in needs.items() if installed(module) is None]
        if absent:
            missing[name] = f"qp_solver {name!r} is not installed: pip install {' '.join(absent)}"
        else:
            found[name] = function
    return found, missing


#: The QP solvers installed here (name: function), and the others with why they cannot be used.
QP_SOLVERS, UNAVAILABLE_QP_SOLVERS = registry()


def installed_qp_solver(name: str) -> str:
    """`name` if that QP solver is installed here; else SolverOptionError with what to install."""
    if name in UNAVAILABLE_QP_SOLVERS:
        raise SolverOptionError(UNAVAILABLE_QP_SOLVERS[name])
    if name not in QP_SOLVERS:
        raise SolverOptionError(f"qp_solver must be one of {sorted(QP_SOLVERS)}, got {name!r}")
    return name
