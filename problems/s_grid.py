"""The s-grid transcription (docs/design.md, transcriptions), shared by the DP and the convex reference.

Nodes s_0 .. s_{N-1} (uniform, ds = 1 / (N - 1)); state b_j = sd^2 at the nodes; on interval
i the path acceleration sdd = a_i = (b_{i+1} - b_i) / (2 ds) is constant, which makes b
linear in s on the interval (exact) and the interval time 2 ds / (sd_i + sd_{i+1}).
Every interval is judged at P = interior + 2 points s_i + theta_p ds, theta_p = p / (P - 1)
(start, `interior` points inside, end), with b_p = (1 - theta_p) b_i + theta_p b_{i+1}, so
each torque is affine in (a_i, b_i, b_{i+1}) and so in (b_i, b_{i+1}):
    tau[i, p] = m(s_p) a_i + c(s_p) b_p + g(s_p)      (+ friction for tau_drv)
with the projected coefficients at the point (check_points gathers them for the limits).
Limits hold at all P points of every interval (both ends of an interval use its own a, so
both sides of the jump in sdd at a node are covered).
Friction in tau_drv: Coulomb fc * sigma with sigma the sign of f' (JointPath.coulomb_sign; for a limit, the extreme
signs of f' over the interval's points: a reversal inside an interval is bounded for both
signs) plus viscous fv f'(s_p) sqrt(b_p).
Ends (the boundary rule, problems/boundaries.py): where the original moves, b = 1 / T_original^2
at the end node and a = 0 on the end interval, so b is that value at both of its nodes
(pinned_nodes); a rest end is free.
Damage of joint j on interval i: composite Simpson over the P points (interior is odd),
    ds * sum_p W_p |f'_j(s_p)| |tau_out[i, p, j]|^c / lambda_j.

The linear acceleration (acceleration="linear"): a_j is the path acceleration at node j
(N values) and a is linear in s on each interval, so sdd, qdd = f' a + f'' b and the torques
are continuous (no step at the nodes). Then b' = 2a makes b quadratic on the interval,
    b(s_i + theta ds) = b_i + ds ((2 theta - theta^2) a_i + theta^2 a_{i+1}),
    b_{i+1} = b_i + ds (a_i + a_{i+1}),
still affine in (a, b). The joint jerk and the drive-torque rate (Coulomb left out: it
steps where a joint starts or reverses, whatever the timing) are both "rate channels",
    sd R + V,  R = P_da a' + P_a a + P_b b + P_0,  V = Q_a a + Q_b b,  a' = (a_{i+1} - a_i) / ds,
    jerk:         qddd = sd (f' a' + 3 f'' a + f''' b)                      (V = 0)
    torque rate:  d tau_drv/dt = sd (m_drv a' + (m_drv' + 2 c_drv) a + c_drv' b + g')
                                 + fv (f' a + f'' b)                      (V: d(fv qd)/dt = fv qdd)
with m_drv' = m' + Ir f'', c_drv' = c' + Ir f''' (ProjectedDynamics.torque_rate_terms). The
time of an interval is no longer 2 ds / (sd_i + sd_{i+1}): SGrid.motion_time integrates
ds / sqrt(b(s)) on the quadratic b, and SGrid.retiming builds s(t) from it.
At a rest end f' = f'' = 0, so a free a_0 there moves no joint: the joints start smoothly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import PPoly

from ..models.errors import ProblemError
from .boundaries import moving_ends, pinned_path_speed
from .problem import Problem
from .retiming import Retiming

DEFAULT_INTERIOR = 1
#: How sdd varies along s on an interval: constant (b linear in s) or linear (b quadratic).
ACCELERATIONS = ("constant", "linear")
#: The linear acceleration's retiming: pieces per interval of its quintic Hermite s(t) ...
RETIMING_PIECES = 8
#: ... and Gauss-Legendre points on each half piece for the piece's time.
TIME_GAUSS_POINTS = 8


def simpson_weights(n_points: int) -> np.ndarray:
    """Composite Simpson weights on n_points (odd) equally spaced points of [0, 1]."""
    w = np.ones(n_points)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w / (3.0 * (n_points - 1))


#: Dense verification: a point counts as violating when a limit ratio exceeds 1 + this.
VERIFY_TOLERANCE = 2e-4
#: ... checked at points this far apart in the original motion's time (4x the controller rate).
VERIFY_RATE_HZ = 4000.0


@dataclass(frozen=True)
class CheckPoints:
    """Points s = s_i + theta ds at which limits are imposed; arrays (rows,) or (rows, channels).
    Every limit channel k is affine in (a_i, b_p) plus a root term, with b_p = (1 - theta) b_i
    + theta b_{i+1}:
        value_k = m_k a_i + c_k b_p + g_k + viscous_k sqrt(b_p) + coulomb,  |value_k| <= SGrid.limits[k]
    with coulomb_hi (coulomb_lo) for the upper (lower) side. The channels are the n drive
    torques [N m] (m = m_drv, c = c_drv, g = gravity, friction: Coulomb bounded over the
    interval's signs of f', viscous fv f'), then the joint accelerations qdd = f' a + f'' b
    [rad/s^2] of the joints that have an acceleration limit (no g, no friction).
    b_max is the largest b the speed limits and the cap allow. For the linear acceleration,
    rate_* (rows, SGrid.rate_limits.size) are the rate channels (jerk of the joints with a jerk
    limit, then drive-torque rate of those with a torque-rate limit; none otherwise):
        sqrt(b_p) (rate_da a' + rate_a a_p + rate_b b_p + rate_0) + rate_qa a_p + rate_qb b_p."""

    interval: np.ndarray
    theta: np.ndarray
    m: np.ndarray
    c: np.ndarray
    g: np.ndarray
    viscous: np.ndarray
    coulomb_hi: np.ndarray
    coulomb_lo: np.ndarray
    b_max: np.ndarray
    rate_da: np.ndarray
    rate_a: np.ndarray
    rate_b: np.ndarray
    rate_0: np.ndarray
    rate_qa: np.ndarray
    rate_qb: np.ndarray

    def __len__(self) -> int:
        return self.interval.size

    @staticmethod
    def concatenate(parts: list[CheckPoints]) -> CheckPoints:
        return CheckPoints(*(np.concatenate([getattr(p, f) for p in parts])
                             for f in CheckPoints.__dataclass_fields__))


def _check_moving_throughout(b_q: np.ndarray, interval: np.ndarray) -> None:
    """ProblemError where a time quadrature's b at some point (rows of intervals `interval`)
    is not positive: the path speed reaches zero inside that interval, and its time is not
    finite."""
    stopped = b_q <= 0.0
    if np.any(stopped):
        raise ProblemError(f"the path speed reaches zero inside interval {int(interval[stopped][0])}: "
                           "the motion would stop")


class SGrid:
    """The s-domain transcription of `problem` on n_nodes uniform nodes, `interior` (odd)
    check points inside every interval."""

    def __init__(self, problem: Problem, n_nodes: int, interior: int = DEFAULT_INTERIOR,
                 acceleration: str = "constant"):
        if not isinstance(n_nodes, (int, np.integer)) or n_nodes < 2:
            raise ProblemError(f"the s grid needs at least 2 nodes (K >= 2), got {n_nodes!r}")
        if not isinstance(interior, (int, np.integer)) or interior < 1 or interior % 2 == 0:
            raise ProblemError(f"interior must be an odd number of points >= 1 (Simpson's rule needs "
                               f"the midpoint), got {interior!r}")
        if acceleration not in ACCELERATIONS:
            raise ProblemError(f"acceleration must be one of {', '.join(ACCELERATIONS)}, got {acceleration!r}")
        self.linear = acceleration == "linear"
        self._time_points: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}   # time_points' cache
        self.problem = problem
        self.n_nodes = int(n_nodes)
        self.interior = int(interior)
        self.s = np.linspace(0.0, 1.0, self.n_nodes)
        self.ds = 1.0 / (self.n_nodes - 1)
        self.theta = np.linspace(0.0, 1.0, self.interior + 2)   # where the points sit in an interval
        self.quadrature = simpson_weights(self.theta.size)      # damage weights over the points
        points = self.s[:-1, None] + self.theta[None, :] * self.ds  # (N-1, P)
        self.s_points = points
        coeff = problem.dynamics.at(points.ravel())
        shape = points.shape + (problem.robot.n_joints,)
        self.m_out, self.c_out = coeff.m_out.reshape(shape), coeff.c_out.reshape(shape)
        self.m_drv, self.c_drv = coeff.m_drv.reshape(shape), coeff.c_drv.reshape(shape)
        self.G = coeff.g.reshape(shape)
        self.dq_ds = coeff.dq_ds.reshape(shape)
        self.viscous = problem.robot.viscous_friction_nm_s_per_rad * self.dq_ds  # times sqrt(b_p)
        self.coulomb_sign = problem.path.coulomb_sign(points.ravel()).reshape(shape)
        robot = problem.robot
        self.accel_joints = np.flatnonzero(np.isfinite(robot.accel_max_rad_s2))
        #: the limit of every channel of CheckPoints: torques [N m], then accelerations [rad/s^2]
        self.limits = np.concatenate([robot.torque_max_nm, robot.accel_max_rad_s2[self.accel_joints]])
        self.channel_names = tuple([f"{name} torque" for name in robot.joint_names]
                                   + [f"{robot.joint_names[j]} acceleration" for j in self.accel_joints])
        #: joints whose jerk, and whose drive-torque rate, is limited here: only the linear
        #: acceleration has bounded rates
        none = np.zeros(0, int)
        self.jerk_joints = np.flatnonzero(np.isfinite(robot.jerk_max_rad_s3)) if self.linear else none
        self.torque_rate_joints = np.flatnonzero(np.isfinite(robot.torque_rate_max_nm_s)) if self.linear else none
        #: the limit of every rate channel: jerks [rad/s^3], then torque rates [N m/s]
        self.rate_limits = np.concatenate([robot.jerk_max_rad_s3[self.jerk_joints],
                                           robot.torque_rate_max_nm_s[self.torque_rate_joints]])

    @property
    def n_accel(self) -> int:
        """Number of path-acceleration values: one per interval (constant), per node (linear)."""
        return self.n_nodes if self.linear else self.n_nodes - 1

    # --- check points -------------------------------------------------------------------
    def check_points(self, interval: np.ndarray, theta: np.ndarray) -> CheckPoints:
        """The limit data at s = s_i + theta ds for rows (interval[r], theta[r])."""
        interval, theta = np.asarray(interval, dtype=int), np.asarray(theta, dtype=float)
        s = self.s[interval] + theta * self.ds
        coeff = self.problem.dynamics.at(s)
        robot = self.problem.robot
        sign = self.coulomb_sign[interval]  # the interval's regular points ...
        sign = np.concatenate([sign, self.problem.path.coulomb_sign(s)[:, None, :]], axis=1)  # ... and this one
        fc = robot.coulomb_friction_nm
        acc = self.accel_joints
        zero = np.zeros((s.size, acc.size))
        path = self.problem.path
        d2 = path.d2q_ds2(s)[:, acc]
        return CheckPoints(interval, theta, np.hstack([coeff.m_drv, coeff.dq_ds[:, acc]]),
                           np.hstack([coeff.c_drv, d2]), np.hstack([coeff.g, zero]),
                           np.hstack([coeff.viscous_nm_s, zero]),
                           np.hstack([fc * sign.max(axis=1), zero]), np.hstack([fc * sign.min(axis=1), zero]),
                           self.problem.path_speed_max_sq(coeff.dq_ds), *self._rate_channels(s))

    def _rate_channels(self, s: np.ndarray) -> tuple[np.ndarray, ...]:
        """(rate_da, rate_a, rate_b, rate_0, rate_qa, rate_qb) at s (CheckPoints; module docstring):
        the jerk's (f', 3 f'', f''', 0, 0, 0), then the torque rate's, the projected dynamics'
        ProjectedDynamics.torque_rate_terms."""
        path, jerk, rate = self.problem.path, self.jerk_joints, self.torque_rate_joints
        if jerk.size == 0 and rate.size == 0:   # no rate channel: skip the path's and dynamics' derivatives
            return (np.zeros((s.size, 0)),) * 6
        zero = np.zeros((s.size, jerk.size))
        jerk_terms = (path.dq_ds(s)[:, jerk], 3.0 * path.d2q_ds2(s)[:, jerk], path.d3q_ds3(s)[:, jerk],
                      zero, zero, zero)
        rate_terms = self.problem.dynamics.torque_rate_terms(s)[:, :, rate]
        return tuple(np.hstack([j, r]) for j, r in zip(jerk_terms, rate_terms, strict=True))

    def regular_points(self) -> CheckPoints:
        """The grid's own P points of every interval, rows ordered (interval, point)."""
        n_int, P = self.n_nodes - 1, self.n_points
        return self.check_points(np.repeat(np.arange(n_int), P), np.tile(self.theta, n_int))

    def worst_violations(self, b: np.ndarray, tolerance: float = VERIFY_TOLERANCE, a: np.ndarray | None = None
                         ) -> tuple[np.ndarray, np.ndarray, float]:
        """Dense check of every limit channel and the speed limits inside every interval, at points
        VERIFY_RATE_HZ apart in the original timing (at least 16 per interval).

        Returns (intervals, theta, max_ratio): for each interval whose worst limit ratio
        exceeds 1 + tolerance, that interval and the theta of its worst point; and the largest
        ratio seen anywhere.
        """
        n_int = self.n_nodes - 1
        theta, pts = self.dense_points
        ratio = self.limit_ratios(pts, b, a).reshape(n_int, theta.size)
        worst = ratio.argmax(axis=1)
        bad = np.flatnonzero(ratio[np.arange(n_int), worst] > 1.0 + tolerance)
        return bad, theta[worst[bad]], float(ratio.max())

    @cached_property
    def dense_points(self) -> tuple[np.ndarray, CheckPoints]:
        """(theta, points) of the dense check: the same points every time on this grid, so their
        limit data (the projected dynamics there) is gathered once, not in every refinement round
        (a back-end that checks densely gathers it in its set-up)."""
        n_int = self.n_nodes - 1
        per_interval = max(16, int(np.ceil(self.ds * self.problem.original_cycle_time_s * VERIFY_RATE_HZ)) + 1)
        theta = np.linspace(0.0, 1.0, per_interval)
        return theta, self.check_points(np.repeat(np.arange(n_int), per_interval), np.tile(theta, n_int))

    def limit_ratios(self, points: CheckPoints, b: np.ndarray, a: np.ndarray | None = None) -> np.ndarray:
        """The largest limit ratio at every row of `points` for b (N,) (and a (N,), the linear
        acceleration's node values; None: the constant one): over every channel |value| /
        limit (both Coulomb sides), the speed sqrt(b_p / b_max) and the rate channels; a row
        is within its limits when the ratio is at most 1 (a negative b_p, which a quadratic b
        can reach between nodes, counts as 1 + |b_p| / b_max). The one evaluation of the s
        grid's rows that the back-ends' own copies (the DP's numba kernel, the toppra
        constraint) are tested against."""
        if a is None:
            b = np.maximum(np.asarray(b, dtype=float), 0.0)
            b_p = (1.0 - points.theta) * b[points.interval] + points.theta * b[points.interval + 1]
            a = ((b[1:] - b[:-1]) / (2.0 * self.ds))[points.interval]
            da = np.zeros_like(a)
        else:
            b_p, a, da = self.state_at(b, a, points.interval, points.theta)
        below = np.maximum(-b_p, 0.0) / points.b_max
        b_p = np.maximum(b_p, 0.0)
        base = points.m * a[:, None] + points.c * b_p[:, None] + points.g + points.viscous * np.sqrt(b_p)[:, None]
        channels = np.maximum(base + points.coulomb_hi, -(base + points.coulomb_lo)) / self.limits
        ratio = np.maximum(channels.max(axis=1), np.sqrt(b_p / points.b_max))
        if self.rate_limits.size:
            rates = self.rates(points, a, da, b_p)
            ratio = np.maximum(ratio, (np.abs(rates[0] + rates[1]) / self.rate_limits).max(axis=1))
        return np.where(below > 0.0, np.maximum(ratio, 1.0 + below), ratio)

    @staticmethod
    def rate_parts(points: CheckPoints, a: np.ndarray, da: np.ndarray, b_p: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(R, V) of every rate channel at the rows (a, da, b_p per row; CheckPoints)."""
        a, da, b_p = a[:, None], da[:, None], b_p[:, None]
        r = points.rate_da * da + points.rate_a * a + points.rate_b * b_p + points.rate_0
        return r, points.rate_qa * a + points.rate_qb * b_p

    @classmethod
    def rates(cls, points: CheckPoints, a: np.ndarray, da: np.ndarray, b_p: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """(sd R, V) of every rate channel at the rows (a, da, b_p per row, b_p >= 0)."""
        r, v = cls.rate_parts(points, a, da, b_p)
        return np.sqrt(b_p)[:, None] * r, v

    def state_at(self, b: np.ndarray, a: np.ndarray, interval, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(b, a, da/ds) at s = s_i + theta ds of the linear acceleration with node values b, a (N,)."""
        i, ds = np.asarray(interval, dtype=int), self.ds
        a0, a1 = a[i], a[i + 1]
        b_p = b[i] + ds * ((2.0 * theta - theta ** 2) * a0 + theta ** 2 * a1)
        return b_p, (1.0 - theta) * a0 + theta * a1, (a1 - a0) / ds

    # --- maps from b (N,) ---------------------------------------------------------------
    @property
    def n_points(self) -> int:
        """Check points per interval, ends included."""
        return self.theta.size

    def b_points(self, b: np.ndarray) -> np.ndarray:
        """b at the (N-1, P) interval points."""
        return (1.0 - self.theta) * b[:-1, None] + self.theta * b[1:, None]

    def tau_out(self, b: np.ndarray, a: np.ndarray | None = None) -> np.ndarray:
        """Reducer output torque at the interval points, (N-1, P, n) [N m] (a: the linear
        acceleration's node values; None: the constant one, from b)."""
        if a is None:
            a = (b[1:] - b[:-1]) / (2.0 * self.ds)
            return self.m_out * a[:, None, None] + self.c_out * self.b_points(b)[:, :, None] + self.G
        b_p, a_p, _ = self.state_at(b, a, np.arange(self.n_nodes - 1)[:, None], self.theta[None, :])
        return self.m_out * a_p[:, :, None] + self.c_out * b_p[:, :, None] + self.G

    @property
    def damage_weights(self) -> np.ndarray:
        """ds W_p |f'_j(s_p)| / lambda_j at every point and life joint, (N-1, P, n_life): the damage
        is the sum over the points of these weights times |tau_out|^c [s/h]."""
        joints = list(self.problem.life_joints)
        return self.ds * self.quadrature[None, :, None] * np.abs(self.dq_ds[:, :, joints]) / self.problem.life_lambdas

    @property
    def damage_ref(self) -> float:
        """The original timing's worst damage on this grid [s/h]: the scale of the s-grid
        back-ends' scaled damage."""
        return float(self.damage(self.original_b()).max())

    def damage(self, b: np.ndarray, a: np.ndarray | None = None) -> np.ndarray:
        """Per-joint damage of one cycle (composite Simpson on the points) [s/h], (n_life,)."""
        joints = list(self.problem.life_joints)
        tau = np.abs(self.tau_out(b, a)[:, :, joints])
        c, lam = self.problem.life_exponents, self.problem.life_lambdas
        density = np.abs(self.dq_ds[:, :, joints]) * tau ** c
        return self.ds * np.einsum("p,ipj->j", self.quadrature, density) / lam

    def interval_times(self, b: np.ndarray) -> np.ndarray:
        """2 ds / (sd_i + sd_{i+1}) [s], (N-1,); inf where both speeds are zero."""
        root = np.sqrt(np.maximum(b, 0.0))
        with np.errstate(divide="ignore"):
            return 2.0 * self.ds / (root[:-1] + root[1:])

    def pinned_nodes(self) -> np.ndarray:
        """The nodes whose b the boundary rule fixes at pinned_b: both nodes of an end interval
        where the original moves (b at the end node, and a = 0 on the interval)."""
        start, end = moving_ends(self.problem)
        last = self.n_nodes - 1
        return np.unique(np.array([0, 1] * start + [last - 1, last] * end, dtype=int))

    @property
    def pinned_b(self) -> float:
        """b = sd^2 [1/s^2] at the pinned nodes: the original's."""
        return pinned_path_speed(self.problem) ** 2

    def original_b(self) -> np.ndarray:
        """b of the original timing s = t / T_original."""
        return np.full(self.n_nodes, 1.0 / self.problem.original_cycle_time_s ** 2)

    def linear_samples(self, b: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """(t, s, sd, sdd) of the linear acceleration at RETIMING_PIECES + 1 points per interval:
        s, sd = sqrt(b(s)) and sdd = a(s) exact, t the integral of ds / sqrt(b(s)) on the
        quadratic b, piece by piece. Each half piece is integrated from its outer end with
        s = s_end +- h w^2, which turns the 1 / sqrt(b) singularity of a rest node (b = 0,
        b' > 0) into a smooth integrand for Gauss-Legendre."""
        n_int, M = self.n_nodes - 1, RETIMING_PIECES
        theta = np.linspace(0.0, 1.0, M + 1)
        interval = np.repeat(np.arange(n_int), M + 1)
        b_k, a_k, _ = self.state_at(b, a, interval, np.tile(theta, n_int))
        piece_interval, halves, scale = self._time_quadrature
        seconds = np.zeros(n_int * M)
        for th, coefficient in halves:
            b_q, _, _ = self.state_at(b, a, piece_interval, th)
            _check_moving_throughout(b_q, piece_interval)
            seconds += scale * (coefficient / np.sqrt(b_q)).sum(axis=1)
        keep = np.tile(np.r_[False, np.ones(M, bool)], n_int)   # each node once: an interval's
        keep[0] = True                                         # start is the previous one's end
        s = self.s[interval] + np.tile(theta, n_int) * self.ds
        t = np.concatenate([[0.0], np.cumsum(seconds)])
        return t, s[keep], np.sqrt(np.maximum(b_k[keep], 0.0)), a_k[keep]

    @cached_property
    def _time_quadrature(self) -> tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray], ...], float]:
        """linear_samples' quadrature (_quadrature with RETIMING_PIECES, TIME_GAUSS_POINTS)."""
        return self._quadrature(RETIMING_PIECES, TIME_GAUSS_POINTS)

    def _quadrature(self, M: int, points: int) -> tuple[np.ndarray, tuple[tuple[np.ndarray, np.ndarray], ...], float]:
        """(piece interval, ((theta, coefficient) of each half piece), scale) on M pieces per
        interval: a piece's time is scale * sum(coefficient / sqrt(b(theta))) over its two
        halves, each integrated from its outer end with theta = theta_end -+ h w^2 (h half a
        piece, `points` Gauss-Legendre points in w on [0, 1]), the same for every b and a."""
        n_int = self.n_nodes - 1
        w, weight = np.polynomial.legendre.leggauss(points)
        w, weight = 0.5 * (w + 1.0), 0.5 * weight                    # on [0, 1]
        half = 0.5 / M                                               # half a piece, in theta
        piece_start = np.tile(np.linspace(0.0, 1.0, M + 1)[:-1], n_int)[:, None]
        halves = tuple((outer + sign * half * w[None, :] ** 2, weight * 2.0 * w)
                       for outer, sign in ((piece_start, 1.0), (piece_start + 1.0 / M, -1.0)))
        piece_interval = np.broadcast_to(np.repeat(np.arange(n_int), M)[:, None], halves[0][0].shape)
        return piece_interval, halves, self.ds * half

    def time_points(self, pieces: int = RETIMING_PIECES, points: int = TIME_GAUSS_POINTS
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(interval, theta, weight) of a quadrature of the linear acceleration's motion time,
        T = sum_q weight_q / sqrt(b(theta_q)) over the points q of every interval: `pieces`
        pieces per interval, each half piece integrated from its outer end with theta = theta_end
        -+ h w^2 (h half a piece, `points` Gauss-Legendre points in w on [0, 1]), as
        linear_samples does (a rest node's 1 / sqrt(b) singularity made smooth). b(theta_q) is
        linear in (b, a) and 1 / sqrt is convex, so the sum is convex in (b, a): the convex
        back-end imposes a coarse one as cones."""
        key = (int(pieces), int(points))
        if key not in self._time_points:
            piece_interval, halves, scale = self._quadrature(*key)
            theta = np.concatenate([th for th, _ in halves], axis=1)
            weight = np.concatenate([np.broadcast_to(c, th.shape) for th, c in halves], axis=1) * scale
            interval = np.concatenate([piece_interval, piece_interval], axis=1)
            self._time_points[key] = (interval.ravel(), theta.ravel(), weight.ravel())
        return self._time_points[key]

    def quadrature_time(self, b: np.ndarray, a: np.ndarray, pieces: int = RETIMING_PIECES,
                        points: int = TIME_GAUSS_POINTS) -> tuple[float, np.ndarray, np.ndarray]:
        """(T, dT/db, dT/da) [s, s per unit of b, of a; gradients (N,)] of time_points' quadrature
        at node values b, a: on interval i, b(theta) = b_i + ds ((2 theta - theta^2) a_i +
        theta^2 a_{i+1}), and d/dx b^(-1/2) = -b^(-3/2) db/dx / 2. At a rest node (b_i = 0)
        dT/db_i has no finite value: there it is as large as the quadrature's first point makes
        it, a number for a caller to guard."""
        interval, theta, weight = self.time_points(pieces, points)
        N, ds = self.n_nodes, self.ds
        b_q = self.state_at(b, a, interval, theta)[0]
        _check_moving_throughout(b_q, interval)
        slope = -0.5 * weight / b_q ** 1.5
        d_a = (np.bincount(interval, slope * ds * (2.0 * theta - theta ** 2), N)
               + np.bincount(interval + 1, slope * ds * theta ** 2, N))
        return float(np.sum(weight / np.sqrt(b_q))), np.bincount(interval, slope, N), d_a

    def motion_time(self, b: np.ndarray, a: np.ndarray | None = None) -> float:
        """The motion's duration [s]: the sum of interval_times (constant acceleration; a None),
        the integral of ds / sqrt(b(s)) (linear)."""
        if a is None:
            return float(self.interval_times(b).sum())
        return float(self.linear_samples(b, a)[0][-1])

    def retiming(self, b: np.ndarray, a: np.ndarray | None = None) -> Retiming:
        """s(t): on interval i, s = s_i + sd_i tau + a_i tau^2 / 2 for tau in [0, dt_i] (exact).
        The linear acceleration (node values a) has no polynomial s(t): it is the quintic
        Hermite through linear_samples (s, sd, sdd exact there, C2, so qdd stays continuous;
        between the samples within the interpolation error, which the evaluator judges)."""
        if a is not None:
            return Retiming.quintic_hermite(*self.linear_samples(np.asarray(b, float), np.asarray(a, float)))
        b = np.maximum(np.asarray(b, dtype=float), 0.0)
        dt = self.interval_times(b)
        if not np.all(np.isfinite(dt)):
            i = int(np.flatnonzero(~np.isfinite(dt))[0])
            raise ProblemError(f"the path speed is zero at both ends of interval {i}: the motion would stop")
        a = (b[1:] - b[:-1]) / (2.0 * self.ds)
        breaks = np.concatenate([[0.0], np.cumsum(dt)])
        coeffs = np.stack([0.5 * a, np.sqrt(b[:-1]), self.s[:-1]])
        return Retiming(PPoly(coeffs, breaks))
