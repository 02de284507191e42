"""The common evaluator: the only judge of a trajectory (docs/design.md, the evaluator).

It samples s(t) at the controller rate over the whole cycle [0, T] and runs pinocchio RNEA
directly, not the projected-dynamics splines (problems/sampling.py):
    q = f(s), qd = f'(s) sd, qdd = f''(s) sd^2 + f'(s) sdd,
    tau_out = rnea(q, qd, qdd), tau_drv = tau_out + Ir qdd + fc sign(qd) + fv qd.
The joint speed and acceleration at both ends must be the original's (the boundary rule).
Lives come from models/reducer.py on tau_out; limit ratios are |tau_drv| / torque_max and
|qd| / speed_max, and for joints that have them |qdd| / accel_max, |jerk| / jerk_max and
|d tau_drv/dt| / torque_rate_max, the rates as the controller sees them: the difference
between neighbouring samples times the rate (an s-grid timing, whose sdd jumps at its nodes,
shows those jumps here).
Roughness is reported whatever the limits (problems/smoothness.py): per joint the peak jerk,
the peak drive-torque rate and the largest torque step between neighbouring samples, and each
over the original timing's at the same rate (None where the original's is 0).
A solver's own objective value is never used here.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..models.reducer import life_h
from .boundaries import boundary_violations
from .problem import Problem
from .retiming import Retiming
from .sampling import DEFAULT_RATE_HZ, Trace, sample
from .smoothness import Roughness, original_roughness, ratios

#: A trajectory passes when every limit ratio is at most 1 + LIMIT_TOLERANCE.
LIMIT_TOLERANCE = 1e-3
#: s may decrease by at most this much per sample, and must start at 0 and end at 1 within it.
S_TOLERANCE = 1e-6


def joint_label(index: int) -> str:
    return f"J{index + 1}"


@dataclass(frozen=True)
class Evaluation:
    """What the evaluator measured. Lives in kilo-hours, ratios as fractions of the limits."""

    cycle_time_s: float
    motion_time_s: float
    life_kh: dict[str, float]
    worst_life_kh: float
    worst_joint: str
    sum_life_kh: float
    max_torque_ratio: list[float]
    max_speed_ratio: list[float]
    max_accel_ratio: list[float | None]   # None: the joint has no acceleration limit
    max_jerk_ratio: list[float | None]    # None: the joint has no jerk limit
    max_torque_rate_ratio: list[float | None]   # None: the joint has no torque-rate limit
    peak_jerk_rad_s3: list[float]
    peak_torque_rate_nm_s: list[float]          # of tau_drv - fc sign(qd) (problems/smoothness.py)
    max_torque_step_nm: list[float]
    jerk_vs_original: list[float | None]        # over the original's peak; None where that is 0
    torque_rate_vs_original: list[float | None]
    torque_step_vs_original: list[float | None]
    s_start: float
    s_end: float
    min_sd: float
    end_speed_ratio: float
    rate_hz: float
    violations: list[str]
    trace: Trace = field(repr=False, compare=False)

    @property
    def feasible(self) -> bool:
        return not self.violations

    def to_dict(self) -> dict:
        """JSON-ready: the keys of `pathlife evaluate --json` (inf lives become None)."""
        out = {k: v for k, v in asdict(self).items() if k != "trace"}
        out["feasible"] = self.feasible
        return _finite_or_none(out)


def _finite_or_none(value):
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _where_limited(ratio: np.ndarray, limit: np.ndarray) -> list[float | None]:
    return [float(r) if np.isfinite(lim) else None for r, lim in zip(ratio, limit, strict=False)]


def evaluate(problem: Problem, retiming: Retiming, rate_hz: float = DEFAULT_RATE_HZ) -> Evaluation:
    """Judge `retiming` on `problem` by dense resampling at rate_hz and direct RNEA."""
    trace = sample(problem, retiming, rate_hz)
    robot, t, s, sd = problem.robot, trace.t_s, trace.s, trace.sd
    qd, qdd, tau_out, tau_drv = trace.qd_rad_s, trace.qdd_rad_s2, trace.tau_out_nm, trace.tau_drv_nm

    life_kh = {}
    for j in problem.life_joints:
        damage = robot.reducers[j].damage(t, qd[:, j], tau_out[:, j])
        life_kh[joint_label(j)] = life_h(problem.cycle_time_s, damage) / 1000.0
    worst_joint = min(life_kh, key=life_kh.get)
    torque_ratio = np.abs(tau_drv).max(axis=0) / robot.torque_max_nm
    speed_ratio = np.abs(qd).max(axis=0) / robot.speed_max_rad_s
    accel_ratio = np.abs(qdd).max(axis=0) / robot.accel_max_rad_s2
    rough, original = Roughness.of(trace), original_roughness(problem, rate_hz)
    jerk_ratio = rough.peak_jerk_rad_s3 / robot.jerk_max_rad_s3
    torque_rate_ratio = rough.peak_torque_rate_nm_s / robot.torque_rate_max_nm_s
    end_speed_ratio = float(np.max(np.abs(qd[[0, -1]]) / robot.speed_max_rad_s))
    min_sd = float(sd.min())

    violations = []
    for kind, ratio in (("torque", torque_ratio), ("speed", speed_ratio), ("acceleration", accel_ratio),
                        ("jerk", jerk_ratio), ("torque rate", torque_rate_ratio)):
        for j in np.flatnonzero(ratio > 1.0 + LIMIT_TOLERANCE):
            violations.append(f"{joint_label(j)} {kind} at {ratio[j]:.4f} of its limit")
    if retiming.duration_s > problem.cycle_time_s * (1 + 1e-9):
        violations.append(f"motion takes {retiming.duration_s:.4f} s, longer than the cycle time "
                          f"{problem.cycle_time_s:.4f} s")
    if np.any(np.diff(s) < -S_TOLERANCE) or min_sd < -S_TOLERANCE:
        violations.append(f"s is not monotone (min sd = {min_sd:.3g} 1/s): the path would be reversed")
    if abs(s[0]) > S_TOLERANCE or abs(s[-1] - 1.0) > S_TOLERANCE:
        violations.append(f"s runs from {s[0]:.6f} to {s[-1]:.6f} instead of 0 to 1")
    violations += boundary_violations(problem, qd[[0, -1]], qdd[[0, -1]])

    return Evaluation(
        cycle_time_s=problem.cycle_time_s, motion_time_s=retiming.duration_s, life_kh=life_kh,
        worst_life_kh=life_kh[worst_joint], worst_joint=worst_joint, sum_life_kh=float(sum(life_kh.values())),
        max_torque_ratio=torque_ratio.tolist(), max_speed_ratio=speed_ratio.tolist(),
        max_accel_ratio=_where_limited(accel_ratio, robot.accel_max_rad_s2),
        max_jerk_ratio=_where_limited(jerk_ratio, robot.jerk_max_rad_s3),
        max_torque_rate_ratio=_where_limited(torque_rate_ratio, robot.torque_rate_max_nm_s),
        peak_jerk_rad_s3=rough.peak_jerk_rad_s3.tolist(), peak_torque_rate_nm_s=rough.peak_torque_rate_nm_s.tolist(),
        max_torque_step_nm=rough.max_torque_step_nm.tolist(),
        jerk_vs_original=ratios(rough.peak_jerk_rad_s3, original.peak_jerk_rad_s3),
        torque_rate_vs_original=ratios(rough.peak_torque_rate_nm_s, original.peak_torque_rate_nm_s),
        torque_step_vs_original=ratios(rough.max_torque_step_nm, original.max_torque_step_nm),
        s_start=float(s[0]), s_end=float(s[-1]), min_sd=min_sd, end_speed_ratio=end_speed_ratio,
        rate_hz=float(rate_hz), violations=violations,
        trace=trace)
