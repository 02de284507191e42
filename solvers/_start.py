"""Where the time-grid back-ends start (option `start`): the original timing or the DP's.

"original" is the paper's start (its section V: the constant-speed s(t) = t / T). From there
the sparse SQP on m16ib-xz runs into rests and out of them again (stretched_rest,
restarted_without_rests) and ends at a local optimum: 41.18 kh in 218 iterations at K = 100,
41.25 kh in 882 at K = 200. "dp" first solves the phase-plane DP (dp_numba) on a coarse
s grid, DP_START_NODES nodes and DP_START_LEVELS speed levels (0.12 s on m16ib-xz, 0.09 s on
planar2-swing), and starts from its timing: 41.30 kh in 113 iterations at K = 100, 41.35 kh
in 57 at K = 200 (bench medians in the README). The DP's tables are built in the back-end's
setup; its solve is part of the back-end's solve time.

The s grid cannot impose jerk limits, so a jerk-limited problem starts from the original
timing; so does a solve whose DP start fails, or whose solve from the DP's timing does not
succeed (m16ib-xz at K = 20: its refinement rounds ran out), and the message says which.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from ..problems.problem import Problem
from ..problems.retiming import Retiming
from .base import RawResult, SolverOptionError
from .dp_numba import GriddedDP

STARTS = ("original", "dp")
#: The DP start's s grid: coarse on purpose, it only has to put the SQP in the right basin.
DP_START_NODES = 50
DP_START_LEVELS = 50


def dp_start(problem: Problem, start: str) -> GriddedDP | None:
    """The set-up DP of start "dp" (None for "original", and for a jerk-limited problem)."""
    if start not in STARTS:
        raise SolverOptionError(f"start must be one of {STARTS}, got {start!r}")
    if start == "original" or problem.robot.has_jerk_limits:
        return None
    return GriddedDP(problem, DP_START_NODES, **{**GriddedDP.default_options, "levels": DP_START_LEVELS})


def solved_from_start(problem: Problem, dp: GriddedDP | None, start: str,
                      solve_from: Callable[[Retiming | None], RawResult]) -> RawResult:
    """solve_from(the DP's timing) when there is a DP start, falling back to solve_from(None)
    (the back-end's own start, the original timing) if the DP or that solve fails; the message
    and extras["start"] say where the result started."""
    if dp is None:
        why = "the s grid cannot impose jerk limits; " if start == "dp" else ""
        return _started(solve_from(None), "original", f"started from the original timing ({why}start={start!r})")
    first = dp.solve()
    if first.status.success:
        raw = solve_from(first.retiming)
        if raw.status.success:
            return _started(raw, "dp", f"started from the DP's timing ({DP_START_NODES} nodes, "
                                       f"{DP_START_LEVELS} levels)")
        failure, nit = f"the solve from the DP's timing ended {raw.status.value}", raw.nit
    else:
        failure, nit = f"the DP start ended {first.status.value}", 0
    raw = solve_from(None)
    return _started(replace(raw, nit=raw.nit + nit), "original",
                    f"started from the original timing ({failure})")


def _started(raw: RawResult, where: str, note: str) -> RawResult:
    return replace(raw, message=f"{note}; {raw.message}", extras={**raw.extras, "start": where})
