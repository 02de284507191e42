"""Retiming: a new timing s(t) of the fixed path, t in [0, duration_s], as a scipy PPoly.

After its duration the motion rests at s = 1 until the cycle time (rests add no damage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PPoly

from ..models.errors import ProblemError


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
