"""One SQP loop on the time-grid NLP (problems/time_grid_nlp.py), for sqp-sparse (the paper's
method) and sqp-dense.

Each iteration solves the QP
    min g.d + 1/2 d^T H d  s.t.  E d = e - E x,  c + J d <= 0,  bounds
(elastic and screened, solvers/_sqp_qp.py) inside a trust region |d|_inf <= radius (grown
after a full step, shrunk to the accepted step otherwise: the path's rest ends leave directions
the objective barely sees, in which unbounded QP steps were far too long), then a backtracking
line search on the l1 merit f + rho (|E x - e|_1 + sum max(c, 0)) (each row's breach beyond a
dead zone, `breach`) with rho at least twice the largest multiplier of the rows the QP held
without a slack (`updated_penalty`). H comes from the back-end (hessian(y, mu, worst)): for
sqp-sparse the paper's K blocks of 4 x 4 Hessians of the one-step Lagrangians made positive
definite. A feasible iterate that rests at the start or the end of the cycle moves to its
motion stretched over the whole cycle when that is no worse (`stretched_rest`,
solvers/_sqp_refine.py). Converged when the constraint violation is below tolerance and either
the step or the objective's change over the last three iterations is, and a QP at radius 1
predicts no decrease (OPTIMAL); OPTIMAL_INACCURATE if the objective stays settled but that QP
keeps predicting one; at the iteration limit MAX_ITER; a QP Clarabel cannot solve, even in a
smaller region, is ERROR.

The loop's state is one `LoopState`; an iteration runs the named stages `_qp_step` (the QP,
with its retries in a smaller region), `_line_search` (merit, second-order correction,
backtracking), `_accept` (trust region, multipliers, rest escape, history) and `_converged`
(the convergence test with its stationarity probe).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..problems.time_grid_nlp import TimeGridNLP
from ._sqp_qp import QPResult, solve_qp
from ._sqp_refine import start_reference, stretched_rest, worse
from .base import Deadline, IterationRecord, RawResult, Status

#: How often a QP breakdown at the smallest trust region restarts the region at its initial size.
MAX_QP_BREAKDOWNS = 3
#: Iterations at a collapsed trust region (1e-8) after which it starts again at its initial size.
COLLAPSED_ITERATIONS = 3
#: Restarts of the trust region at a feasible iterate whose objective has settled (to
#: tol_objective) while a QP at radius 1 still predicts a decrease; after this many the solve
#: ends OPTIMAL_INACCURATE (planar2-swing K = 50 with tol_objective 1e-6: the loop restarted
#: at every third iteration until the iteration limit).
MAX_PROBE_STALLS = 5
#: The largest multiplier the merit's penalty and the Hessian take from a QP. The rows are limit
#: ratios minus one and the objective is O(1), so a genuine multiplier is O(1) to O(100); QPs at
#: degenerate points (rows nearly dependent at a rest end) returned 1e12, whose curvature terms
#: then swamped the Hessian (eigenvalues to 1.6e12, m16ib-xz K = 50) until Clarabel broke down.
MAX_MULTIPLIER = 1e6


@dataclass
class LoopOptions:
    maxiter: int = 200
    tol_step: float = 1e-6
    tol_violation: float = 1e-7
    tol_objective: float = 1e-9
    initial_radius: float = 1.0
    max_radius: float = 10.0
    min_stop_radius: float = 1e-3
    stop_on_step_alone: bool = True   # False: a small step must come with a settled objective
    tol_stationary: float = 1e-6      # the probe QP may predict at most this relative decrease
    merit_dead_zone: float = 1e-9     # a row's violation below this is not counted by the merit
    rest_escapes: int = 3             # iterates resting at a cycle end stretched at most this often
    qp_solver: str = "clarabel"       # the QP solver (solvers/_qp_solvers.QP_SOLVERS)


def breach(nlp: TimeGridNLP, y: np.ndarray, c: np.ndarray, dead_zone: float) -> float:
    """The l1 violation of the merit function, |E y - e|_1 + sum max(c, 0), counting only what
    exceeds dead_zone per row: the limit rows are ratios minus one and the dynamics rows O(1),
    so their rounding is ~1e-15 a row; with thousands of rows times a penalty of 1e8 (which the
    penalty reached when a path row repeated a knot's equality, see TimeGrid.path_rows) the merit
    followed the rounding noise instead of the objective, and the line search stalled."""
    return float(np.maximum(np.abs(nlp.E @ y - nlp.e) - dead_zone, 0.0).sum()
                 + np.maximum(c - dead_zone, 0.0).sum())


def updated_penalty(rho: float, qp: QPResult) -> float:
    """The merit's penalty: at least twice the largest QP multiplier of the rows the QP held
    without a slack. A row violated at the iterate has a slack in the elastic QP, and its
    multiplier is bounded only by the slack's price, the QP's own penalty 10 rho: counting it
    multiplied rho by 20 every iteration at a breach the linearisation could not remove (to 1e14
    on m16ib-xz K = 50, where Clarabel then broke down). At most MAX_MULTIPLIER."""
    held = np.ones(qp.multipliers.size, dtype=bool)
    held[qp.elastic_rows] = False
    return min(max(rho, 2.0 * float(qp.multipliers[held].max(initial=0.0))), MAX_MULTIPLIER)


@dataclass
class Trial:
    """A point of the line search, with what the loop needs of it: its damages, the objective
    the line search compares (TimeGridNLP.trial_objective) and the inequalities (c, J)."""

    y: np.ndarray
    damages: tuple
    f: float
    c: np.ndarray
    J: sp.csr_matrix


@dataclass
class LoopState:
    """The SQP's iterate y (with its damages, objective f, gradient g, worst joint, inequalities
    c <= 0 and their Jacobian J), the multiplier estimates mu, the merit's penalty rho, the trust
    region's radius, the history and the counters its messages report."""

    y: np.ndarray
    damages: tuple
    f: float
    g: np.ndarray
    worst: int
    c: np.ndarray
    J: sp.csr_matrix
    mu: np.ndarray
    radius: float
    rho: float = 1.0
    history: list[IterationRecord] = field(default_factory=list)
    last_worst: int = 0
    switches: int = 0         # changes of the worst joint
    corrections: int = 0      # accepted second-order corrections
    stalls: int = 0           # trust-region restarts at a stall
    qp_retries: int = 0       # QPs solved again in a smaller region
    breakdowns: int = 0       # QP breakdowns at the smallest region
    collapsed: int = 0        # consecutive iterations at a collapsed region with a limit broken
    probe_stalls: int = 0     # probes that predicted a decrease at a settled objective
    escapes: int = 0          # rests stretched (stretched_rest)
    note: str = ""            # why the loop ended (set by _converged)

    @classmethod
    def at(cls, nlp: TimeGridNLP, y0: np.ndarray, radius: float) -> LoopState:
        y = y0.copy()
        damages = nlp.damages(y)
        f, g, worst = nlp.objective(y, damages)
        c, J = nlp.inequalities(y, damages)
        return cls(y, damages, f, g, worst, c, J, np.zeros(c.size), radius, last_worst=worst)

    def move_to(self, nlp: TimeGridNLP, y: np.ndarray, damages, c=None, J=None) -> None:
        """Make y the iterate (c, J: its inequalities, when already computed)."""
        self.y, self.damages = y, damages
        self.f, self.g, self.worst = nlp.objective(y, damages)
        self.c, self.J = (c, J) if c is not None else nlp.inequalities(y, damages)

    def counts(self) -> str:
        return (f"{self.stalls} stalls restarted, {self.qp_retries} QPs retried, "
                f"{self.escapes} rest(s) stretched")


def _merit(nlp: TimeGridNLP, rho: float, dead_zone: float, point: Trial | LoopState) -> float:
    """The l1 merit f + rho * breach at a point (its y, f and c)."""
    return point.f + rho * breach(nlp, point.y, point.c, dead_zone)


def _rejected(phi: float, phi0: float, slope: float, alpha: float) -> bool:
    """Whether a step of length alpha with merit phi misses the Armijo decrease from phi0."""
    return phi > phi0 + 1e-4 * alpha * min(slope, 0.0)


def _trial(nlp: TimeGridNLP, state: LoopState, step: np.ndarray) -> Trial:
    """The point y + step (clipped to the bounds) from the iterate, for the iterate's worst joint."""
    y = np.clip(state.y + step, nlp.lb, nlp.ub)
    damages = nlp.damages(y)
    return Trial(y, damages, nlp.trial_objective(y, damages, state.worst), *nlp.inequalities(y, damages))


def _qp_step(nlp: TimeGridNLP, state: LoopState, H, options: LoopOptions) -> QPResult | None:
    """The iteration's QP step, or None when the QP is to be tried again in a new region. The
    elastic QP in a box is never truly infeasible or unbounded: a failure is Clarabel breaking
    down. A smaller region is better conditioned; one collapsed by failed line searches starts
    again at its initial size, at most MAX_QP_BREAKDOWNS times (then the QPResult without a
    step is returned)."""
    qp = solve_qp(nlp, state.y, H, state.g, state.c, state.J, state.radius, max(10.0, 10.0 * state.rho),
                  options.qp_solver)
    if qp.step is None and (state.radius > 1e-6 or state.breakdowns < MAX_QP_BREAKDOWNS):
        if state.radius > 1e-6:
            state.radius *= 0.1
        else:
            state.radius, state.breakdowns = options.initial_radius, state.breakdowns + 1
        state.qp_retries += 1
        return None
    return qp


def _line_search(nlp: TimeGridNLP, state: LoopState, H, d: np.ndarray, penalty: float,
                 options: LoopOptions) -> tuple[Trial, np.ndarray, float]:
    """(accepted point, step d, alpha): backtracking on the merit from the full step d, after a
    second-order correction (Nocedal & Wright 18.3) if the full step is rejected, perhaps only
    for the curvature of the active limits (the Maratos effect): the QP again with the
    constraints' values at y + d, c(y + d) + J (d' - d) <= 0, and y + d' if the merit takes it.
    The predicted merit change (`slope`) is the model's objective change and the linearised
    violation the step leaves (the elastic QP need not remove all of it)."""
    zone = options.merit_dead_zone
    phi0 = _merit(nlp, state.rho, zone, state)
    violation_now = breach(nlp, state.y, state.c, zone)
    violation_model = breach(nlp, state.y + d, state.c + state.J @ d, zone)
    slope = state.g @ d - state.rho * (violation_now - violation_model)
    alpha = 1.0
    point = _trial(nlp, state, d)
    if _rejected(_merit(nlp, state.rho, zone, point), phi0, slope, 1.0):
        corrected = solve_qp(nlp, state.y, H, state.g, point.c - state.J @ d, state.J, state.radius, penalty,
                             options.qp_solver)
        if corrected.step is not None:
            candidate = _trial(nlp, state, corrected.step)
            if not _rejected(_merit(nlp, state.rho, zone, candidate), phi0, slope, 1.0):
                d, point = corrected.step, candidate
                state.corrections += 1
    while _rejected(_merit(nlp, state.rho, zone, point), phi0, slope, alpha) and alpha >= 1e-8:
        alpha *= 0.5
        point = _trial(nlp, state, alpha * d)
    return point, d, alpha


def _accept(nlp: TimeGridNLP, state: LoopState, point: Trial, d: np.ndarray, alpha: float,
            mu_qp: np.ndarray, options: LoopOptions) -> tuple[float, float]:
    """Move to the accepted point; returns (the radius the step was taken in, the violation
    there). The trust region grows after a full step, else shrinks to the accepted step. A
    resting feasible iterate jumps to its motion stretched over the cycle, when that is no worse
    (a move the merit accepts), and the loop goes on from there afresh. A region collapsed by
    line searches that fail even at 1e-8 steps while a limit is still broken would stay
    collapsed (the stationarity probe needs a feasible iterate): after COLLAPSED_ITERATIONS such
    iterations it starts again at its initial size."""
    radius_used = state.radius
    state.radius = (min(2.0 * state.radius, options.max_radius) if alpha == 1.0
                    else max(alpha * np.abs(d).max(), 1e-8))
    state.move_to(nlp, point.y, point.damages, point.c, point.J)
    state.mu = state.mu + alpha * (mu_qp - state.mu)
    if state.worst != state.last_worst:
        state.switches += 1
        state.last_worst = state.worst
    violation = nlp.violation(state.y, state.c)
    if state.escapes < options.rest_escapes and violation <= options.tol_violation:
        moved = stretched_rest(nlp, state.y, state.damages, options.tol_violation)
        if moved is not None:
            state.move_to(nlp, *moved)
            violation = nlp.violation(state.y, state.c)
            state.mu = np.zeros_like(state.mu)
            state.radius = options.initial_radius
            state.escapes += 1
    state.history.append(IterationRecord(state.f, violation))
    broken_and_stuck = radius_used <= 1e-7 and alpha < 1.0 and violation > options.tol_violation
    state.collapsed = state.collapsed + 1 if broken_and_stuck else 0
    if state.collapsed >= COLLAPSED_ITERATIONS:
        state.radius, state.collapsed, state.stalls = options.initial_radius, 0, state.stalls + 1
    return radius_used, violation


def _converged(nlp: TimeGridNLP, state: LoopState, hessian, d: np.ndarray, radius_used: float,
               violation: float, penalty: float, options: LoopOptions, it: int) -> Status | None:
    """OPTIMAL, OPTIMAL_INACCURATE or None (go on), with the reason in state.note. Stationary: a
    small QP step not cut by a collapsed trust region (failed line searches shrink it to ~1e-8 at
    an optimum and at a stall alike). A feasible iterate whose objective stopped moving is an
    optimum or a stall of the line search; a fresh QP at radius 1 tells them apart (an optimum
    predicts no decrease there), and after MAX_PROBE_STALLS stalls the loop ends
    OPTIMAL_INACCURATE."""
    recent = [h.objective for h in state.history[-4:]]
    change = max(recent) - min(recent)
    settled = len(recent) == 4 and change <= options.tol_objective * abs(recent[-1])
    inside = np.abs(d).max() < 0.5 * radius_used or radius_used >= options.min_stop_radius
    stationary = options.stop_on_step_alone and inside and np.abs(d).max() <= options.tol_step
    if violation <= options.tol_violation and settled and not stationary:
        H_here = hessian(state.y, state.mu, state.worst)
        probe = solve_qp(nlp, state.y, H_here, state.g, state.c, state.J, 1.0, penalty, options.qp_solver)
        if probe.step is not None:
            predicted = -(state.g @ probe.step + 0.5 * probe.step @ (H_here @ probe.step))
            stationary = predicted <= options.tol_stationary * abs(state.f)
            if not stationary:
                state.radius = options.initial_radius
                state.stalls, state.probe_stalls = state.stalls + 1, state.probe_stalls + 1
            if not stationary and state.probe_stalls > MAX_PROBE_STALLS:
                state.note = (f"the objective settled (change {change:.1e} over the last 3 iterations) but a QP "
                              f"still predicts a relative decrease of {predicted / abs(state.f):.1e} after "
                              f"{MAX_PROBE_STALLS} restarts of the trust region ({state.counts()})")
                return Status.OPTIMAL_INACCURATE
    if violation <= options.tol_violation and stationary:
        state.note = (f"converged in {it} iterations (QP step {np.abs(d).max():.1e}, objective change "
                      f"{change:.1e} over the last 3; {state.corrections} second-order corrections, "
                      f"{state.counts()})")
        return Status.OPTIMAL
    return None


def sqp_loop(nlp: TimeGridNLP, y0: np.ndarray, hessian, options: LoopOptions,
             reference: tuple[float, float] | None = None, deadline: Deadline | None = None) -> RawResult:
    """The shared SQP iteration. hessian(y, mu, worst) -> H (sparse or dense). reference =
    (worst damage, violation) the result must not be worse than (default: those of y0).
    deadline (the back-end's time limit) is checked before every iteration."""
    deadline = deadline or Deadline(None)
    state = LoopState.at(nlp, y0, options.initial_radius)
    start_f, start_violation = start_reference(nlp, state.y) if reference is None else reference
    state.history.append(IterationRecord(state.f, nlp.violation(state.y, state.c)))
    for it in range(1, options.maxiter + 1):
        deadline.check()
        H = hessian(state.y, state.mu, state.worst)
        qp = _qp_step(nlp, state, H, options)
        if qp is None:
            continue
        if qp.step is None:
            return RawResult(Status.ERROR, None, nit=it, history=tuple(state.history),
                             message=f"QP subproblem {qp.status} at iteration {it} (Clarabel broke down "
                                     f"{state.breakdowns + 1} times at the smallest trust region)",
                             extras={"grid_damage": nlp.damages(state.y)[0] * nlp.d_ref}, x=state.y[:nlp.n_x],
                             last_retiming=nlp.grid.retiming(state.y[:nlp.n_x]))
        mu_qp = np.minimum(qp.multipliers, MAX_MULTIPLIER)
        state.rho = updated_penalty(state.rho, qp)
        penalty = max(10.0, 10.0 * state.rho)     # for the correction and the probe QPs
        point, d, alpha = _line_search(nlp, state, H, qp.step, penalty, options)
        radius_used, violation = _accept(nlp, state, point, d, alpha, mu_qp, options)
        deadline.tick(f"SQP iteration {it}: objective {state.f:.6g}, limit breach {violation:.1e}")
        status = _converged(nlp, state, hessian, d, radius_used, violation, penalty, options, it)
        if status is not None:
            return _finish(nlp, state, status, it, start_f, start_violation, state.note)
    return _finish(nlp, state, Status.MAX_ITER, options.maxiter, start_f, start_violation,
                   f"stopped at the iteration limit {options.maxiter} ({state.corrections} second-order "
                   f"corrections, {state.counts()})")


def _finish(nlp: TimeGridNLP, state: LoopState, status: Status, it: int, start_f: float, start_violation: float,
            message: str) -> RawResult:
    """The loop's result at its iterate: an ERROR instead of a success that is worse or less
    feasible than the start."""
    y, history, switches = state.y, state.history, state.switches
    damages = nlp.damages(y)
    damage, goal = damages[0], nlp.goal(y, damages)
    violation = nlp.violation(y)
    x = y[:nlp.n_x]
    extras = {"worst_joint_switches": switches, "max_violation": violation, "grid_damage": damage * nlp.d_ref}
    if status.success and (violation > max(1e-6, start_violation) or worse(goal, start_f)):
        return RawResult(Status.ERROR, None, nit=it, history=tuple(history), extras=extras, x=x,
                         last_retiming=nlp.grid.retiming(x),
                         message=message + f"; but the result is worse or less feasible than the start "
                                           f"(violation {violation:.1e}, objective {goal:.6f} vs {start_f:.6f})")
    retiming = nlp.grid.retiming(x) if status.success else None
    return RawResult(status, retiming, objective=nlp.reported(goal), nit=it, history=tuple(history),
                     message=message + f"; the worst joint changed {switches} time(s)", extras=extras, x=x,
                     last_retiming=None if status.success else nlp.grid.retiming(x))
