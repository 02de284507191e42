"""The baseline a life gain is measured against, when the original timing itself is infeasible.

The gain of a re-timing is its worst life over the original timing's. Where the original breaks
a limit, or takes longer than the cycle time asked, that ratio compares against a motion the
robot cannot run, and the gain says nothing about the re-timing. A feasible baseline, where one
is meaningful, is the original slowed uniformly, s = t / T' with T_original <= T' <= the cycle
time (it rests after T' until the cycle ends): the least such T' at which the evaluator finds it
feasible, by bisection on the evaluator's verdict. Slowing lowers the inertial and viscous
torques and the speeds, not the static (gravity, Coulomb) load, so the verdict is taken as
monotone in T' and bisected between the original duration and the cycle time. There is none
when the original already runs past the cycle time, when the original moves at an end (slowing
it would change the speed at which it joins its neighbours, problems/boundaries.py), or when even
the slowest fit, T' = cycle time, breaks a limit.
"""

from __future__ import annotations

from dataclasses import dataclass

from .evaluate import Evaluation, evaluate
from .problem import Problem
from .retiming import Retiming

#: Bisection stops when the bracket on T' is this share of the original duration.
DURATION_RTOL = 1e-4


@dataclass(frozen=True)
class SlowedOriginal:
    """The original slowed uniformly to motion_time_s, and the evaluator's verdict on it."""

    motion_time_s: float
    evaluation: Evaluation


def slowed_original(problem: Problem) -> tuple[SlowedOriginal | None, str]:
    """(the least-slowed feasible uniform timing, '') or (None, why there is none)."""
    T0, cycle = problem.original_cycle_time_s, problem.cycle_time_s
    if not (problem.path.starts_at_rest and problem.path.ends_at_rest):
        return None, "the original moves at an end, where slowing it would change how it joins its neighbours"
    if T0 > cycle:
        return None, f"the original takes {T0:.4f} s, longer than the cycle time {cycle:.4f} s"
    slowest = evaluate(problem, Retiming.uniform(cycle))
    if not slowest.feasible:
        return None, (f"slowed to fill the cycle time {cycle:.4f} s it still breaks a limit "
                      f"({'; '.join(slowest.violations)})")
    fast, slow, verdict = T0, cycle, slowest
    while slow - fast > DURATION_RTOL * T0:
        mid = 0.5 * (fast + slow)
        trial = evaluate(problem, Retiming.uniform(mid))
        if trial.feasible:
            slow, verdict = mid, trial
        else:
            fast = mid
    return SlowedOriginal(slow, verdict), ""
