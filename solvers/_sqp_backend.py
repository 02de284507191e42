"""The base of the two SQP back-ends (sqp-sparse, sqp-dense): the time-grid NLP, the shared loop
(solvers/_sqp.py) inside refinement and rest restarts (solvers/_sqp_refine.py). A subclass
brings only its Hessian of the Lagrangian and what its loop does differently."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np

from ..problems.problem import Problem
from ..problems.time_grid_nlp import TimeGridNLP
from ._sqp import LoopOptions, sqp_loop
from ._sqp_refine import restarted_without_rests
from ._start import StartedBackend
from .base import RawResult

#: hessian(y, mu, worst) -> H (sparse or dense): the QP's Hessian at iterate y for multipliers mu.
Hessian = Callable[[np.ndarray, np.ndarray, int], Any]


class SQPBackend(StartedBackend):
    """A time-grid SQP back-end. Its options: those of TIME_GRID_SQP_RULES (solvers/_start.py)."""

    transcription = "time grid"
    objectives = ("worst", "sum")
    #: LoopOptions.stop_on_step_alone: whether a small QP step alone means stationarity.
    stop_on_step_alone: ClassVar[bool] = True

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        self.nlp = TimeGridNLP(problem, K, self.options["interior"], self.options["form"])
        self.loop = LoopOptions(self.options["maxiter"], self.options["tol_step"], self.options["tol_violation"],
                                self.options["tol_objective"], stop_on_step_alone=self.stop_on_step_alone,
                                rest_escapes=self.options["rest_restarts"])

    @abstractmethod
    def _hessian_for(self, y0: np.ndarray) -> Hessian:
        """The Hessian one solve from y0 uses (a quasi-Newton one keeps state across the solve)."""

    def _diagnostics(self, hessian: Hessian) -> dict[str, Any]:
        """Free diagnostics of the Hessian for RawResult.extras after a solve (none by default)."""
        return {}

    def _run(self, hessian: Hessian, y: np.ndarray, reference: tuple[float, float]) -> RawResult:
        return sqp_loop(self.nlp, y, hessian, self.loop, reference=reference, deadline=self.deadline)

    def _solve_from(self, y0: np.ndarray) -> RawResult:
        hessian = self._hessian_for(y0)
        raw = restarted_without_rests(self.nlp, y0, lambda y, reference: self._run(hessian, y, reference),
                                      self.options["refine_rounds"], self.options["rest_restarts"])
        diagnostics = self._diagnostics(hessian)
        return replace(raw, extras={**raw.extras, **diagnostics}) if diagnostics else raw
