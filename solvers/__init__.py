"""Interchangeable back-ends behind one signature (docs/design.md, the solver interface).

    solve(problem, solver="convex", K=100, x0=None, **options) -> Solution

SOLVERS maps registry names to back-end classes; it is filled here at import.
"""

from __future__ import annotations

import time

import numpy as np

from ..models.errors import ProblemError
from ..models.sizes import check_solve_size
from ..problems.evaluate import Evaluation, evaluate
from ..problems.problem import Problem
from ..problems.retiming import Retiming
from .base import (
    Backend,
    IterationRecord,
    RawResult,
    Solution,
    SolverNotFound,
    SolverOptionError,
    Status,
    option_problems,
)
from .convex_clarabel import ConvexClarabel
from .dp_numba import GriddedDP
from .ipopt_casadi import IpoptCasadi
from .scipy_slsqp import ScipySLSQP
from .sqp_dense import DenseSQP
from .sqp_sparse import SparseSQP
from .time_optimal import TimeOptimal, minimum_cycle_time

SOLVERS: dict[str, type[Backend]] = {cls.name: cls for cls in (GriddedDP, SparseSQP, DenseSQP, ScipySLSQP,
                                                                IpoptCasadi, ConvexClarabel)}

#: The convex reference is the default: it is the global optimum of the s-grid problem and
#: needs no start, while the point the sparse SQP reaches depends on its start and on K
#: (reports/table3.md compares their times).
DEFAULT_SOLVER = "convex"


def available_solvers() -> list[str]:
    """Registry names of the back-ends that can run on this machine."""
    return [name for name, cls in SOLVERS.items() if cls.availability()[0]]


def _backend(solver: str) -> type[Backend]:
    if solver not in SOLVERS:
        raise SolverNotFound(f"unknown solver {solver!r}; the registry has: {', '.join(SOLVERS)}")
    cls = SOLVERS[solver]
    ok, reason = cls.availability()
    if not ok:
        raise SolverNotFound(f"solver {solver!r} is not available here: {reason}")
    return cls


def check_options(solver: str, options: dict) -> type[Backend]:
    """The back-end class of `solver` if it is available and every option is one of its own,
    with a value its rule accepts (Backend.option_rules); else SolverNotFound or
    SolverOptionError (a batch checks its jobs with this before running any)."""
    cls = _backend(solver)
    unknown = sorted(set(options) - set(cls.default_options))
    if unknown:
        raise SolverOptionError(f"solver {solver!r} has no option(s) {unknown}; "
                                f"its options: {sorted(cls.default_options) or 'none'}")
    refused = option_problems(cls.option_rules, options)
    if refused:
        raise SolverOptionError(f"solver {solver!r}: option {'; '.join(refused)}")
    return cls


def below_minimum_cycle_time(problem: Problem) -> str:
    """Why no back-end can meet the problem's cycle time ('' if it may): checked with toppra's
    T_min before any solve, whenever the cycle time is shorter than the original's."""
    if problem.cycle_time_s >= problem.original_cycle_time_s:
        return ""
    fastest = minimum_cycle_time(problem)
    if fastest is None:
        return "no timing of this path meets the limits (toppra found no feasible parametrisation)"
    if problem.cycle_time_s < fastest.cycle_time_s:
        return (f"cycle time {problem.cycle_time_s:.4f} s is below the minimum T_min = "
                f"{fastest.cycle_time_s:.4f} s under these limits (toppra); ask for T >= T_min")
    return ""


def solve(problem: Problem, solver: str = DEFAULT_SOLVER, K: int = 100, x0: Retiming | None = None,
          **options) -> Solution:
    """Solve `problem` with back-end `solver` on a grid of size K.

    A cycle time below toppra's T_min returns INFEASIBLE before any back-end is set up.
    Unknown options, values outside an option's rule (Backend.option_rules), and jerk or
    torque-rate limits for a back-end that cannot impose them, raise SolverOptionError; a bad K raises
    ProblemError, a request larger than the memory available SizeError (models/sizes.py),
    both before any allocation. Setup (transcription,
    canonicalisation, JIT) is timed apart from the solve. A success the common evaluator
    objects to (a limit broken at 1 kHz, or a worse life than the original timing's at a cycle
    time it fits) becomes ERROR. On any non-success status the retiming is the original timing.
    """
    cls = check_options(solver, options)
    if problem.objective not in cls.objectives:
        able = [name for name, c in SOLVERS.items() if problem.objective in c.objectives]
        raise SolverOptionError(f"solver {solver!r} optimises objective {' or '.join(repr(o) for o in cls.objectives)} "
                                f"only, not {problem.objective!r}; "
                                + (f"use {', '.join(able)}" if able else "no back-end here optimises it yet"))
    if problem.robot.has_jerk_limits and not cls.imposes_jerk_limits:
        raise SolverOptionError(f"solver {solver!r} cannot impose the robot's jerk limits "
                                f"({cls.rate_limit_refusal}); "
                                f"use {', '.join(n for n, c in SOLVERS.items() if c.imposes_jerk_limits)}")
    if problem.robot.has_torque_rate_limits and not cls.imposes_torque_rate_limits:
        able = [n for n, c in SOLVERS.items() if c.imposes_torque_rate_limits]
        why = f" ({cls.rate_limit_refusal})" if cls.rate_limit_refusal else ""
        raise SolverOptionError(f"solver {solver!r} cannot impose the robot's torque-rate limits "
                                f"(torque_rate_max_nm_s){why}; " + (f"use {', '.join(able)}" if able else
                                                               "no back-end here imposes them yet"))
    if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or K < 2:
        raise ProblemError(f"the grid size must be an integer K >= 2, got {K!r}")
    check_solve_size(solver, problem.robot.n_joints, int(K), {**cls.default_options, **options},
                     max(problem.cycle_time_s, problem.original_cycle_time_s))
    too_fast = below_minimum_cycle_time(problem)
    if too_fast:
        return Solution(solver=solver, K=int(K), status=Status.INFEASIBLE, retiming=problem.original_retiming(),
                        objective=None, nit=0, setup_s=0.0, solve_s=0.0, solve_cpu_s=0.0, message=too_fast,
                        history=(), extras={}, problem=problem)
    start = time.perf_counter()
    backend = cls(problem, K, **options)
    setup_s = time.perf_counter() - start
    start, start_cpu = time.perf_counter(), time.process_time()
    raw = backend.solve(x0)
    solve_s, solve_cpu_s = time.perf_counter() - start, time.process_time() - start_cpu
    status, message = raw.status, raw.message
    original = evaluate(problem, problem.original_retiming())
    judged = evaluate(problem, raw.retiming) if status.success else original
    objection = _objection(problem, judged, original) if status.success else ""
    if objection:
        status, message, judged = Status.ERROR, f"{message}; but {objection}", original
    retiming = raw.retiming if status.success else problem.original_retiming()
    return Solution(solver=solver, K=int(K), status=status, retiming=retiming, objective=raw.objective,
                    nit=raw.nit, setup_s=setup_s, solve_s=solve_s, solve_cpu_s=solve_cpu_s,
                    message=message, history=raw.history, extras=raw.extras, problem=problem,
                    evaluation=judged, original_evaluation=original)


def _objection(problem: Problem, judged: Evaluation, original: Evaluation) -> str:
    """Why a back-end's success cannot stand ('' if it can), from the common evaluator's
    judgement of it and of the original timing: the re-timing breaks a limit at the controller
    rate, or, at a cycle time the original timing fits and where the original is feasible (an
    infeasible one is no yardstick, problems/baseline.py), it is worse than the original (a
    back-end judges its own grid model, whose quadrature can be too coarse: DP on m16ib-xz with
    3 speed levels at K = 20 claimed a gain and was 1.3 % worse at 1 kHz)."""
    if not judged.feasible:
        return f"judged at 1 kHz it breaks a limit ({'; '.join(judged.violations)})"
    if problem.cycle_time_s < problem.original_cycle_time_s or not original.feasible:
        return ""
    measure = "sum_life_kh" if problem.objective == "sum" else "worst_life_kh"
    new, old = getattr(judged, measure), getattr(original, measure)
    if new < old * (1.0 - 1e-9):
        return (f"judged at 1 kHz its {measure[:-3].replace('_', ' ')} {new:.4g} kh is below the original "
                f"timing's {old:.4g} kh: the grid is too coarse for this case (raise K, or the back-end's levels)")
    return ""


__all__ = ["DEFAULT_SOLVER", "SOLVERS", "Backend", "below_minimum_cycle_time", "check_options", "IterationRecord",
           "RawResult", "Solution",
           "SolverNotFound", "SolverOptionError", "Status", "TimeOptimal", "available_solvers",
           "minimum_cycle_time", "solve"]
