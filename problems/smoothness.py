"""Roughness: how hard a timing jerks the joints and the drives, against the original's.

Per joint, over a timing sampled as the controller runs it (problems/sampling.py, the
evaluator's own finite differences at rate_hz):
    peak jerk           max_k |qdd_{k+1} - qdd_k| / dt         [rad/s^3]
    peak torque rate    max_k |tau_{k+1} - tau_k| / dt         [N m/s]
    largest torque step max_k |tau_{k+1} - tau_k|              [N m]
on the drive torque, the one the torque limit applies to and the drive must deliver, without
its Coulomb term, tau = tau_drv - fc sign(qd): that one steps where a joint starts, stops or
reverses, at places the path fixes, whatever the timing (problems/sampling.py).
The original motion (s = t / T_original) sets the scale: "no rougher than the original" is a
jerk and a torque-rate limit of a factor times the original's peaks, joint by joint
(`limited_to_original`; the settings, `roughness_factors`), judged afterwards by the same
numbers at the same rate.
"""

from __future__ import annotations

import math
import re
import weakref
from dataclasses import dataclass

import numpy as np

from ..models.errors import ProblemError
from .boundaries import moving_ends
from .path import JERK_JITTER_SHARE
from .problem import Problem
from .sampling import DEFAULT_RATE_HZ, Trace, check_rate, sample


@dataclass(frozen=True)
class Roughness:
    """Per-joint peaks of one sampled timing, each (n_joints,)."""

    peak_jerk_rad_s3: np.ndarray
    peak_torque_rate_nm_s: np.ndarray
    max_torque_step_nm: np.ndarray

    @classmethod
    def of(cls, trace: Trace) -> Roughness:
        def peak(values):
            return np.abs(values).max(axis=0, initial=0.0)
        return cls(peak(trace.jerk_rad_s3), peak(trace.torque_rate_nm_s), peak(trace.torque_step_nm))


def ratios(peaks: np.ndarray, reference: np.ndarray) -> list[float | None]:
    """peaks / reference per joint; None where the reference (the original's peak) is 0, a
    joint it does not move or load, where no ratio exists."""
    return [float(p / r) if r > 0 else None for p, r in zip(peaks, reference, strict=True)]


#: original_roughness's memo: {problem: {rate_hz: Roughness}}, dropped with the problem.
_ORIGINALS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def original_roughness(problem: Problem, rate_hz: float = DEFAULT_RATE_HZ) -> Roughness:
    """The original timing's roughness on `problem` at rate_hz, over the horizon the evaluator
    judges (a motion that rests after T_original until the cycle time includes its stop).
    Memoised per problem and rate: every verdict on the problem compares against it."""
    rate_hz = check_rate(rate_hz)
    per_rate = _ORIGINALS.setdefault(problem, {})
    if rate_hz not in per_rate:
        per_rate[rate_hz] = Roughness.of(sample(problem, problem.original_retiming(), rate_hz))
    return per_rate[rate_hz]


def limited_to_original(problem: Problem, jerk_factor: float | None = None,
                        torque_rate_factor: float | None = None, rate_hz: float = DEFAULT_RATE_HZ) -> Problem:
    """The same problem whose robot's jerk limits are jerk_factor x the original's peak jerk and
    torque-rate limits torque_rate_factor x its peak torque rate, per joint, at rate_hz (None:
    that kind left as the robot has it). A limit the robot already has and that is tighter is
    kept: the result is never looser than the robot file. A joint the path does not move has
    no jerk whatever the timing and gets no jerk limit; a zero peak anywhere else cannot be
    scaled (it would hold the joint still) and is a ProblemError naming the joint."""
    original = original_roughness(problem, rate_hz)
    end_jerk, end_rate = moving_end_rates(problem)
    robot = problem.robot
    moves = np.abs(problem.path.dq_ds(np.linspace(0.0, 1.0, 2001))).max(axis=0) > 0.0
    limits = {}
    for kind, factor, peaks, current in (
            ("jerk_max_rad_s3", jerk_factor, np.maximum(original.peak_jerk_rad_s3, end_jerk), robot.jerk_max_rad_s3),
            ("torque_rate_max_nm_s", torque_rate_factor, np.maximum(original.peak_torque_rate_nm_s, end_rate),
             robot.torque_rate_max_nm_s)):
        if factor is None:
            continue
        check_factor(factor, kind)
        values = []
        for j, (peak, limit) in enumerate(zip(peaks, current, strict=True)):
            if peak > 0.0:
                value = min(float(limit), factor * float(peak))
            elif kind == "jerk_max_rad_s3" and not moves[j]:
                value = float(limit)
            else:
                raise ProblemError(f"{robot.joint_names[j]}: the original's peak {_WHAT[kind]} is 0 at "
                                   f"{rate_hz:g} Hz, so a multiple of it would hold the joint still; give "
                                   f"{kind} for that joint in the robot TOML instead")
            values.append(value if math.isfinite(value) else None)
        limits[kind] = values
    return problem.with_limits(**limits) if limits else problem


_WHAT = {"jerk_max_rad_s3": "jerk", "torque_rate_max_nm_s": "drive-torque rate"}


def moving_end_rates(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """The original's exact jerk [rad/s^3] and drive-torque rate [N m/s] per joint at the ends
    where it moves (the larger of the two; zeros where both rest): sd = 1 / T_original, sdd =
    sddd = 0 there, so the jerk is f^(3) sd^3 and the rate the projected dynamics' at those (the
    drive torque without Coulomb, as the roughness). At a moving end the motion goes on into
    the next segment, so its rate there is what the controller sees across the join, but the
    differences at rate_hz stop half a sample short of it; where the peak sits at such an end,
    the original broke a limit taken from the differences alone, and no timing could keep the
    end the boundary rule pins (seen: an xArm7 sine segment, by 0.18 %, every back-end failing).
    At a rest end the joint comes from rest, and the differences are what the controller sees."""
    n = problem.robot.n_joints
    s = np.array([0.0, 1.0])[np.array(moving_ends(problem))]
    if s.size == 0:
        return np.zeros(n), np.zeros(n)
    sd = 1.0 / problem.original_cycle_time_s
    jerk = np.abs(problem.path.d3q_ds3(s)) * sd ** 3
    terms = problem.dynamics.torque_rate_terms(s)   # the monomials at sdd = sddd = 0: sd^3, sd, sd^2
    rate = np.abs(terms[2] * sd ** 3 + terms[3] * sd + terms[5] * sd ** 2)
    return jerk.max(axis=0), rate.max(axis=0)


def jerk_jitter_note(problem: Problem) -> str:
    """'' or why the problem's jerk and torque-rate limits would follow its samples' noise: the
    joint whose jerk zigzags most between the samples (JointPath.jerk_jitter), where that is
    above JERK_JITTER_SHARE of its peak even so (no rounding fit: problems/path.py) and the
    robot has jerk or torque-rate limits (the rows that see the path's third derivative)."""
    robot, path = problem.robot, problem.path
    if not (robot.has_jerk_limits or robot.has_torque_rate_limits):
        return ""
    jitter = path.jerk_jitter()
    worst = int(np.argmax(jitter))
    if jitter[worst] <= JERK_JITTER_SHARE:
        return ""
    advice = ("the samples are rounded and no spline within their last decimal fits them (noise larger than "
              "the rounding?): write them with all their digits" if path.sample_units_rad is not None
              else "smooth the samples or give them from their source")
    return (f"{robot.joint_names[worst]}'s jerk zigzags between the motion's samples by {jitter[worst]:.1%} of its "
            f"peak (median over the samples): the jerk and torque-rate limits follow that noise and the time-grid "
            f"back-ends may stall on it; {advice} (docs/inputs.md)")


def rounding_fit_note(problem: Problem) -> str:
    """'' or, where the path is the rounding fit (problems/path.py), what that did, with the
    jerk steps it kept (at the original's times)."""
    path = problem.path
    if not path.rounding_fit:
        return ""
    unit = float(path.sample_units_rad.max())
    steps = ""
    if path.jerk_steps_s.size:
        times = ", ".join(f"{s * path.original_duration_s:.4f}" for s in path.jerk_steps_s)
        jumps = "jump" if path.jerk_steps_s.size == 1 else "jumps"
        steps = f"; it keeps the motion's {jumps} of the jerk at t = {times} s of the original"
    return (f"the motion's samples are rounded (to {unit:g} rad at the coarsest), which made the spline's jerk "
            f"zigzag from sample to sample; the path is the quintic spline with the fewest knots tried that "
            f"stays within that rounding of every sample{steps} (docs/inputs.md)")


def check_factor(factor, what: str) -> float:
    """factor as a float if it is a finite number > 0, else a ProblemError naming `what`."""
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not (math.isfinite(factor)
                                                                               and factor > 0):
        raise ProblemError(f"{what}: the factor of the original's peak must be a number > 0, got {factor!r}")
    return float(factor)


_FACTOR = re.compile(r"^\s*(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*x\s*$")


def parse_factor(text, option: str, allow_none: bool = False) -> float | None:
    """'original' -> 1.0, '2x' -> 2.0, '1.5x' -> 1.5 (a number > 0 then 'x'), and with
    allow_none 'none' -> None; anything else a ProblemError naming `option` and the accepted
    forms."""
    if isinstance(text, str) and text.strip() == "original":
        return 1.0
    if allow_none and isinstance(text, str) and text.strip() == "none":
        return None
    if isinstance(text, str) and _FACTOR.match(text):
        value = float(text.strip()[:-1])
        if value > 0 and math.isfinite(value):
            return value
    forms = "'original', 'none'" if allow_none else "'original'"
    raise ProblemError(f"{option}: give {forms} or a factor > 0 of the original's peak such as '2x' or "
                       f"'0.5x', got {text!r}")


def roughness_factors(jerk_limit: str | None, torque_rate_limit: str | None) -> tuple[float | None, float | None]:
    """The (jerk, torque-rate) factors of the settings `--jerk-limit` and `--torque-rate-limit`
    (parse_factor's forms; None: no such limit).

    "No rougher than the original" is one promise about both: a jerk limit alone does not bound
    the drive-torque rate (d tau/dt = M qddd + terms in qd and qdd, which a faster timing raises
    even at the original's peak jerk), so a jerk limit given as a multiple of the original's also
    caps the torque rate at that multiple unless torque_rate_limit says otherwise ('none': no
    torque-rate limit, or its own factor)."""
    jerk = None if jerk_limit is None else parse_factor(jerk_limit, "--jerk-limit")
    if torque_rate_limit is None:
        return jerk, jerk
    return jerk, parse_factor(torque_rate_limit, "--torque-rate-limit", allow_none=True)
