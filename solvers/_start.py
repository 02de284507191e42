"""Where the time-grid back-ends start (option `start`): the original timing or the s grid's.

"original" is the paper's start (its section V: the constant-speed s(t) = t / T). From there
the sparse SQP on m16ib-xz runs into rests and out of them again (stretched_rest,
restarted_without_rests) and ends at a local optimum that depends on K.
"dp" first solves the phase-plane DP (dp_numba) on a coarse s grid, DP_START_NODES nodes and
DP_START_LEVELS speed levels, and starts from its timing, which is already near the global
optimum of the s grid, so the SQP has only the last percent to go (docs/sqp.md has the
measurements). The DP's tables are built in the back-end's setup; its solve is part of the
back-end's solve time. The DP maximises the worst life; for the sum of lives its timing is a
start all the same.
Jerk and drive-torque-rate limits the DP cannot impose (its sdd jumps at every node): there the
s-grid start is the convex back-end's timing on as many nodes, whose linear acceleration imposes
them (convex_clarabel). From the original timing instead, sqp-sparse under such limits ended
at poorer local optima (percents below the convex optimum on m16ib-xz) and took more
iterations; the result's `start` says "convex".

Where the DP's timing is no start (sampled on the back-end's time grid, TimeGridNLP.start,
it has a worse objective than the original: a coarse time grid cannot follow it), or the
DP or the solve from its timing fails, the convex back-end's timing on as many nodes is tried
next (fallback_start): the two s grids differ (the DP's speed levels against the convex
optimum between them), and so do the basins their timings lead the SQP into (seen: a UR10
via-point move whose solve from the DP's timing ran out of iterations converged from the
convex one, and on m16ib-xz at K = 10 the convex timing is a start where the DP's is not).
The original timing is the start when neither s-grid start is: where both are worse than it
on the time grid, or they or the solves from them fail.
The message and RawResult.start say which start the result came from.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..problems.problem import Problem
from ..problems.retiming import Retiming
from ..problems.time_grid_nlp import FORMS, TimeGridNLP
from .base import Backend, Deadline, RawResult, Rule, SolverOptionError
from .convex_clarabel import ConvexClarabel
from .dp_numba import GriddedDP

STARTS = ("original", "dp")
#: The time grid's check points per step: 0 (knots only, the paper) or odd (TimeGridNLP).
TIME_GRID_INTERIOR = Rule("int", low=0, odd=True)
#: The options the two SQPs share (their own defaults differ).
TIME_GRID_SQP_RULES = {"interior": TIME_GRID_INTERIOR, "form": Rule("str", choices=FORMS),
                       "maxiter": Rule("int", low=1), "tol_step": Rule("float", low=0),
                       "tol_violation": Rule("float", low=0), "tol_objective": Rule("float", low=0),
                       "refine_rounds": Rule("int", low=0), "rest_restarts": Rule("int", low=0),
                       "start": Rule("str", choices=STARTS)}
#: The s-grid start's grid: coarse on purpose, it only has to put the SQP in the right basin.
DP_START_NODES = 50
DP_START_LEVELS = 50


def s_grid_start(problem: Problem, start: str) -> Backend | None:
    """The set-up s-grid back-end of start "dp" on DP_START_NODES nodes: the DP, or the convex
    back-end where the problem has rate limits the DP cannot impose (module docstring); None
    for "original"."""
    if start not in STARTS:
        raise SolverOptionError(f"start must be one of {STARTS}, got {start!r}")
    if start == "original":
        return None
    if GriddedDP.unimposed_rate_limits(problem):
        return ConvexClarabel(problem, DP_START_NODES)
    return GriddedDP(problem, DP_START_NODES, **{**GriddedDP.default_options, "levels": DP_START_LEVELS})


def _timing_of(backend: Backend) -> str:
    return "the DP's timing" if isinstance(backend, GriddedDP) else "the convex back-end's timing"


def _described(backend: Backend, why: str) -> str:
    """"started from ..." for the s-grid start `backend`, `why` (ending in "; ") inside."""
    if isinstance(backend, GriddedDP):
        return f"started from {_timing_of(backend)} ({why}{DP_START_NODES} nodes, {DP_START_LEVELS} levels)"
    unmet = " or ".join(GriddedDP.unimposed_rate_limits(backend.problem))
    because = f"the DP cannot impose {unmet} limits; " if unmet else ""
    return f"started from {_timing_of(backend)} ({why}{because}{backend.grid.n_nodes} nodes)"


#: A start whose largest limit breach on the back-end's grid (TimeGridNLP.violation) exceeds
#: this breaks the limits: the time-grid back-ends then start from an s-grid timing instead.
BROKEN_START_VIOLATION = 1e-6


def fallback_start(backend: Backend) -> Backend | None:
    """The s-grid start tried after the DP's `backend` (module docstring): the convex back-end
    on as many nodes; None after the convex one (nothing further but the original timing)."""
    if not isinstance(backend, GriddedDP):
        return None
    return ConvexClarabel(backend.problem, backend.grid.n_nodes)


def solved_from_start(nlp: TimeGridNLP, start_backend: Backend | None, start: str,
                      solve_from: Callable[[np.ndarray], RawResult], deadline: Deadline | None = None) -> RawResult:
    """solve_from(the s-grid start's timing on the back-end's grid, nlp.start) when there is an
    s-grid start `start_backend` (s_grid_start) and that timing's objective is better than the original
    timing's; else, and if the s-grid start or the solve from its timing fails, the same with
    its fallback_start (set up here, so its set-up counts as solve time), and failing that
    solve_from(nlp.start()) (the original timing). The message and RawResult.start ("dp",
    "convex" or "original") say where the result started, and why each start before it was
    passed over; the iterations of every solve count. The s-grid starts run under `deadline`
    (the back-end's time limit).

    An original timing that breaks the limits (by more than BROKEN_START_VIOLATION) is a poor
    start whatever `start` says: the elastic QPs first have to buy feasibility back, and IPOPT
    from the Panda hairpin's original (42 times its torque limit) ran out of time where the DP
    found a feasible timing in a fraction of a second. There the s-grid start is set up (when
    start is "original") and preferred whatever its objective, since the original's is not
    that of a feasible timing; if it finds none, the original it is."""
    original = nlp.start()
    breach = nlp.violation(original)
    broken = breach > BROKEN_START_VIOLATION
    if start_backend is None and broken:
        start_backend = s_grid_start(nlp.problem, "dp")
    if start_backend is None:
        return _started(solve_from(original), "original", f"started from the original timing (start={start!r})")
    why = (f"on this time grid the original timing breaks the limits by {breach:.2g} (the grid's cubic "
           f"between its points, not the 1 kHz verdict); " if broken else "")
    nit, failures, backend = 0, [], start_backend
    while backend is not None:
        found = backend.solve(deadline=None if deadline is None else deadline.child(f"the {backend.name} start"))
        if not found.status.success:
            failures.append(f"the {backend.name} start ended {found.status.value}")
        else:
            from_start = nlp.start(nlp.grid.states_of(found.retiming))
            on_grid, at_original = nlp.goal(from_start), nlp.goal(original)
            if on_grid >= at_original and not broken:
                failures.append(f"on this grid {_timing_of(backend)} is worse than the original: objective "
                                f"{on_grid:.4g} against {at_original:.4g}")
            else:
                raw = solve_from(from_start)
                passed_over = "".join(f"{failure}; " for failure in failures)
                if raw.status.success:
                    return _started(replace(raw, nit=raw.nit + nit), backend.name,
                                    _described(backend, why + passed_over))
                failures.append(f"the solve from {_timing_of(backend)} ended {raw.status.value}")
                nit += raw.nit
        # a start that ran out of the time limit leaves none for another
        backend = None if deadline is not None and deadline.expired() else fallback_start(backend)
    raw = solve_from(original)
    return _started(replace(raw, nit=raw.nit + nit), "original",
                    f"started from the original timing ({why}{'; '.join(failures)})")


def _started(raw: RawResult, where: str, note: str) -> RawResult:
    return replace(raw, message=f"{note}; {raw.message}", start=where)


class StartedBackend(Backend):
    """A time-grid back-end with the option `start`: its s-grid start is set up with it, and a solve
    without x0 goes through solved_from_start. Subclasses set self.nlp and define _solve_from.
    The shared NLP (problems/time_grid_nlp.py) has rows for jerk and drive-torque-rate limits,
    so every such back-end imposes both."""

    imposes_torque_rate_limits = True

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        self.start_backend = s_grid_start(problem, self.options["start"])

    def _solve(self, x0: Retiming | None) -> RawResult:
        if x0 is not None:
            return self._solve_from(self.nlp.start(self.nlp.grid.states_of(x0)))
        return solved_from_start(self.nlp, self.start_backend, self.options["start"], self._solve_from, self.deadline)

    @abstractmethod
    def _solve_from(self, y0: np.ndarray) -> RawResult:
        """The back-end's solve from y0, a start on its grid (TimeGridNLP.start)."""
