"""JointPath: the fixed joint-space path q = f(s), s in [0, 1] (rad).

Built from an original trajectory q_o(t), t in [0, T], as f(s) = q_o(s T) (the paper's choice,
docs/design.md, notation): the timing s(t) = t / T reproduces the original motion exactly.
f is a quintic interpolating B-spline through the samples (C4, so f', f'', f''' are
continuous). An end that is at rest gets f' = f'' = 0 there exactly.
Chain rule: qd = f'(s) sd,  qdd = f''(s) sd^2 + f'(s) sdd.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from ..models.errors import ProblemError

SPLINE_DEGREE = 5
MIN_SAMPLES = SPLINE_DEGREE + 1
#: An end counts as "at rest" when its first-interval speed is below this share of the peak speed.
REST_SPEED_SHARE = 1e-3

Ends = Literal["auto", "rest", "free"]


class JointPath:
    """q = f(s) for s in [0, 1]; the samples it interpolates are kept (s_knots, q_knots)."""

    def __init__(self, spline: BSpline, original_duration_s: float, s_knots: np.ndarray,
                 q_knots: np.ndarray, starts_at_rest: bool, ends_at_rest: bool):
        self._f = spline
        self._derivatives = [spline.derivative(k) for k in (1, 2, 3, 4, 5)]
        self.original_duration_s = float(original_duration_s)
        self.s_knots = s_knots
        self.q_knots = q_knots
        self.starts_at_rest = starts_at_rest
        self.ends_at_rest = ends_at_rest

    @classmethod
    def from_samples(cls, time_s, q_rad, *, ends: Ends = "auto") -> JointPath:
        """f(s) = q_o(s T) through samples (t_k, q_k) of the original trajectory.

        ends: "rest" forces f' = f'' = 0 at both ends; "free" estimates them;
        "auto" chooses "rest" at an end whose first-interval speed is below
        REST_SPEED_SHARE of the peak sampled speed, else "free". A free end takes f' and f''
        from the cubic through its four end samples.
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
        duration = t[-1] - t[0]
        s = (t - t[0]) / duration
        speed = np.abs(np.diff(q, axis=0)) / steps[:, None]
        if not speed.max() > 0.0:
            raise ProblemError("motion samples: no joint moves, so there is nothing to re-time")
        peak = float(speed.max())
        at_rest = [ends == "rest" or (ends == "auto" and float(speed[i].max()) < REST_SPEED_SHARE * peak)
                   for i in (0, -1)]
        bc = tuple(_end_condition(s, q, end, rest) for end, rest in zip((0, -1), at_rest))
        spline = make_interp_spline(s, q, k=SPLINE_DEGREE, bc_type=bc, axis=0)
        return cls(spline, duration, s, q, at_rest[0], at_rest[1])

    @property
    def n_joints(self) -> int:
        return self.q_knots.shape[1]

    def q(self, s) -> np.ndarray:
        """f(s) [rad]; s is clipped to [0, 1]."""
        return self._f(np.clip(s, 0.0, 1.0))

    def dq_ds(self, s) -> np.ndarray:
        """f'(s) [rad per unit s]."""
        return self._derivatives[0](np.clip(s, 0.0, 1.0))

    def d2q_ds2(self, s) -> np.ndarray:
        """f''(s) [rad per unit s^2]."""
        return self._derivatives[1](np.clip(s, 0.0, 1.0))

    def d3q_ds3(self, s) -> np.ndarray:
        """f'''(s) [rad per unit s^3]."""
        return self._derivatives[2](np.clip(s, 0.0, 1.0))

    def d4q_ds4(self, s) -> np.ndarray:
        """Fourth derivative of f [rad per unit s^4] (piecewise linear: f is quintic)."""
        return self._derivatives[3](np.clip(s, 0.0, 1.0))

    def d5q_ds5(self, s) -> np.ndarray:
        """Fifth derivative of f [rad per unit s^5] (piecewise constant)."""
        return self._derivatives[4](np.clip(s, 0.0, 1.0))


def _end_condition(s: np.ndarray, q: np.ndarray, end: int, at_rest: bool) -> list:
    """[(1, f'), (2, f'')] at one end: zero at rest, else those of the cubic through the
    four samples at that end (a local estimate, exact for cubic motion)."""
    if at_rest:
        zeros = np.zeros(q.shape[1])
        return [(1, zeros), (2, zeros)]
    idx = np.arange(4) if end == 0 else np.arange(-4, 0)
    cubic = np.polynomial.polynomial.Polynomial.fit
    fits = [cubic(s[idx], q[idx, j], 3) for j in range(q.shape[1])]
    return [(order, np.array([fit.deriv(order)(s[end]) for fit in fits])) for order in (1, 2)]
