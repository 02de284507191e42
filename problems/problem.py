"""Problem: one robot, one fixed path, one cycle time, one objective; and the path-projected
dynamics that every back-end uses (the evaluator does not: it runs RNEA itself).

Projected dynamics (docs/design.md, notation), for s in [0, 1], sd = ds/dt >= 0, sdd = d2s/dt2:
    tau_out(s, sd, sdd) = m(s) sdd + c(s) sd^2 + g(s)
    tau_drv(s, sd, sdd) = m_drv(s) sdd + c_drv(s) sd^2 + g(s) + fc sign(f'(s)) + fv f'(s) sd
with m = M f', c = M f'' + C(q, f') f', g = gravity, from pinocchio RNEA
(m = rnea(q, 0, f') - g, c = rnea(q, f', f'') - g), m_drv = m + Ir f', c_drv = c + Ir f''
(Ir = reflected rotor inertia). m, c, g are computed on a fine uniform s grid and
interpolated by cubic splines; sign(f'(s)) (JointPath.coulomb_sign: 0 where the path does not
move the joint) and f'(s) are taken from the path exactly.

The drive-torque rate without its Coulomb term (what problems/sampling.py measures), with
v = sddd, is linear in six coefficients of s (ProjectedDynamics.torque_rate_terms) times the
monomials TORQUE_RATE_MONOMIALS of (sd, sdd, v):
    d tau_drv/dt = m_drv v + sd (P_a sdd + P_b sd^2 + P_0) + Q_a sdd + Q_b sd^2,
    P_a = m_drv' + 2 c_drv,  P_b = c_drv',  P_0 = g',  Q_a = fv f',  Q_b = fv f''
(m_drv' = m' + Ir f'', c_drv' = c' + Ir f'''; Q: the viscous term's d(fv qd)/dt = fv qdd).
The s grid (a' = d sdd/ds, so sd a' = v) and the time grid both build their rate rows on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from ..models.errors import ProblemError
from ..models.robot import RobotModel
from .path import JointPath
from .retiming import Retiming

OBJECTIVES = ("worst", "sum")
DEFAULT_DYNAMICS_NODES = 16001  # spline error <= 2.5e-7 of the torque limit on m16ib-xz
DEFAULT_PATH_SPEED_CAP = 3.0


def torque_rate_monomials(sd, sdd, v) -> tuple:
    """The monomials of (sd, sdd, v) that torque_rate_terms' six coefficients multiply, in
    their order: (v, sd sdd, sd^3, sd, sdd, sd^2). Plain arithmetic, so NumPy arrays and
    CasADi symbols alike."""
    return (v, sd * sdd, sd ** 3, sd, sdd, sd ** 2)


@dataclass(frozen=True)
class PathCoefficients:
    """Projected-dynamics coefficients at given s, each (len(s), n_joints)."""

    m_out: np.ndarray
    c_out: np.ndarray
    g: np.ndarray
    m_drv: np.ndarray
    c_drv: np.ndarray
    dq_ds: np.ndarray
    coulomb_nm: np.ndarray    # fc * sign(f'(s)): the Coulomb term for sd > 0
    viscous_nm_s: np.ndarray  # fv * f'(s): times sd gives the viscous term

    def tau_out(self, sd, sdd) -> np.ndarray:
        sd, sdd = np.asarray(sd)[..., None], np.asarray(sdd)[..., None]
        return self.m_out * sdd + self.c_out * sd ** 2 + self.g

    def tau_drv(self, sd, sdd) -> np.ndarray:
        sd, sdd = np.asarray(sd)[..., None], np.asarray(sdd)[..., None]
        moving = sd > 0
        return (self.m_drv * sdd + self.c_drv * sd ** 2 + self.g
                + np.where(moving, self.coulomb_nm, 0.0) + self.viscous_nm_s * sd)


class ProjectedDynamics:
    """m(s), c(s), g(s) splined from RNEA on n_nodes uniform s nodes. Where the path's jerk
    jumps (JointPath.jerk_steps_s) c has a kink (it carries f''), and a spline across it rings
    in its slopes, which the torque-rate rows carry: there the nodes include each step and each
    stretch between steps has its own spline, so the slopes jump at the step as the path's do."""

    def __init__(self, robot: RobotModel, path: JointPath, n_nodes: int = DEFAULT_DYNAMICS_NODES):
        if n_nodes < 4:
            raise ProblemError(f"projected dynamics need at least 4 nodes, got {n_nodes}")
        self.robot, self.path = robot, path
        self.s_nodes = np.union1d(np.linspace(0.0, 1.0, n_nodes), path.jerk_steps_s)
        q, d1, d2 = path.q(self.s_nodes), path.dq_ds(self.s_nodes), path.d2q_ds2(self.s_nodes)
        zero = np.zeros_like(q)
        g = robot.rnea(q, zero, zero)
        m = robot.rnea(q, zero, d1) - g
        c = robot.rnea(q, d1, d2) - g
        self._spline = _stretch_splines(self.s_nodes, np.stack([m, c, g], axis=1), path.jerk_steps_s)
        self._spline_ds = tuple(self._spline.derivative(k) for k in (1, 2, 3))

    def slopes_at(self, s, order: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d^k m/ds^k, d^k c/ds^k, d^k g/ds^k) for k = order (0 to 3; 0 the values) of the
        reducer-side coefficients, each (len(s), n): the splines' derivatives (the third is
        piecewise constant, jumping at the nodes)."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, 1.0)
        dm, dc, dg = np.moveaxis((self._spline, *self._spline_ds)[order](s), 1, 0)
        return dm, dc, dg

    def torque_rate_terms(self, s, order: int = 0) -> np.ndarray:
        """The k-th s-derivative, k = order (0 to 2), of the drive-torque rate's coefficients
        (m_drv, P_a, P_b, P_0, Q_a, Q_b) of the module docstring, stacked (6, len(s), n):
        with m_drv^(k) = m^(k) + Ir f^(k+1) and c_drv^(k) = c^(k) + Ir f^(k+2),
            P_a^(k) = m_drv^(k+1) + 2 c_drv^(k),  P_b^(k) = c_drv^(k+1),  P_0^(k) = g^(k+1),
            Q_a^(k) = fv f^(k+1),  Q_b^(k) = fv f^(k+2).
        d tau_drv/dt = sum_i terms[i] * torque_rate_monomials(sd, sdd, v)[i]."""
        m, c, g = self.slopes_at(s, order)
        dm, dc, dg = self.slopes_at(s, order + 1)
        path = self.path
        f = (path.dq_ds, path.d2q_ds2, path.d3q_ds3, path.d4q_ds4, path.d5q_ds5)[order:order + 3]
        f1, f2, f3 = (derivative(s) for derivative in f)     # f^(k+1), f^(k+2), f^(k+3)
        ir, fv = self.robot.reflected_inertia_kgm2, self.robot.viscous_friction_nm_s_per_rad
        return np.stack([m + ir * f1, (dm + ir * f2) + 2.0 * (c + ir * f2), dc + ir * f3, dg, fv * f1, fv * f2])

    def at(self, s) -> PathCoefficients:
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, 1.0)
        m, c, g = np.moveaxis(self._spline(s), 1, 0)
        d1, d2 = self.path.dq_ds(s), self.path.d2q_ds2(s)
        r = self.robot
        return PathCoefficients(
            m_out=m, c_out=c, g=g,
            m_drv=m + r.reflected_inertia_kgm2 * d1, c_drv=c + r.reflected_inertia_kgm2 * d2,
            dq_ds=d1, coulomb_nm=r.coulomb_friction_nm * self.path.coulomb_sign(s),
            viscous_nm_s=r.viscous_friction_nm_s_per_rad * d1)


def _stretch_splines(nodes: np.ndarray, values: np.ndarray, breaks: np.ndarray) -> PPoly:
    """One cubic spline (scipy's not-a-knot) through `values` at `nodes` on each stretch between
    the `breaks` (which are nodes), joined as one piecewise polynomial: continuous at a break,
    its slopes free to jump there."""
    ends = np.searchsorted(nodes, breaks)
    pieces = [CubicSpline(nodes[a:b + 1], values[a:b + 1], axis=0)
              for a, b in zip(np.r_[0, ends], np.r_[ends, nodes.size - 1], strict=True)]
    return PPoly(np.concatenate([piece.c for piece in pieces], axis=1),
                 np.concatenate([piece.x[:-1] for piece in pieces] + [nodes[-1:]]))


class Problem:
    """Life-optimal re-timing of `path` for `robot` within `cycle_time_s`.

    objective: "worst" maximises min_i L_i (the paper's eq. 11), "sum" maximises sum_i L_i.
    life_joints: indices of the joints whose reducer life counts (default: all with reducer
    data). path_speed_cap: kappa, every back-end keeps sd <= kappa / min(T_original, T).
    """

    def __init__(self, robot: RobotModel, path: JointPath, cycle_time_s: float | None = None, *,
                 objective: str = "worst", life_joints: tuple[int, ...] | None = None,
                 path_speed_cap: float = DEFAULT_PATH_SPEED_CAP, name: str = "",
                 dynamics_nodes: int = DEFAULT_DYNAMICS_NODES, dynamics: ProjectedDynamics | None = None):
        if path.n_joints != robot.n_joints:
            raise ProblemError(f"the motion has {path.n_joints} joints but the robot "
                               f"'{robot.name}' has {robot.n_joints}")
        cycle_time_s = path.original_duration_s if cycle_time_s is None else cycle_time_s
        if not (isinstance(cycle_time_s, (int, float)) and math.isfinite(cycle_time_s) and cycle_time_s > 0):
            raise ProblemError(f"cycle time must be a positive number of seconds, got {cycle_time_s!r}")
        if objective not in OBJECTIVES:
            raise ProblemError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
        if not robot.life_joints:
            raise ProblemError(f"robot '{robot.name}' has no reducer data, so there is no life to optimise: give "
                               f"at least one [[joint]] a [joint.reducer] table (life_lambda, life_exponent; "
                               f"models/README.md)")
        life_joints = robot.life_joints if life_joints is None else tuple(life_joints)
        missing = [i for i in life_joints if not 0 <= i < robot.n_joints or robot.reducers[i] is None]
        if missing or not life_joints:
            what = f"joints {missing} have no reducer data" if missing else "none given"
            names = ", ".join(robot.joint_names[i] for i in robot.life_joints)
            raise ProblemError(f"life joints {list(life_joints)}: {what}; the joints with reducer data are "
                               f"{list(robot.life_joints)} ({names})")
        if not (math.isfinite(path_speed_cap) and path_speed_cap >= 1.0):
            raise ProblemError(f"path_speed_cap (kappa) must be >= 1 (1 = original speed), got {path_speed_cap!r}")
        self._check_joint_limits(robot, path)
        travel = np.abs(path.dq_ds(np.linspace(0.0, 1.0, 2001))).max(axis=0)
        if not np.any(travel[list(life_joints)] > 0.0):
            raise ProblemError(f"none of the life joints {[robot.joint_names[i] for i in life_joints]} moves on this "
                               f"path: their lives are infinite whatever the timing; nothing to optimise")
        self.robot, self.path = robot, path
        self.cycle_time_s = float(cycle_time_s)
        self.objective = objective
        self.life_joints = life_joints
        self.path_speed_cap = float(path_speed_cap)
        self.name = name
        self._dynamics_nodes = dynamics_nodes
        if dynamics is not None:
            self.__dict__["dynamics"] = dynamics

    @staticmethod
    def _check_joint_limits(robot: RobotModel, path: JointPath) -> None:
        q = path.q(np.linspace(0.0, 1.0, 2001))
        low, high = q < robot.q_lower - 1e-9, q > robot.q_upper + 1e-9
        bad = np.flatnonzero(np.any(low | high, axis=0))
        if bad.size:
            j = int(bad[0])
            raise ProblemError(f"the path leaves the joint limits of {robot.joint_names[j]} "
                               f"([{robot.q_lower[j]:.4f}, {robot.q_upper[j]:.4f}] rad; path spans "
                               f"[{q[:, j].min():.4f}, {q[:, j].max():.4f}] rad)")

    @cached_property
    def dynamics(self) -> ProjectedDynamics:
        return ProjectedDynamics(self.robot, self.path, self._dynamics_nodes)

    @property
    def original_cycle_time_s(self) -> float:
        return self.path.original_duration_s

    @property
    def path_speed_max(self) -> float:
        """The cap on sd [1/s]: kappa / min(T_original, T), the cap scaled to the cycle asked
        for where it is shorter. It only keeps sd finite where nothing physical bounds it (a
        rest end); taken from T_original alone, it also bounded every faster cycle: a slow
        original could never be re-timed below T_original / kappa, whatever the robot can do."""
        return self.path_speed_cap / min(self.original_cycle_time_s, self.cycle_time_s)

    def path_speed_max_sq(self, dq_ds: np.ndarray) -> np.ndarray:
        """The largest sd^2 [1/s^2] at points with path slopes dq_ds (rows, n): min over the
        joints of (qd_max / |f'|)^2, at most path_speed_max^2. A joint with f' = 0 sets no
        bound (inf), hence the silenced division."""
        with np.errstate(divide="ignore", over="ignore"):
            speed_bound = np.min((self.robot.speed_max_rad_s / np.abs(dq_ds)) ** 2, axis=1)
        return np.minimum(speed_bound, self.path_speed_max ** 2)

    @property
    def life_exponents(self) -> np.ndarray:
        """The Basquin exponents c of the life joints' reducers (life L = lambda / D, damage
        D = integral |f'| sd |tau_out|^c dt), in life_joints order."""
        return np.array([self.robot.reducers[j].life_exponent for j in self.life_joints])

    @property
    def life_lambdas(self) -> np.ndarray:
        """The life constants lambda of the life joints' reducers, in life_joints order."""
        return np.array([self.robot.reducers[j].life_lambda for j in self.life_joints])

    def original_retiming(self) -> Retiming:
        """s(t) = t / T_original: the motion as it was planned."""
        return Retiming.uniform(self.original_cycle_time_s)

    def replace(self, **changes) -> Problem:
        """A copy with some of cycle_time_s, objective, life_joints, path_speed_cap, name changed;
        the projected dynamics (which depend on robot and path only) are shared."""
        args = dict(cycle_time_s=self.cycle_time_s, objective=self.objective, life_joints=self.life_joints,
                    path_speed_cap=self.path_speed_cap, name=self.name)
        unknown = set(changes) - set(args)
        if unknown:
            raise ProblemError(f"Problem.replace: cannot change {sorted(unknown)}; allowed: {sorted(args)}")
        args.update(changes)
        return Problem(self.robot, self.path, dynamics_nodes=self._dynamics_nodes,
                       dynamics=self.dynamics, **args)

    def with_limits(self, **limits) -> Problem:
        """A copy whose robot has these limits changed (RobotModel.with_limits keywords); the
        inertials and drives stay, so the projected dynamics are shared."""
        return Problem(self.robot.with_limits(**limits), self.path, self.cycle_time_s, objective=self.objective,
                       life_joints=self.life_joints, path_speed_cap=self.path_speed_cap, name=self.name,
                       dynamics_nodes=self._dynamics_nodes, dynamics=self.dynamics)

    def __repr__(self) -> str:
        return (f"Problem({self.name or 'unnamed'!r}, robot={self.robot.name!r}, T={self.cycle_time_s:.4f} s, "
                f"objective={self.objective!r}, life_joints={list(self.life_joints)})")
