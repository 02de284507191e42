"""What the time-grid back-ends do around their solve: refine the grid until no limit breaks
between its points (`verified`), and leave rests at the ends of the cycle (`stretched_rest` for
an iterate, `restarted_without_rests` for a solution).

A rest (s staying at 0 or 1 over whole steps) costs time and saves no damage, so it is not the
optimum, yet an SQP cannot leave one: leaving moves every step at once, against the active
bounds sd >= 0 of the resting steps.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..problems.retiming import REST_TOLERANCE
from ..problems.time_grid_nlp import TimeGridNLP
from .base import RawResult, Status


def worse(goal: float, reference: float) -> bool:
    """Whether a result's goal (NLP.goal, lower is better) is worse than the start's."""
    return goal > reference + 1e-9 * abs(reference)


#: A start that breaks the NLP's constraints by more than this is not feasible (start_reference).
FEASIBLE_START_VIOLATION = 1e-6


def start_reference(nlp: TimeGridNLP, y0: np.ndarray) -> tuple[float, float]:
    """(goal, violation) a result from y0 must not be worse than. The goal of a start that breaks
    the constraints (by more than FEASIBLE_START_VIOLATION) is no bar, inf: meeting them can
    cost objective (seen: the convex back-end's coarse timing sampled on a time grid breaks its
    torque-rate rows at knots, and every solver from it ended above its goal)."""
    violation = nlp.violation(y0)
    return (nlp.goal(y0) if violation <= FEASIBLE_START_VIOLATION else np.inf), violation


def stretched_rest(nlp: TimeGridNLP, y: np.ndarray, damages, tol_violation: float) -> tuple[np.ndarray, tuple] | None:
    """(y', damages at y') of the iterate's motion without its rests (Retiming.without_rests:
    stretched over the whole cycle), if the iterate rests at the start or the end of the cycle and
    the stretched motion is feasible and no worse; else None. A rest costs time and saves no
    damage, yet the SQP cannot leave one: leaving moves every step at once, against the active
    bounds sd >= 0 of the resting steps, and it crawls instead, by a tiny decrease an
    iteration, for hundreds of iterations."""
    x = y[:nlp.n_x]
    if REST_TOLERANCE < x[4] < 1.0 - REST_TOLERANCE and REST_TOLERANCE < x[-7] < 1.0 - REST_TOLERANCE:
        return None   # s has left 0 by the end of the first step and not reached 1 by the last's start
    stretched = nlp.grid.retiming(x).without_rests(nlp.problem.cycle_time_s)
    if stretched is None:
        return None
    y_new = nlp.start(nlp.grid.states_of(stretched))
    damages_new = nlp.damages(y_new)
    if nlp.goal(y_new, damages_new) > nlp.goal(y, damages) or nlp.violation(y_new) > tol_violation:
        return None
    return y_new, damages_new


def add_time_points(nlp: TimeGridNLP, x: np.ndarray, steps: np.ndarray, taus: np.ndarray) -> None:
    """The default refinement: impose the limits also at (step, tau)."""
    nlp.grid.add_points(steps, taus)
    nlp.refresh()


def verified(nlp: TimeGridNLP, y0: np.ndarray, run, rounds: int, add_points=add_time_points) -> RawResult:
    """run(y, reference) until its result passes the dense check of every step; the worst point of
    every gap that breaks a limit is handed to add_points(nlp, x, steps, taus) and the solve continues
    from the last iterate."""
    y, total_it, added = y0, 0, 0
    reference = start_reference(nlp, y0)
    for round_ in range(rounds + 1):
        raw = run(y, reference)
        total_it += raw.nit
        if not raw.status.success:
            return replace(raw, retiming=None, objective=None, nit=total_it)
        x = raw.x
        bad, taus, worst_ratio = nlp.grid.worst_violations(x)
        if bad.size == 0:
            return replace(raw, nit=total_it, refine_rounds=round_,
                           message=raw.message + f"; {round_} refinement round(s), {added} points added, "
                                                 f"worst dense limit ratio {worst_ratio:.5f}",
                           extras={**raw.extras, "dense_limit_ratio": worst_ratio})
        if round_ == rounds:  # no solve follows: the grid stays as this result was solved on
            break
        add_points(nlp, x, bad, taus)
        added += bad.size
        y = np.concatenate([x, y0[nlp.n_x:]]) if nlp.n > nlp.n_x else x
        if nlp.n > nlp.n_x:
            y[-1] = nlp.damages(y)[0].max()
    return RawResult(Status.MAX_ITER, None, nit=total_it, history=raw.history, extras=raw.extras, x=x,
                     last_retiming=nlp.grid.retiming(x), refine_rounds=rounds,
                     message=f"limits still exceeded between points after {rounds} refinement rounds "
                             f"(worst ratio {worst_ratio:.5f}); raise K or interior")


def restarted_without_rests(nlp: TimeGridNLP, y0: np.ndarray, run, rounds: int, restarts: int) -> RawResult:
    """verified(nlp, y0, run, rounds), then up to `restarts` times: if the solution (or, after a
    failure, the last iterate) rests at the start or the end of the cycle (s stays at 0 or 1 over
    whole steps), verified again from the same motion stretched over the whole cycle
    (Retiming.without_rests), keeping the new solution if it succeeds and the first did not or
    did worse. A rest costs
    time and saves no damage, so such a point is not the optimum, yet the SQP cannot leave it:
    leaving a rest moves every step at once, against the active bounds sd >= 0 of the resting
    steps. The loop's stretched_rest leaves a rest only when the stretched motion is no worse;
    this restart takes the worse start too and keeps what it converges to only if that is better
    (a stretch can be worse at every rest while the restart from it still ends higher).
    It starts on the grid's own points: those an earlier solve added are dropped."""
    nlp.drop_added_points()
    raw = verified(nlp, y0, run, rounds)
    best, total_it, done = raw, raw.nit, 0
    cycle_time_s = nlp.problem.cycle_time_s
    for _ in range(restarts):
        timing = best.retiming if best.status.success else best.last_retiming
        stretched = timing.without_rests(cycle_time_s) if timing is not None else None
        if stretched is None:
            break
        again = verified(nlp, nlp.start(nlp.grid.states_of(stretched)), run, rounds)
        total_it += again.nit
        done += 1
        if not again.status.success or (best.status.success and not worse(best.objective, again.objective)):
            break
        best = again
    if done == 0:
        return raw
    return replace(best, nit=total_it, message=best.message + f"; {done} restart(s) from the motion without its rests")
