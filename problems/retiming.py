"""Retiming: a new timing s(t) of the fixed path, t in [0, duration_s], as a scipy PPoly.

After its duration the motion rests at s = 1 until the cycle time (rests add no damage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PPoly

from ..models.errors import ProblemError

#: How close to its start or end value s must stay over a piece for the piece to count as a rest.
REST_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Retiming:
    """s(t) on [0, duration_s]: the PPoly and its first two derivatives."""

    s_of_t: PPoly

    def __post_init__(self):
        if self.s_of_t.x[0] != 0.0:
            raise ProblemError(f"a retiming starts at t = 0, got t = {self.s_of_t.x[0]}")

    @classmethod
    def uniform(cls, duration_s: float) -> Retiming:
        """s(t) = t / T: the original motion."""
        return cls(PPoly(np.array([[1.0 / duration_s], [0.0]]), np.array([0.0, duration_s])))

    @classmethod
    def quintic_hermite(cls, t_s, s, sd, sdd) -> Retiming:
        """The C2 s(t) through samples (t_k, s_k, sd_k, sdd_k): on each piece of length h the
        quintic s_k + sd_k tau + sdd_k tau^2 / 2 + c3 tau^3 + c4 tau^4 + c5 tau^5 that meets
        (s, sd, sdd) at both ends; with d = s1 - s0 - sd0 h - sdd0 h^2 / 2, e = sd1 - sd0 - sdd0 h
        and f = sdd1 - sdd0:
            c3 = (10 d - 4 e h + f h^2 / 2) / h^3,  c4 = (-15 d + 7 e h - f h^2) / h^4,
            c5 = (6 d - 3 e h + f h^2 / 2) / h^5."""
        t, s, sd, sdd = (np.asarray(x, dtype=float) for x in (t_s, s, sd, sdd))
        h = np.diff(t)
        d = s[1:] - s[:-1] - sd[:-1] * h - 0.5 * sdd[:-1] * h ** 2
        e = sd[1:] - sd[:-1] - sdd[:-1] * h
        f = sdd[1:] - sdd[:-1]
        c3 = (10.0 * d - 4.0 * e * h + 0.5 * f * h ** 2) / h ** 3
        c4 = (-15.0 * d + 7.0 * e * h - f * h ** 2) / h ** 4
        c5 = (6.0 * d - 3.0 * e * h + 0.5 * f * h ** 2) / h ** 5
        return cls(PPoly(np.stack([c5, c4, c3, 0.5 * sdd[:-1], sd[:-1], s[:-1]]), t))

    @property
    def duration_s(self) -> float:
        return float(self.s_of_t.x[-1])

    def sample(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, sd, sdd) at times t_s; after the duration: (s_end, 0, 0)."""
        t = np.asarray(t_s, dtype=float)
        inside = t <= self.duration_s
        tc = np.minimum(t, self.duration_s)
        s = self.s_of_t(tc)
        sd = np.where(inside, self.s_of_t.derivative(1)(tc), 0.0)
        sdd = np.where(inside, self.s_of_t.derivative(2)(tc), 0.0)
        return s, sd, sdd

    def without_rests(self, cycle_time_s: float, tolerance: float = REST_TOLERANCE) -> Retiming | None:
        """The same motion slowed uniformly to fill the cycle: the pieces at the start in which
        s stays within `tolerance` of s(0), and those at the end in which it stays within it of its
        final value (an optimiser's rest may creep: 6e-9 over 9 steps), are dropped
        along with the rest after the duration, and the moving part [t0, t1] is stretched,
        s'(t) = s(t0 + t (t1 - t0) / cycle_time_s) (a piece's coefficient of (t - x_i)^p times
        r^p, r = (t1 - t0) / cycle_time_s). A rest costs time and saves no damage, and the slower
        motion needs less torque for the same path. None if the motion has no rest."""
        pp = self.s_of_t
        x, c = pp.x, pp.c
        probe = np.linspace(0.0, 1.0, 5)
        values = pp(x[:-1, None] + probe[None, :] * np.diff(x)[:, None])        # (pieces, 5)
        at_start = np.all(np.abs(values - values[0, 0]) <= tolerance, axis=1)
        at_end = np.all(np.abs(values - values[-1, -1]) <= tolerance, axis=1)
        first = int(np.argmin(at_start)) if not at_start.all() else c.shape[1]
        last = c.shape[1] - int(np.argmin(at_end[::-1])) if not at_end.all() else 0
        if first >= last:
            return None
        t0, t1 = x[first], x[last]
        if t0 == 0.0 and t1 >= cycle_time_s:
            return None
        ratio = (t1 - t0) / cycle_time_s
        powers = np.arange(c.shape[0] - 1, -1, -1)[:, None]
        return Retiming(PPoly(c[:, first:last] * ratio ** powers, (x[first:last + 1] - t0) / ratio))
