"""The minimum feasible cycle time T_min under the same limits, computed with toppra (TOPP-RA).

toppra solves  min time  s.t.  a(s) u + b(s) x + c(s) = v,  F v <= g,  x in [x_lo, x_hi]
with x = sd^2 and u = sdd on a grid of s. The constraint handed to it is built from our
projected dynamics (problems/problem.py) rather than from toppra's JointTorqueConstraint,
because the drive torque has a viscous term fv f'(s) sd that is linear in sd, not in sd^2:
    v_up = m_drv u + c_drv x + g + fc sigma_hi + fv f' (x / (2 k) + k / 2)   <=  tau_max
    v_lo = m_drv u + c_drv x + g + fc sigma_lo + fv f' (x / (2 k) + k / 2)   >= -tau_max
where x / (2 k) + k / 2 is the tangent of sqrt(x) at x = k^2, exact when sd = k. k(s) starts
at the original speed and is set to toppra's own sd(s) until T_min settles (a fixed point:
the limits then hold exactly at the solution's grid points). Coulomb friction uses the exact
sign of f' (both signs where it changes between neighbouring grid points); speed limits and
the path-speed cap bound x. toppra's "interpolation" discretisation checks each interval's
constraint at both of its ends, as the s grid does.
"""

from __future__ import annotations

import dataclasses
import time
import weakref
from dataclasses import dataclass

import numpy as np
import toppra
from toppra.constraint import DiscretizationType, LinearConstraint
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate
from toppra.interpolator import AbstractGeometricPath

from ..problems.boundaries import pinned_path_speed
from ..problems.problem import Problem
from ..problems.retiming import Retiming
from ..problems.s_grid import SGrid

DEFAULT_GRID = 2001  # toppra's grid points: doubling them barely moves T_min (docs/solvers.md)


class _PathForToppra(AbstractGeometricPath):
    """A JointPath seen through toppra's geometric-path interface."""

    def __init__(self, problem: Problem):
        self._path = problem.path

    def __call__(self, path_positions, order: int = 0):
        return (self._path.q, self._path.dq_ds, self._path.d2q_ds2)[order](path_positions)

    @property
    def dof(self) -> int:
        return self._path.n_joints

    @property
    def path_interval(self):
        return np.array([0.0, 1.0])


class _DriveLimits(LinearConstraint):
    """Drive-torque, speed, path-speed-cap and joint-acceleration limits of `problem`, with the
    viscous term's tangent at path speeds k (one per grid point)."""

    def __init__(self, problem: Problem, speed_guess: np.ndarray):
        super().__init__()
        self.problem, self.speed_guess = problem, speed_guess
        self.set_discretization_type(DiscretizationType.Interpolation)
        self.identical = True

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        problem, robot = self.problem, self.problem.robot
        coeff = problem.dynamics.at(gridpoints)
        n = robot.n_joints
        sign = problem.path.coulomb_sign(gridpoints)
        padded = np.vstack([sign[:1], sign, sign[-1:]])
        neighbours = np.stack([padded[:-2], padded[1:-1], padded[2:]])
        fc = robot.coulomb_friction_nm
        k = np.maximum(self.speed_guess, 1e-9)[:, None]
        viscous_b = coeff.viscous_nm_s / (2.0 * k)
        viscous_c = coeff.viscous_nm_s * k / 2.0
        # joint accelerations qdd = f' u + f'' x, scaled to a unit limit (with the limit itself in
        # g, toppra's LP called x = 0 infeasible near a rest end for some limit values)
        acc = np.flatnonzero(np.isfinite(robot.accel_max_rad_s2))
        n_acc = acc.size
        acc_a, acc_b = (d[:, acc] / robot.accel_max_rad_s2[acc]
                        for d in (coeff.dq_ds, problem.path.d2q_ds2(gridpoints)))
        a = np.hstack([coeff.m_drv, coeff.m_drv, acc_a])
        b = np.hstack([coeff.c_drv + viscous_b, coeff.c_drv + viscous_b, acc_b])
        c = np.hstack([coeff.g + fc * neighbours.max(axis=0) + viscous_c,
                       coeff.g + fc * neighbours.min(axis=0) + viscous_c, np.zeros((len(gridpoints), n_acc))])
        F = np.zeros((2 * n + 2 * n_acc, 2 * n + n_acc))
        F[:n, :n], F[n:2 * n, n:2 * n] = np.eye(n), -np.eye(n)
        F[2 * n:2 * n + n_acc, 2 * n:], F[2 * n + n_acc:, 2 * n:] = np.eye(n_acc), -np.eye(n_acc)
        g = np.concatenate([robot.torque_max_nm, robot.torque_max_nm, np.ones(2 * n_acc)])
        x_max = problem.path_speed_max_sq(coeff.dq_ds)
        xbound = np.stack([np.zeros_like(x_max), x_max], axis=1)
        a, b, c, F, g, _, _ = canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)
        return a, b, c, F, g, None, xbound  # toppra reads (..., ubound, xbound)


@dataclass(frozen=True)
class TimeOptimal:
    """The time-optimal timing: T_min, its retiming, and how it was found."""

    cycle_time_s: float
    retiming: Retiming
    n_grid: int
    iterations: int
    solve_s: float


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # projected dynamics -> {key: result}


def time_optimal(problem: Problem, n_grid: int = DEFAULT_GRID, max_iter: int = 20,
                 tol: float = 1e-7) -> TimeOptimal | None:
    """The time-optimal timing of `problem` under its limits and its path-speed cap, which
    its cycle time sets (Problem.path_speed_max); None if no timing meets the limits. Cached
    per robot, path, cap and acceleration limits (problems made by Problem.replace share it)."""
    per_path = _CACHE.setdefault(problem.dynamics, {})
    key = (problem.path_speed_max, tuple(problem.robot.accel_max_rad_s2), n_grid, max_iter, tol)
    if key not in per_path:
        per_path[key] = _solve_time_optimal(problem, n_grid, max_iter, tol)
    return per_path[key]


#: minimum_cycle_time stops once a round shortens T_min by less than this share ...
CAP_ROUND_TOL = 1e-4
#: ... or after this many rounds (each multiplies the distance to the fixed point by at most
#: 1 / kappa, the default kappa = 3 a third).
CAP_ROUNDS_MAX = 20


def minimum_cycle_time(problem: Problem, n_grid: int = DEFAULT_GRID, max_iter: int = 20,
                       tol: float = 1e-7) -> TimeOptimal | None:
    """T_min: the shortest cycle time a timing of this path can have under the limits (the
    cycle time of `problem` plays no part). The path-speed cap is kappa / T for a cycle T
    shorter than the original's, so T_min is the fixed point T = time_optimal at the cap
    kappa / T: from T_original, each round solves time_optimal at the last round's T. The
    part of the time the cap sets is at most the capped length over kappa / T, so each round
    multiplies the distance to the fixed point by at most 1 / kappa, and a cycle below the
    fixed point has no timing (docs/design.md). Every round's answer is a timing that meets
    the limits, so where the rounds stop early (kappa near 1, where they barely converge) the
    result is an upper bound of T_min. Its iterations and solve_s are those of all rounds.
    None if no timing meets the limits."""
    cycle = problem.original_cycle_time_s
    fastest, iterations, seconds = None, 0, 0.0
    for _ in range(CAP_ROUNDS_MAX):
        result = time_optimal(problem.replace(cycle_time_s=cycle), n_grid, max_iter, tol)
        if result is None:
            break
        iterations, seconds = iterations + result.iterations, seconds + result.solve_s
        shorter = fastest is None or result.cycle_time_s < fastest.cycle_time_s * (1.0 - CAP_ROUND_TOL)
        if fastest is None or result.cycle_time_s < fastest.cycle_time_s:
            fastest = result
        if not shorter:
            break
        cycle = min(cycle, result.cycle_time_s)
    return None if fastest is None else dataclasses.replace(fastest, iterations=iterations, solve_s=seconds)


def _solve_time_optimal(problem: Problem, n_grid: int, max_iter: int, tol: float) -> TimeOptimal | None:
    start = time.perf_counter()
    grid = SGrid(problem, n_grid)
    path = _PathForToppra(problem)
    speed = np.full(n_grid, 1.0 / problem.original_cycle_time_s)
    # a rest end has f' = 0: the joints are at rest whatever sd is there, so its path speed is
    # free within the cap (as on the s grid); a moving end keeps the original's (problems/boundaries.py;
    # its sdd = 0 is not imposed here, so T_min is a lower bound there)
    speed_at = [problem.path_speed_max if rest else pinned_path_speed(problem)
                for rest in (problem.path.starts_at_rest, problem.path.ends_at_rest)]
    previous = np.inf
    for iteration in range(1, max_iter + 1):  # noqa: B007 (the count is reported after the loop)
        algorithm = toppra.algorithm.TOPPRA([_DriveLimits(problem, speed)], path, gridpoints=grid.s,
                                            parametrizer="ParametrizeConstAccel")
        algorithm.compute_parameterization(*speed_at)
        sd_vec = algorithm.problem_data.sd_vec
        if sd_vec is None or not np.all(np.isfinite(sd_vec)):
            return None
        b = np.maximum(sd_vec, 0.0) ** 2
        duration = float(np.sum(grid.interval_times(b)))
        speed = np.sqrt(b)
        if abs(previous - duration) <= tol * duration:
            break
        previous = duration
    return TimeOptimal(duration, grid.retiming(b), n_grid, iteration, time.perf_counter() - start)
