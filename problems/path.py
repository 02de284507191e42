"""JointPath: the fixed joint-space path q = f(s), s in [0, 1] (rad).

Built from an original trajectory q_o(t), t in [0, T], as f(s) = q_o(s T) (the paper's choice,
docs/design.md, notation): the timing s(t) = t / T reproduces the original motion (exactly,
or to the samples' last written decimal where f is the rounding fit below).
f is a quintic interpolating B-spline through the samples (C4, so f', f'', f''' are
continuous; the rounding fit below may be only C2 at a jerk step). An end that is at rest gets
f' = f'' = 0 there exactly.

Samples written with few decimals. The interpolant's third derivative amplifies the samples'
rounding by about 1 / h^3 (h the sample spacing): 9 decimals at 500 Hz made a quintic's jerk
zigzag from each sample to the next (JointPath.jerk_jitter), and jerk limits, which follow it,
stalled the time-grid back-ends (docs/inputs.md). Where every joint's samples are whole
numbers of their last decimal (fixed decimals per joint, as %.9f writes them) and the
interpolant's jerk zigzags by more than JERK_JITTER_SHARE, f is instead the quintic
least-squares spline with a knot every m-th sample, the largest m whose fit stays within one
unit of that decimal of every sample, with the same end conditions (_rounding_fit): the same
path to the file's own precision. Where the motion's jerk jumps (a via point joining two
quintics), the fit has a triple knot, so f is C2 there and f''' jumps as the motion's does
(_jerk_steps; JointPath.jerk_steps_s). Where no such fit exists (noise larger than the
rounding), where the fit would jerk more than the interpolant (a jump too small to be found,
overshot by a coarser fit) or where the noise is not rounding, the interpolant stays.
Chain rule: qd = f'(s) sd,  qdd = f''(s) sd^2 + f'(s) sdd.

Joints the path does not move. Samples from inverse kinematics carry noise: a joint the
motion does not use (the M-16iB's J4 on a tool-down move) wanders by about 1e-10 rad, and the
spline through it has an f' of random sign, so Coulomb friction fc sign(qd) would flip by
+-2 fc from one controller sample to the next. A joint whose samples span at most
STILL_SHARE of the largest span of any joint is set exactly constant (its mean) when the
path is built: f' = 0 there, so its speed and its Coulomb term are exactly zero. The share
is relative because the samples' units of noise scale with the motion's size; 1e-6 of a
1 rad move is 1 urad, far below an encoder count of an industrial arm and far above IK
noise. Where a moving joint stands still for a stretch, coulomb_sign applies the same idea
per point: sign(f') counts as 0 where |f'_j| is at most STILL_SHARE of the joint's peak |f'_j|.
"""

from __future__ import annotations

from functools import partial
from typing import Literal

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.interpolate import BSpline, make_interp_spline
from scipy.optimize import minimize_scalar

from ..models.errors import ProblemError

SPLINE_DEGREE = 5
MIN_SAMPLES = SPLINE_DEGREE + 1
#: An end counts as "at rest" when its first interval's mean speed, or its speed from the cubic
#: through its four end samples, is below this share of the peak sampled speed (the latter only
#: where the mean speed is the cubic's acceleration's from rest: JointPath.from_samples).
REST_SPEED_SHARE = 1e-3
#: A joint counts as not moved by the path where its motion is at most this share of the
#: motion's scale (module doc): its samples' span against the largest joint span, and per
#: point |f'_j| against the joint's peak |f'_j|.
STILL_SHARE = 1e-6
#: Points at which a joint's peak |f'| is taken (the spline is dense in s between them).
_PEAK_PROBES = 4001

Ends = Literal["auto", "rest", "free"]


class JointPath:
    """q = f(s) for s in [0, 1]; the samples it is built from are kept (s_knots, q_knots)."""

    def __init__(self, spline: BSpline, original_duration_s: float, s_knots: np.ndarray,
                 q_knots: np.ndarray, starts_at_rest: bool, ends_at_rest: bool, *,
                 sample_units_rad: np.ndarray | None = None, rounding_fit: bool = False,
                 jerk_steps_s=()):
        self._f = spline
        # at a triple knot (a jerk step) f is only C2, and BSpline.derivative refuses the higher
        # orders' splines; evaluated with nu, each order is that of the piece on the point's right
        self._derivatives = ([partial(spline, nu=order) for order in (1, 2, 3, 4, 5)] if len(jerk_steps_s)
                             else [spline.derivative(order) for order in (1, 2, 3, 4, 5)])
        self.original_duration_s = float(original_duration_s)
        self.s_knots = s_knots
        self.q_knots = q_knots
        self.starts_at_rest = starts_at_rest
        self.ends_at_rest = ends_at_rest
        #: Per joint, the unit of the samples' last written decimal (None: written with more
        #: digits), and whether f is the rounding fit within it instead of the interpolant
        #: (from_samples, module doc).
        self.sample_units_rad = sample_units_rad
        self.rounding_fit = rounding_fit
        #: Where the rounding fit lets f''' jump (path parameters s; empty for the interpolant).
        self.jerk_steps_s = np.asarray(jerk_steps_s, dtype=float)
        # joints with constant samples: their derivatives are exactly 0 (a spline through constant
        # data has f' of 1e-14, with a sign)
        self._constant = np.ptp(q_knots, axis=0) == 0.0
        peak = np.abs(self.dq_ds(np.linspace(0.0, 1.0, _PEAK_PROBES))).max(axis=0)
        self._still_speed = STILL_SHARE * peak   # |f'_j| at or below this: joint j stands still

    @classmethod
    def from_samples(cls, time_s, q_rad, *, ends: Ends = "auto") -> JointPath:
        """f(s) = q_o(s T) through samples (t_k, q_k) of the original trajectory.

        ends: "rest" forces f' = f'' = 0 at both ends; "free" estimates them;
        "auto" chooses "rest" (f' = f'' = 0 there) at an end whose first interval's mean speed
        is below REST_SPEED_SHARE of the peak sampled speed, or where the cubic through its four
        end samples has a speed below that share and the mean speed is the cubic's
        acceleration's from rest, a h / 2, to that share; else "free" (f' and f'' from that
        cubic). The mean speed
        alone counted a motion that leaves rest accelerating, a trapezoid or a clamped spline,
        as moving, since it grows with the sample period; the check of the mean speed keeps
        noise or a slow moving end from passing for rest. (A quintic from rest has no end
        acceleration, and its mean speed falls with the sample period: sampled at 100 Hz or
        slower it still reads as moving.) An end where every joint turns back at once rests for an
        instant and counts as at rest. Joints the samples barely move are set exactly constant
        first (module doc, STILL_SHARE).
        """
        t = np.asarray(time_s, dtype=float)
        q = np.asarray(q_rad, dtype=float)
        if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size:
            raise ProblemError(f"motion samples: need t of shape (N,) and q of shape (N, n_joints); "
                               f"got t {t.shape} and q {q.shape}")
        if t.size < MIN_SAMPLES:
            raise ProblemError(f"motion samples: {t.size} samples; give at least {MIN_SAMPLES}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
            bad = int(np.flatnonzero(~(np.isfinite(t) & np.all(np.isfinite(q), axis=1)))[0])
            raise ProblemError(f"motion samples: NaN or inf at sample {bad} (t = {float(t[bad]):g}); "
                               f"remove or repair that row")
        steps = np.diff(t)
        if np.any(steps <= 0):
            bad = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise ProblemError(f"motion samples: time is not strictly increasing at sample {bad} "
                               f"(t = {t[bad - 1]} then {t[bad]}); sort the rows or drop duplicates")
        if ends not in ("auto", "rest", "free"):
            raise ProblemError(f"ends must be 'auto', 'rest' or 'free', got {ends!r}")
        units = _decimal_units(q)   # of the samples as written (a still joint's mean is not)
        q = _still_joints_snapped(q)
        duration = t[-1] - t[0]
        s = (t - t[0]) / duration
        speed = np.abs(np.diff(q, axis=0)) / steps[:, None]
        if not speed.max() > 0.0:
            raise ProblemError("motion samples: no joint moves, so there is nothing to re-time")
        peak = float(speed.max())
        conditions, at_rest = [], []
        for end in (0, -1):
            first, second = _end_derivatives(s, q, end)   # f', f'' of the cubic through the end samples
            tolerance = REST_SPEED_SHARE * peak
            by_mean = float(speed[end].max()) < tolerance
            # the cubic says the end rests, and the end interval's mean speed is what its
            # acceleration alone gives it from rest (a h / 2): noise or a slow moving end is not
            by_cubic = (float(np.abs(first).max()) / duration < tolerance
                        and float(np.abs(speed[end] - np.abs(second) / duration ** 2 * steps[end] / 2).max())
                        < tolerance)
            rests = ends == "rest" or (ends == "auto" and (by_mean or by_cubic))
            at_rest.append(rests)
            zeros = np.zeros(q.shape[1])
            # at rest f' = f'' = 0: the boundary rule leaves a rest end free, and the evaluator
            # holds an end's acceleration to the original's where that is not zero
            conditions.append([(1, zeros), (2, zeros)] if rests else [(1, first), (2, second)])
        spline = make_interp_spline(s, q, k=SPLINE_DEGREE, bc_type=tuple(conditions), axis=0)
        path = cls(spline, duration, s, q, *at_rest, sample_units_rad=units)
        if units is None or path.jerk_jitter().max() <= JERK_JITTER_SHARE:
            return path
        fit = _rounding_fit(s, q, conditions, at_rest, units)
        if fit is None:
            return path
        fitted = cls(fit[0], duration, s, q, *at_rest, sample_units_rad=units, rounding_fit=True, jerk_steps_s=fit[1])
        # a jump of the jerk too small for the finest fit to miss (_jerk_steps) gets no step, and
        # a coarser fit may overshoot there (the phases of an S-curve: 60 % over the peak)
        return fitted if np.all(fitted.peak_jerk() <= path.peak_jerk()) else path

    def _derivative(self, order: int, s) -> np.ndarray:
        """d^order f / ds^order at s (clipped to [0, 1]), exactly 0 for the joints with constant samples."""
        value = self._derivatives[order - 1](np.clip(s, 0.0, 1.0))
        value[..., self._constant] = 0.0
        return value

    @property
    def n_joints(self) -> int:
        return self.q_knots.shape[1]

    def coulomb_sign(self, s) -> np.ndarray:
        """sign(f'(s)) per joint, 0 where the joint stands still (|f'_j| at most STILL_SHARE of
        its peak): the sign Coulomb friction fc sign(qd) takes for sd > 0 (module doc)."""
        d1 = self.dq_ds(s)
        return np.where(np.abs(d1) > self._still_speed, np.sign(d1), 0.0)

    def q(self, s) -> np.ndarray:
        """f(s) [rad]; s is clipped to [0, 1]."""
        return self._f(np.clip(s, 0.0, 1.0))

    def dq_ds(self, s) -> np.ndarray:
        """f'(s) [rad per unit s]."""
        return self._derivative(1, s)

    def d2q_ds2(self, s) -> np.ndarray:
        """f''(s) [rad per unit s^2]."""
        return self._derivative(2, s)

    def d3q_ds3(self, s) -> np.ndarray:
        """f'''(s) [rad per unit s^3]."""
        return self._derivative(3, s)

    def d4q_ds4(self, s) -> np.ndarray:
        """Fourth derivative of f [rad per unit s^4] (piecewise linear: f is quintic)."""
        return self._derivative(4, s)

    def d5q_ds5(self, s) -> np.ndarray:
        """Fifth derivative of f [rad per unit s^5] (piecewise constant)."""
        return self._derivative(5, s)

    def peak_jerk(self) -> np.ndarray:
        """Per joint, the largest |f'''| at the samples and midway between them."""
        s = self.s_knots
        return np.abs(np.concatenate([self.d3q_ds3(s), self.d3q_ds3(0.5 * (s[:-1] + s[1:]))])).max(axis=0)

    def jerk_jitter(self) -> np.ndarray:
        """Per joint, how much the third derivative zigzags between the samples: the median over
        the sample intervals [s_k, s_k+1] of |f3(middle) - (f3(s_k) + f3(s_k+1)) / 2|, f3 = f''',
        over the joint's peak |f3| at those points (0 for a joint without jerk). Across one
        interval the third derivative of smooth samples is nearly linear (the middle's deviation
        is about h^2 f^(5) / 8); rounding in the samples' last digit enters it amplified by about
        1 / h^3 and makes it zigzag from each sample to the next (docs/inputs.md). The median,
        because a genuine jerk step (a via point joining two quintics) is one interval and noise
        is every one."""
        s = self.s_knots
        middle = 0.5 * (s[:-1] + s[1:])
        at_samples, at_middles = self.d3q_ds3(s), self.d3q_ds3(middle)
        deviation = np.median(np.abs(at_middles - 0.5 * (at_samples[:-1] + at_samples[1:])), axis=0)
        peak = self.peak_jerk()
        return np.divide(deviation, peak, out=np.zeros_like(deviation), where=peak > 0.0)


def _still_joints_snapped(q: np.ndarray) -> np.ndarray:
    """q with every joint whose samples span at most STILL_SHARE of the largest joint span set to
    its mean (module doc)."""
    span = np.ptp(q, axis=0)
    still = span <= STILL_SHARE * span.max()
    if not still.any():
        return q
    q = q.copy()
    q[:, still] = q[:, still].mean(axis=0)
    return q


def _end_derivatives(s: np.ndarray, q: np.ndarray, end: int) -> tuple[np.ndarray, np.ndarray]:
    """(f', f'') per joint at one end (0 or -1), of the cubic through the four samples there
    (a local estimate, exact for cubic motion)."""
    idx = np.arange(4) if end == 0 else np.arange(-4, 0)
    cubic = np.polynomial.polynomial.Polynomial.fit
    fits = [cubic(s[idx], q[idx, j], 3) for j in range(q.shape[1])]
    first, second = (np.array([fit.deriv(order)(s[end]) for fit in fits]) for order in (1, 2))
    return first, second


#: A joint's jerk_jitter above this share of its peak is its samples' rounding, not its motion:
#: the samples tried whose jerk is smooth stay below it (the embedded cases; the test arms'
#: moves, 9 decimals at 100 Hz; quintics with all their digits, far below), quintics written
#: with 9 decimals at 500 Hz are above it (docs/inputs.md).
JERK_JITTER_SHARE = 0.01
#: Samples per knot interval the rounding fit tries (_rounding_fit); the largest that fits wins.
SMOOTHING_SPANS = (2, 4, 8, 16, 32)
#: The most jerk steps the rounding fit gives the path (_jerk_steps); samples missed in more
#: stretches than this are noise, not a motion's phases.
MAX_JERK_STEPS = 32
#: Knot intervals beside a stretch whose samples the search for a jerk step's place fits (_best_place).
LOCATE_MARGIN = 6
#: The decimals looked for in the samples (_decimal_units): beyond 10 the float64 spacing of a
#: few radians is no longer far below one unit.
MAX_DECIMALS = 10


def _decimal_units(q: np.ndarray) -> np.ndarray | None:
    """Per joint, the unit of its samples' last written decimal, 10^-d for the least
    d <= MAX_DECIMALS at which every sample of the joint is a whole number of units (to 1e-3 of
    one); None if some joint has more digits (written in full, or noise that is not rounding).
    Read from the samples as given, before a still joint is snapped to its mean."""
    units = np.zeros(q.shape[1])
    for j in range(q.shape[1]):
        for decimals in range(1, MAX_DECIMALS + 1):
            scaled = q[:, j] * 10.0 ** decimals
            if np.all(np.abs(scaled - np.round(scaled)) <= 1e-3):
                units[j] = 10.0 ** -decimals
                break
        else:
            return None
    return units


def _rounding_fit(s: np.ndarray, q: np.ndarray, conditions, at_rest,
                  units: np.ndarray) -> tuple[BSpline, np.ndarray] | None:
    """(spline, jerk steps) of the quintic least-squares fit to samples rounded to `units` (per
    joint), or None if none stays within one unit of every sample (the rounding moved them by
    half a unit at most). Its knots: one every m-th sample, for the largest m of SMOOTHING_SPANS
    that fits, and a triple knot at each of the motion's jerk steps (_jerk_steps), where f''' may
    jump as the samples' own does; it meets the interpolant's end conditions. The rounding leaves
    a step's place uncertain by a fraction of a sample (a step J moved by d changes f by about
    J d^3 / 6), and a misplaced step bends the fit's jerk beside it; each span places the steps
    again within a sample of where they were found, and half a sample from the others (so
    two steps cannot meet), where its stiffer fit tells places apart."""
    found = _jerk_steps(s, q, conditions, at_rest, units)
    if found is None:
        return None
    h = (s[-1] - s[0]) / (s.size - 1)
    for span in sorted(SMOOTHING_SPANS, reverse=True):
        if s.size // span < 2 * SPLINE_DEGREE:
            continue
        steps = found.copy()
        for i, step in enumerate(found):
            others = np.delete(steps, i)
            below, above = others[others < step], others[others > step]
            bounds = (max(step - h, s[SPLINE_DEGREE], below.max(initial=-np.inf) + h / 2),
                      min(step + h, s[-1 - SPLINE_DEGREE], above.min(initial=np.inf) - h / 2))
            steps[i] = _best_place(s, q, span, others, bounds, conditions, at_rest, units)
        spline, fitted = _lsq_spline(s, q, _fit_knots(s, span, np.sort(steps)), conditions, at_rest)
        if np.all(np.abs(fitted - q) <= units):
            return spline, np.sort(steps)
    return None


def _best_place(s: np.ndarray, q: np.ndarray, span: int, others: np.ndarray, bounds: tuple[float, float],
                conditions, at_rest, units: np.ndarray, scanned: bool = False) -> float:
    """The s in `bounds` for one more jerk step beside `others` whose fit (a knot every span-th
    sample) misses the samples least, by a bounded search to a ten-thousandth of a sample;
    scanned: the search is between the neighbours of the best of a scan at half a
    sample, and `bounds` is kept free of the other knots (the misfit is then continuous in s).
    The fit is that of the samples within LOCATE_MARGIN knot intervals of `bounds`, its ends free
    (a step moves the fit only near it), unless that reaches an end of the path: the whole fit
    cost a 10 000-sample move with 12 steps over a minute."""
    h = (s[-1] - s[0]) / (s.size - 1)
    near = np.abs(s - np.clip(s, *bounds)) <= LOCATE_MARGIN * span * h
    window = None if near[0] or near[-1] else (s[near][0], s[near][-1])
    s_fit, q_fit = (s, q) if window is None else (s[near], q[near])
    if window is not None:
        conditions, at_rest = ([], []), (False, False)

    def misfit(place):
        knots = _fit_knots(s, span, np.sort(np.append(others, place)), clear=bounds if scanned else None,
                           window=window)
        return _misfit(s_fit, q_fit, knots, conditions, at_rest, units)

    if scanned:
        scan = np.arange(bounds[0] + h / 4, bounds[1], h / 2)
        if not scan.size:
            scan = np.array([0.5 * (bounds[0] + bounds[1])])
        best = int(np.argmin([misfit(place) for place in scan]))
        bounds = (scan[max(best - 1, 0)], scan[min(best + 1, scan.size - 1)])
    return float(minimize_scalar(misfit, bounds=bounds, method="bounded", options={"xatol": 1e-4 * h}).x)


def _misfit(s, q, knots, conditions, at_rest, units) -> float:
    """The least-squares spline's sum of squared misses of the samples, in units of their rounding."""
    return float(np.square((_lsq_spline(s, q, knots, conditions, at_rest)[1] - q) / units).sum())


def _fit_knots(s: np.ndarray, span: int, steps: np.ndarray, clear: tuple[float, float] | None = None,
               window: tuple[float, float] | None = None, offset: int = 0) -> np.ndarray:
    """The fit's knots: every span-th sample, none within span / 2 samples of a jerk step (nor
    inside `clear`, a stretch kept free while a step is located there), and three at each step;
    on [0, 1], or only those inside `window` with its ends as the end knots."""
    k, n = SPLINE_DEGREE, s.size
    inner = s[np.arange(span + offset, n - span, span)]
    near = 0.5 * span * (s[-1] - s[0]) / (n - 1)
    for step in steps:
        inner = inner[np.abs(inner - step) > near]
    if clear is not None:
        inner = inner[(inner < clear[0]) | (inner > clear[1])]
    start, end = window or (0.0, 1.0)
    if window is not None:
        inner, steps = inner[(inner > start) & (inner < end)], steps[(steps > start) & (steps < end)]
    inner = np.sort(np.concatenate([inner, np.repeat(steps, 3)]))
    return np.concatenate([np.full(k + 1, start), inner, np.full(k + 1, end)])


def _jerk_steps(s: np.ndarray, q: np.ndarray, conditions, at_rest, units: np.ndarray) -> np.ndarray | None:
    """Where the motion's jerk jumps (a via point joining two quintics), as path parameters s,
    for the rounding fit; None where the samples fit no such spline.
    The finest fits (a knot every other sample, SMOOTHING_SPANS[0], on the even and on the odd
    samples) follow any smooth motion within the rounding, so the samples one of them misses by
    more than one unit sit around a jump of the jerk, which a C4 spline cannot make (one fit
    alone follows a jump at one of its knots closely enough: an S-curve's phases at whole
    samples, half of which it missed). Greedily, the stretch of misses with the largest one gets
    a triple knot (f''' free to jump there) at the s that fits best, found by a scan at half a
    sample and a bounded search between the scan's neighbours, the stretch kept free of
    other knots so that the fit is continuous in s; until nothing is missed. More than
    MAX_JERK_STEPS stretches, a step that does not make its stretch fit, or one within a sample
    of another, is noise the fit cannot take (None)."""
    span, h = SMOOTHING_SPANS[0], (s[-1] - s[0]) / (s.size - 1)
    steps = np.zeros(0)
    def misses(steps):
        return np.max([(np.abs(_lsq_spline(s, q, _fit_knots(s, span, steps, offset=offset), conditions, at_rest)[1]
                                - q) / units).max(axis=1) for offset in range(span)], axis=0)

    miss = misses(steps)
    for _ in range(MAX_JERK_STEPS + 1):
        missed = np.flatnonzero(miss > 1.0)
        if not missed.size:
            return steps
        stretches = np.split(missed, np.flatnonzero(np.diff(missed) > 2 * SPLINE_DEGREE) + 1)
        if steps.size + len(stretches) > MAX_JERK_STEPS:
            return None
        worst = max(stretches, key=lambda stretch: miss[stretch].max())
        # a step keeps SPLINE_DEGREE samples from either end: nearer, it would share the end's
        # coefficients (merged at a rest end) and leave the knots unordered past the end
        stretch = (max(s[max(worst[0] - 1, 0)], s[SPLINE_DEGREE]), min(s[min(worst[-1] + 1, s.size - 1)],
                                                                       s[-1 - SPLINE_DEGREE]))
        if stretch[0] >= stretch[1]:
            return None
        found = _best_place(s, q, span, steps, stretch, conditions, at_rest, units, scanned=True)
        if np.any(np.abs(steps - found) < h):   # a second step within a sample: not a phase of a motion
            return None
        steps = np.sort(np.append(steps, found))
        miss = misses(steps)
        if miss[worst].max() > 1.0:
            return None
    return None


def _lsq_spline(s: np.ndarray, q: np.ndarray, knots: np.ndarray, conditions, at_rest) -> tuple[BSpline, np.ndarray]:
    """(spline, its values at s) of the quintic least-squares spline on `knots` through the
    samples, meeting the interpolant's end conditions. Coefficients c = R x: at an end at rest
    the three outermost are one (R merges their columns), so f' = f'' = 0 there exactly (at a
    clamped end f' depends on the two outermost coefficients, f'' on three); a moving end's f',
    f'' are the rows C c = d. The least squares on the basis B under them is one sparse KKT
    system, every joint a right-hand side."""
    k = SPLINE_DEGREE
    n_coef = knots.size - k - 1
    merged = np.arange(n_coef)
    if at_rest[0]:
        merged = np.maximum(merged - 2, 0)
    if at_rest[1]:
        merged = np.minimum(merged, merged[-1] - 2)
    R = sp.csc_matrix((np.ones(n_coef), (np.arange(n_coef), merged)), shape=(n_coef, merged[-1] + 1))
    rows, values = [], []
    for end, rests, pair in zip((0.0, 1.0), at_rest, conditions, strict=True):
        if rests:
            continue
        near = np.arange(3) if end == 0.0 else np.arange(n_coef - 3, n_coef)
        for order, value in pair:
            row = np.zeros(n_coef)
            for i in near:
                unit_coef = np.zeros(n_coef)
                unit_coef[i] = 1.0
                row[i] = BSpline(knots, unit_coef, k).derivative(order)(end)
            rows.append(row)
            values.append(value)
    basis = BSpline.design_matrix(s, knots, k).tocsc() @ R
    kkt, rhs = (basis.T @ basis).tocsc(), basis.T @ q
    if rows:
        C = sp.csr_matrix(np.array(rows)) @ R
        kkt, rhs = sp.bmat([[kkt, C.T], [C, None]], format="csc"), np.vstack([rhs, np.array(values)])
    x = spla.splu(kkt).solve(rhs)[:R.shape[1]]
    return BSpline(knots, R @ x, k), basis @ x
