"""Interchangeable back-ends behind one signature (docs/design.md, the solver interface).

    solve(problem, solver="convex", K=100, x0=None, progress=None, **options) -> Solution

SOLVERS maps registry names to back-end classes, each imported on first use (its module and
the library it wraps: casadi, numba, clarabel, toppra), so importing this package, listing
the names or answering `--help` loads none of them, and a back-end whose library is missing
is reported as unavailable instead of breaking every other one.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Iterator, Mapping

import numpy as np

from ..models.errors import ProblemError
from ..models.sizes import check_solve_size
from ..problems.evaluate import Evaluation, evaluate
from ..problems.problem import Problem
from ..problems.retiming import Retiming
from .base import (
    Backend,
    IterationRecord,
    Progress,
    RawResult,
    Solution,
    SolverNotFound,
    SolverOptionError,
    Status,
)


class Registry(Mapping):
    """Registry name -> back-end class, from "module:Class" within this package; a class is
    imported when first looked up (`name in SOLVERS` and iterating the names import nothing)."""

    def __init__(self, where: dict[str, str]):
        self._where, self._loaded = dict(where), {}

    def __getitem__(self, name: str) -> type[Backend]:
        if name not in self._loaded:
            module, class_name = self._where[name].split(":")
            cls = getattr(importlib.import_module(f"{__name__}.{module}"), class_name)
            if cls.name != name:   # the registry and the class must agree on the name users type
                raise RuntimeError(f"registry entry {name!r} points to {cls.__name__}, named {cls.name!r}")
            self._loaded[name] = cls
        return self._loaded[name]

    def __contains__(self, name) -> bool:   # Mapping's own would look the class up
        return name in self._where

    def __iter__(self) -> Iterator[str]:
        return iter(self._where)

    def __len__(self) -> int:
        return len(self._where)

    def availability(self, name: str) -> tuple[bool, str]:
        """(available, reason) of back-end `name`: its module imports (its library is installed)
        and its own availability() agrees."""
        try:
            cls = self[name]
        except ImportError as exc:
            return False, f"its library is not installed ({exc})"
        return cls.availability()


SOLVERS = Registry({"dp": "dp_numba:GriddedDP", "sqp-sparse": "sqp_sparse:SparseSQP",
                    "sqp-dense": "sqp_dense:DenseSQP", "slsqp": "scipy_slsqp:ScipySLSQP",
                    "ipopt": "ipopt_casadi:IpoptCasadi", "convex": "convex_clarabel:ConvexClarabel"})

#: The convex reference is the default: it is the global optimum of the s-grid problem and
#: needs no start, while the point the sparse SQP reaches depends on its start and on K
#: (reports/table3.md compares their times).
DEFAULT_SOLVER = "convex"


def __getattr__(name: str):
    """toppra's time-optimal timing, imported on first use (module attribute hook, PEP 562)."""
    if name in ("TimeOptimal", "minimum_cycle_time"):
        from . import time_optimal
        return getattr(time_optimal, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def available_solvers() -> list[str]:
    """Registry names of the back-ends that can run on this machine (imports each back-end)."""
    return [name for name in SOLVERS if SOLVERS.availability(name)[0]]


def _backend(solver: str) -> type[Backend]:
    if solver not in SOLVERS:
        raise SolverNotFound(f"unknown solver {solver!r}; the registry has: {', '.join(SOLVERS)}")
    ok, reason = SOLVERS.availability(solver)
    if not ok:
        raise SolverNotFound(f"solver {solver!r} is not available here: {reason}")
    return SOLVERS[solver]


def check_options(solver: str, options: dict) -> type[Backend]:
    """The back-end class of `solver` if it is available and every option is one of its own,
    with a value its rule accepts (Backend.option_rules); else SolverNotFound or
    SolverOptionError (a batch checks its jobs with this before running any). Imports that
    back-end only."""
    cls = _backend(solver)
    cls.validate_options(options)
    return cls


def check_supported(solver: str, cls: type[Backend], problem: Problem) -> None:
    """SolverOptionError naming why `cls` cannot solve `problem` (Backend.supports) and the
    available back-ends that can; nothing when it can."""
    why = cls.supports(problem)
    if why:
        able = [name for name in available_solvers() if not SOLVERS[name].supports(problem)]
        raise SolverOptionError(f"solver {solver!r} {why}; "
                                + (f"use {', '.join(able)}" if able else "no back-end here can solve it yet"))


def below_minimum_cycle_time(problem: Problem) -> str:
    """Why no back-end can meet the problem's cycle time ('' if it may): checked with toppra's
    time-optimal timing under the problem's limits and path-speed cap, whenever the cycle
    time is shorter than the original's (a cycle asked for that no timing can meet: the
    commands refuse it as input); the reason names T_min."""
    if problem.cycle_time_s >= problem.original_cycle_time_s:
        return ""
    return _no_timing_fits(problem)


def _no_timing_fits(problem: Problem) -> str:
    """Why toppra proves that no timing meets the problem's cycle time ('' if one may)."""
    from ..problems.boundaries import boundary_note
    from .time_optimal import minimum_cycle_time, time_optimal
    fastest = time_optimal(problem)
    if fastest is None:
        return ("no timing of this path meets the limits (toppra found no feasible parametrisation"
                f"{boundary_note(problem)})")
    if problem.cycle_time_s < fastest.cycle_time_s:
        shortest = minimum_cycle_time(problem) or fastest   # None only where toppra failed at the original's cap
        return (f"cycle time {problem.cycle_time_s:.4f} s is below the minimum T_min = "
                f"{shortest.cycle_time_s:.4f} s under these limits (toppra); ask for T >= T_min")
    return ""


def _original_too_fast(problem: Problem, original: Evaluation) -> str:
    """Why no timing fits the cycle time where the original (its verdict `original`) breaks a
    limit in a cycle at least its own ('' if the original meets the limits, or some timing
    may): only T_min can say whether any timing fits there, and toppra says so in a second,
    where the time-grid back-ends ran to their iteration limits on such motions and convex's
    restriction stayed empty."""
    if original.feasible:
        return ""
    return _no_timing_fits(problem)


def solve(problem: Problem, solver: str = DEFAULT_SOLVER, K: int = 100, x0: Retiming | None = None,
          progress: Progress | None = None, **options) -> Solution:
    """Solve `problem` with back-end `solver` on a grid of size K.

    A cycle time below toppra's T_min returns INFEASIBLE before any back-end is set up (at a
    cycle time the original's or longer too, where the original breaks a limit).
    Unknown options, values outside an option's rule (Backend.option_rules), and a problem the
    back-end cannot solve as posed (Backend.supports: its objective, jerk limits), raise
    SolverOptionError; a bad K raises
    ProblemError, a request larger than the memory available SizeError (models/sizes.py),
    both before any allocation. Setup (transcription,
    canonicalisation, JIT) is timed apart from the solve. A success the common evaluator
    objects to (a limit broken at 1 kHz, or a worse life than the original timing's at a cycle
    time it fits) becomes ERROR. On any non-success status the retiming is the original timing.
    progress(elapsed solve s, iterations, where the loop is) hears a long solve every
    PROGRESS_INTERVAL_S (solvers/base.py, Deadline).
    """
    cls = check_options(solver, options)
    check_supported(solver, cls, problem)
    if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or K < 2:
        raise ProblemError(f"the grid size must be an integer K >= 2, got {K!r}")
    check_solve_size(solver, problem.robot.n_joints, int(K), {**cls.default_options, **options},
                     max(problem.cycle_time_s, problem.original_cycle_time_s))
    original = evaluate(problem, problem.original_retiming())   # the pre-check's and the baseline's
    too_fast = below_minimum_cycle_time(problem) or (
        problem.cycle_time_s >= problem.original_cycle_time_s and _original_too_fast(problem, original))
    if too_fast:
        return Solution(solver=solver, K=int(K), status=Status.INFEASIBLE, retiming=problem.original_retiming(),
                        objective=None, nit=0, setup_s=0.0, solve_s=0.0, solve_cpu_s=0.0, message=too_fast,
                        history=(), extras={}, problem=problem, original_evaluation=original)
    start = time.perf_counter()
    backend = cls(problem, K, **options)
    setup_s = time.perf_counter() - start
    start, start_cpu = time.perf_counter(), time.process_time()
    raw = backend.solve(x0, progress=progress)
    solve_s, solve_cpu_s = time.perf_counter() - start, time.process_time() - start_cpu
    status, message = raw.status, raw.message
    judged = evaluate(problem, raw.retiming) if status.success else original
    objection = _objection(problem, judged, original) if status.success else ""
    if objection:
        status, message, judged = Status.ERROR, f"{message}; but {objection}", original
    retiming = raw.retiming if status.success else problem.original_retiming()
    return Solution(solver=solver, K=int(K), status=status, retiming=retiming, objective=raw.objective,
                    nit=raw.nit, setup_s=setup_s, solve_s=solve_s, solve_cpu_s=solve_cpu_s,
                    message=message, history=raw.history, extras=raw.extras, problem=problem,
                    evaluation=judged, original_evaluation=original, last_retiming=raw.last_retiming,
                    refine_rounds=raw.refine_rounds, start=raw.start,
                    floor_solve=raw.floor_solve)


def _objection(problem: Problem, judged: Evaluation, original: Evaluation) -> str:
    """Why a back-end's success cannot stand ('' if it can), from the common evaluator's
    judgement of it and of the original timing: the re-timing breaks a limit at the controller
    rate, or, at a cycle time the original timing fits and where the original is feasible (an
    infeasible one is no yardstick, problems/baseline.py), it is worse than the original (a
    back-end judges its own grid model, whose quadrature can be too coarse: a DP with a few speed
    levels on a coarse grid can claim a gain that the 1 kHz verdict does not find)."""
    if not judged.feasible:
        return f"judged at 1 kHz it breaks a limit ({'; '.join(judged.violations)})"
    if problem.cycle_time_s < problem.original_cycle_time_s or not original.feasible:
        return ""
    measure = "sum_life_kh" if problem.objective == "sum" else "worst_life_kh"
    new, old = getattr(judged, measure), getattr(original, measure)
    if new < old * (1.0 - 1e-9):
        return (f"judged at 1 kHz its {measure[:-3].replace('_', ' ')} {new:.7g} kh is below the original "
                f"timing's {old:.7g} kh ({1.0 - new / old:.1e} lower): the grid is too coarse for this case "
                f"(raise K, or the back-end's levels)")
    return ""


__all__ = ["DEFAULT_SOLVER", "SOLVERS", "Backend", "below_minimum_cycle_time", "check_options", "check_supported",
           "IterationRecord",
           "RawResult", "Solution",
           "SolverNotFound", "SolverOptionError", "Status", "TimeOptimal", "available_solvers",
           "minimum_cycle_time", "solve"]
