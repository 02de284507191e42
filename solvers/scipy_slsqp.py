"""scipy.optimize.minimize(method="SLSQP") on the time-grid NLP, with analytic Jacobians.

The same NLP as the SQP back-ends (problems/time_grid_nlp.py), for the worst life in its epigraph form,
which SLSQP needs (max over joints is not smooth): minimise t s.t. D_i(x) / d_ref <= t, the
limits and path rows at every point, E x = e, bounds; for the sum of lives (smooth) in the
paper form. The result is judged like the SQP's: a failed or worse-than-
start answer is not a success, and steps that break a limit between points are refined.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from ..problems.problem import Problem
from ..problems.time_grid_nlp import TimeGridNLP
from ._sqp_refine import restarted_without_rests, worse
from ._start import STARTS, TIME_GRID_INTERIOR, StartedBackend
from .base import IterationRecord, RawResult, Rule, Status


class ScipySLSQP(StartedBackend):
    name = "slsqp"
    description = "scipy SLSQP on the time-grid NLP (epigraph of the worst joint, analytic Jacobians)"
    transcription = "time grid"
    objectives = ("worst", "sum")
    #: maxiter per SLSQP run: scipy's own default (100) stops it early on every embedded case;
    #: 500 bounds a dense solve's time at the larger grids, so larger budgets are the caller's
    #: choice (the agreement tests give it more).
    default_options = {"interior": 3, "maxiter": 500, "ftol": 1e-10, "feasibility_tol": 1e-6, "refine_rounds": 8,
                       "rest_restarts": 3, "start": "original"}
    option_rules = {"interior": TIME_GRID_INTERIOR, "maxiter": Rule("int", low=1), "ftol": Rule("float", low=0),
                    "feasibility_tol": Rule("float", low=0), "refine_rounds": Rule("int", low=0),
                    "rest_restarts": Rule("int", low=0), "start": Rule("str", choices=STARTS)}

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        form = "paper" if problem.objective == "sum" else "epigraph"
        self.nlp = TimeGridNLP(problem, K, self.options["interior"], form)
        self._unit_t = np.zeros(self.nlp.n)
        self._unit_t[-1] = 1.0

    def _objective(self, y: np.ndarray) -> tuple[float, np.ndarray]:
        """(f, gradient) for SLSQP: in the epigraph form f = t, read off y (nlp.objective would
        compute the damages for the worst joint's index at every call), else the NLP's objective."""
        if self.nlp.form == "epigraph":
            return float(y[-1]), self._unit_t
        return self.nlp.objective(y)[:2]

    def _record(self, history: list, y: np.ndarray) -> None:
        """SLSQP's callback: the iterate's history row, then the time limit (SLSQP has none of its
        own; TimeLimitReached leaves minimize and Backend.solve reports TIME_LIMIT)."""
        record = IterationRecord(self._objective(y)[0], self.nlp.violation(y))
        history.append(record)
        self.deadline.tick(f"SLSQP iteration {len(history)}: objective {record.objective:.6g}, "
                           f"limit breach {record.max_violation:.1e}")
        self.deadline.check()

    def _run(self, y0: np.ndarray, reference: tuple[float, float]) -> RawResult:
        nlp = self.nlp
        E = nlp.E.toarray()
        history = []
        constraints = [{"type": "eq", "fun": lambda y: E @ y - nlp.e, "jac": lambda y: E},
                       {"type": "ineq", "fun": lambda y: -nlp.inequalities(y)[0],
                        "jac": lambda y: -nlp.inequalities(y)[1].toarray()}]
        result = minimize(self._objective, y0, jac=True, method="SLSQP",
                          bounds=list(zip(nlp.lb, nlp.ub, strict=False)), constraints=constraints,
                          callback=lambda y: self._record(history, y),
                          options={"maxiter": self.options["maxiter"], "ftol": self.options["ftol"]})
        y = result.x
        goal = nlp.goal(y)
        violation = nlp.violation(y)
        message = f"SLSQP: {result.message} ({result.nit} iterations; max violation {violation:.1e})"
        x = y[:nlp.n_x]
        if violation > max(self.options["feasibility_tol"], reference[1]):
            return RawResult(Status.MAX_ITER if result.status == 9 else Status.ERROR, None, nit=result.nit,
                             message=message + "; the result breaks the limits", history=tuple(history), x=x)
        if worse(goal, reference[0]):
            return RawResult(Status.ERROR, None, nit=result.nit, history=tuple(history), x=x,
                             message=message + "; worse than the start")
        status = Status.OPTIMAL if result.success else (Status.MAX_ITER if result.status == 9 else
                                                         Status.OPTIMAL_INACCURATE)
        retiming = nlp.grid.retiming(x) if status.success else None
        return RawResult(status, retiming, objective=nlp.reported(goal), nit=result.nit, message=message,
                         history=tuple(history), x=x)

    def _solve_from(self, y0: np.ndarray) -> RawResult:
        return restarted_without_rests(self.nlp, y0, self._run, self.options["refine_rounds"],
                                       self.options["rest_restarts"])
