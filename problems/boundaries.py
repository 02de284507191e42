"""The boundary rule: how a re-timing meets the original motion at the two ends of the path.

A motion given to pathlife may be a whole program that starts and ends at rest, or a segment
cut out of a longer program whose neighbours stay as they are. A re-timed segment has to join
them: the joints may not jump in speed or acceleration where it hands over. So, at each end
of the path (s = 0 and s = 1), separately:
  - where the original rests (JointPath.starts_at_rest / ends_at_rest: f' = f'' = 0 there),
    the joints are at rest whatever the path speed, and the re-timing is free there
    (rest-to-rest: any sd and sdd at that end);
  - where the original moves, the re-timing keeps the original's path speed and acceleration
    there, sd = 1 / T_original and sdd = 0 (the original timing is s = t / T_original), so the
    joint speed qd = f' sd and acceleration qdd = f'' sd^2 + f' sdd at that end are the
    original's. The original is smooth at its ends (f is C4, s = t / T is linear), so both are
    kept, whatever the cycle time asked.
Every back-end imposes these values (s grid: b and a at the end nodes; DP: its end levels;
time grid: the end knots' V and A; IPOPT: its bounds), and the evaluator judges them: a joint
whose speed or acceleration at an end differs from the original's by more than
BOUNDARY_TOLERANCE of its scale is a violation that names the joint, the end and both values.

The cycle. A motion that ends at rest rests at s = 1 until the cycle time. One whose end
moves cannot rest there: it is judged over its own duration, which must be at most the cycle
time, and its lives count its damage once per cycle time (the program around it spends the
time it saves elsewhere, e.g. at a rest of its own). The time-grid back-ends fill the cycle
time exactly; the s-grid back-ends may end earlier, and the verdict shows the motion time.
"""

from __future__ import annotations

import numpy as np

from .problem import Problem

#: A joint's speed (acceleration) at an end joins the original's when it differs from it by at
#: most this share of the joint's speed limit (of its acceleration limit or, without one, of the
#: original's peak |qdd| over all joints: a joint's own peak is 0 for a joint that does not move).
BOUNDARY_TOLERANCE = 1e-3
#: Points at which the original's peak joint acceleration is taken.
_PEAK_PROBES = 2001
END_NAMES = ("start", "end")


def moving_ends(problem: Problem) -> tuple[bool, bool]:
    """(start moves, end moves): where the original does not rest."""
    path = problem.path
    return not path.starts_at_rest, not path.ends_at_rest


def boundary_note(problem: Problem) -> str:
    """' while keeping ... at the moving start/end' for a failure message ('' without moving ends):
    a segment may be infeasible only because its ends must join the original."""
    ends = [name for name, moves in zip(END_NAMES, moving_ends(problem), strict=False) if moves]
    if not ends:
        return ""
    return (f" while keeping the original's path speed at the moving {' and '.join(ends)} (the boundary rule; "
            f"a motion that ends at rest has no such constraint)")


def pinned_path_speed(problem: Problem) -> float:
    """The path speed sd [1/s] the re-timing keeps at a moving end (sdd = 0 there): the original's."""
    return 1.0 / problem.original_cycle_time_s


def original_end_motion(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """The original's joint speed [rad/s] and acceleration [rad/s^2] at s = 0 and s = 1, each (2, n)."""
    path, T0 = problem.path, problem.original_cycle_time_s
    ends = np.array([0.0, 1.0])
    return path.dq_ds(ends) / T0, path.d2q_ds2(ends) / T0 ** 2


def boundary_violations(problem: Problem, qd_rad_s: np.ndarray, qdd_rad_s2: np.ndarray) -> list[str]:
    """The joints whose speed or acceleration at an end, qd_rad_s / qdd_rad_s2 (2, n) at (start,
    end), differ from the original's there by more than BOUNDARY_TOLERANCE of their scale."""
    from .evaluate import joint_label  # evaluate imports this module
    robot = problem.robot
    qd_o, qdd_o = original_end_motion(problem)
    peak_qdd = np.abs(problem.path.d2q_ds2(np.linspace(0.0, 1.0, _PEAK_PROBES))).max() \
        / problem.original_cycle_time_s ** 2
    accel_scale = np.where(np.isfinite(robot.accel_max_rad_s2), robot.accel_max_rad_s2, peak_qdd)
    found = []
    for kind, got, want, scale, unit in (("speed", qd_rad_s, qd_o, robot.speed_max_rad_s, "rad/s"),
                                         ("acceleration", qdd_rad_s2, qdd_o, accel_scale, "rad/s^2")):
        jump = np.abs(got - want)
        for end, j in np.argwhere(jump > BOUNDARY_TOLERANCE * scale):
            found.append(f"{joint_label(j)} {kind} at the {END_NAMES[end]} {got[end, j]:.4g} {unit} against the "
                         f"original's {want[end, j]:.4g} there (the boundary rule: the re-timing must join "
                         f"the original's motion at its ends)")
    return found
