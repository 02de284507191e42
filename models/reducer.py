"""Reducer life: the Nabtesco RV rating, the paper's eq. (1). The one place the formula lives.

Rated life L = K (N0 / Nm) (T0 / Tm)^c is written with one constant
    lambda = K * N0 * T0^c            [h * (rad/s) * (N m)^c],  c = 10/3,
with speeds in rad/s at the reducer output. Nm and Tm are the speed-weighted averages over
the whole cycle (rests included), so over one cycle of length T [s]
    damage = integral_0^T |qd(t)| |tau_out(t)|^c dt / lambda      [s / h]
    L      = T / damage                                            [h]
and the cycles to failure are 3600 * L / T = 3600 / damage. A joint that does not move
takes no damage and has infinite life.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ModelError

#: Nabtesco's rating point: 6000 h at 15 rpm output speed.
RATED_LIFE_H = 6000.0
RATED_SPEED_RAD_S = 15.0 * 2.0 * math.pi / 60.0  # = pi/2


@dataclass(frozen=True)
class Rating:
    """A datasheet rating point: the reducer lasts life_h hours at speed_rad_s (output) under
    torque_nm (output)."""

    torque_nm: float
    speed_rad_s: float
    life_h: float


@dataclass(frozen=True)
class Reducer:
    """Life data of one reducer.

    life_lambda: K N0 T0^c in h * (rad/s) * (N m)^c.  life_exponent: c (10/3 for RV reducers).
    rating: the datasheet point lambda was computed from (None when lambda was given).
    """

    life_lambda: float
    life_exponent: float = 10.0 / 3.0
    model: str = ""
    rating: Rating | None = None

    def __post_init__(self):
        if not (math.isfinite(self.life_lambda) and self.life_lambda > 0):
            raise ModelError(f"reducer life_lambda must be a positive number, got {self.life_lambda!r}")
        if not (math.isfinite(self.life_exponent) and self.life_exponent > 0):
            raise ModelError(f"reducer life_exponent must be positive, got {self.life_exponent!r}")

    @classmethod
    def from_rating(cls, rated_torque_nm: float, rated_life_h: float = RATED_LIFE_H,
                    rated_speed_rad_s: float = RATED_SPEED_RAD_S, life_exponent: float = 10.0 / 3.0,
                    model: str = "") -> Reducer:
        """lambda = L0 * N0 * T0^c from a datasheet rating (L0 h at N0 rad/s under T0 N m)."""
        return cls(rated_life_h * rated_speed_rad_s * rated_torque_nm ** life_exponent, life_exponent, model,
                   Rating(rated_torque_nm, rated_speed_rad_s, rated_life_h))

    def rated_torque_nm(self, rated_life_h: float = RATED_LIFE_H,
                        rated_speed_rad_s: float = RATED_SPEED_RAD_S) -> float:
        """T0 such that lambda = rated_life_h * rated_speed_rad_s * T0^c."""
        return (self.life_lambda / (rated_life_h * rated_speed_rad_s)) ** (1.0 / self.life_exponent)

    def damage_density(self, speed_rad_s, torque_nm):
        """|qd| |tau|^c / lambda, the damage per second of motion [1/h]."""
        return np.abs(speed_rad_s) * np.abs(torque_nm) ** self.life_exponent / self.life_lambda

    def damage(self, time_s, speed_rad_s, torque_nm) -> float:
        """Damage of one cycle sampled at time_s: the trapezoid rule on damage_density [s/h]."""
        return float(np.trapezoid(self.damage_density(speed_rad_s, torque_nm), time_s))


def life_h(cycle_time_s: float, damage: float) -> float:
    """Rated life in hours of a cycle of cycle_time_s seconds that does `damage` per cycle."""
    return math.inf if damage <= 0.0 else cycle_time_s / damage
