"""A timing sampled as a controller runs it: the evaluator's trace and its finite differences.

The timing s(t) is sampled at rate_hz over the whole cycle [0, T] (a motion that ends early
rests at s = 1 until T; one whose end moves cannot rest and is sampled over its own duration,
problems/boundaries.py), mapped through the path f, and run through pinocchio RNEA directly:
    q = f(s), qd = f'(s) sd, qdd = f''(s) sd^2 + f'(s) sdd,
    tau_out = rnea(q, qd, qdd), tau_drv = tau_out + Ir qdd + fc sign(qd) + fv qd,
with sign(qd) = 0 where the path does not move the joint (JointPath.coulomb_sign).
The rates a controller sees are finite differences between neighbouring samples,
    jerk_k = (qdd_{k+1} - qdd_k) / (t_{k+1} - t_k),  torque rate_k likewise on tau_drv - fc sign(qd),
so an s-grid timing, whose sdd jumps at its nodes, shows those jumps as they are. The Coulomb
term is left out of the torque rate and step: it steps by fc (2 fc) wherever a joint starts or
stops (reverses), at places the path fixes, whatever the timing, so no timing can lower it and
a limit on it would either forbid every timing or say nothing.
The evaluator (problems/evaluate.py) and the original's roughness (problems/smoothness.py)
both read these, so a limit taken from the original is judged by the same numbers.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from ..models.errors import ProblemError
from .problem import Problem
from .retiming import Retiming

DEFAULT_RATE_HZ = 1000.0


@dataclass(frozen=True)
class Trace:
    """A sampled trajectory: arrays over time (n_samples[, n_joints])."""

    t_s: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    qdd_rad_s2: np.ndarray
    tau_out_nm: np.ndarray
    tau_drv_nm: np.ndarray
    coulomb_nm: np.ndarray       # fc sign(qd), the part of tau_drv that steps at starts and stops

    @property
    def jerk_rad_s3(self) -> np.ndarray:
        """d qdd / dt between neighbouring samples, (n_samples - 1, n_joints)."""
        return time_derivative(self.t_s, self.qdd_rad_s2)

    @property
    def torque_rate_nm_s(self) -> np.ndarray:
        """d (tau_drv - fc sign(qd)) / dt between neighbouring samples, (n_samples - 1, n_joints)."""
        return time_derivative(self.t_s, self.tau_drv_nm - self.coulomb_nm)

    @property
    def torque_step_nm(self) -> np.ndarray:
        """The step of tau_drv - fc sign(qd) from one sample to the next: what the timing asks
        of the drive in one sample period."""
        return np.diff(self.tau_drv_nm - self.coulomb_nm, axis=0)


def time_derivative(t_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The controller's finite difference of `values` (n_samples, n) over sample times t_s."""
    return np.diff(values, axis=0) / np.diff(t_s)[:, None]


def check_rate(rate_hz) -> float:
    """rate_hz as a float if it is a finite positive number, else a ProblemError."""
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, numbers.Real) or not (math.isfinite(rate_hz)
                                                                                  and rate_hz > 0):
        raise ProblemError(f"the sample rate must be a positive number of Hz, got {rate_hz!r}")
    return float(rate_hz)


def sample_times(problem: Problem, retiming: Retiming, rate_hz: float) -> np.ndarray:
    """Uniform sample times at (at least) rate_hz over the horizon the evaluator judges."""
    path = problem.path
    horizon = max(problem.cycle_time_s, retiming.duration_s) if path.ends_at_rest else retiming.duration_s
    return np.linspace(0.0, horizon, int(math.ceil(horizon * rate_hz - 1e-9)) + 1)


def sample(problem: Problem, retiming: Retiming, rate_hz: float = DEFAULT_RATE_HZ) -> Trace:
    """`retiming` on `problem` sampled at rate_hz, with RNEA torques (module docstring)."""
    rate_hz = check_rate(rate_hz)
    robot, path = problem.robot, problem.path
    t = sample_times(problem, retiming, rate_hz)
    s, sd, sdd = retiming.sample(t)
    d1, d2 = path.dq_ds(s), path.d2q_ds2(s)
    q = path.q(s)
    qd = d1 * sd[:, None]
    qdd = d2 * sd[:, None] ** 2 + d1 * sdd[:, None]
    tau_out = robot.tau_out(q, qd, qdd)
    still = path.coulomb_sign(s) == 0.0          # friction of a joint at rest: no Coulomb term
    qd_moving = np.where(still, 0.0, qd)
    tau_drv = tau_out + robot.drive_losses_nm(qd_moving, qdd)
    return Trace(t, s, sd, sdd, q, qd, qdd, tau_out, tau_drv, robot.coulomb_friction_nm * np.sign(qd_moving))
