"""The time-grid transcription (the paper's sections III-IV; docs/design.md, transcriptions).

K equal steps of dt = T / K. Knot states z_k = (s_k, sd_k, sdd_k), k = 0..K, and jerk inputs
v_k, k = 0..K-1, with the exact third-order discretisation of eq. (8):
    z_{k+1} = A z_k + B v_k,  A = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],  B = [dt^3/6, dt^2/2, dt],
s_0 = 0, s_K = 1, sd >= 0; at an end where the original moves, the knot keeps the original's
sd = 1 / T0 and sdd = 0 (the boundary rule, problems/boundaries.py: pinned_states).
Inside step k the motion is the exact cubic (the paper's reconstruction)
s(tau) = s_k + sd_k tau + sdd_k tau^2/2 + v_k tau^3/6, so every quantity at a point tau of the
step is a function of (s, sd, sdd)(tau), each LINEAR in (z_k, v_k).

Limits hold at the knots and, with interior = m, at m points inside every step
(tau = p dt / (m + 1)); m = 0 is the paper's knot-only formulation. Optional joint
acceleration and jerk limits (qdd = f'' sd^2 + f' sdd, qddd = f^(3) sd^3 + 3 f'' sd sdd + f' v)
hold at the same points, the jerk also at the end of every step (v jumps at the knots), and so
does the optional drive-torque-rate limit on d tau_drv/dt without its Coulomb term (the
evaluator's torque rate), m_drv v + sd ((m_drv' + 2 c_drv) sdd + c_drv' sd^2 + g') + fv qdd, the
coefficients of ProjectedDynamics.torque_rate_terms (shared with the s grid). The cost of joint i,
integral |f_i'(s)| sd |tau_out,i|^c dt / lambda_i, is the paper's rectangle rule on the knots
(dt sum_k J_k, eq. 9) for m = 0 and composite Simpson over the m + 2 points of every step
for odd m. Variables are scaled to the original duration T0: S = s, V = sd T0, A = sdd T0^2,
and the jerk as the acceleration increment over a step, U = v T0^3 dt' (time t' = t / T0,
dt' = dt / T0): all O(1) from K = 10 to 10 000 (a raw jerk enters the states through dt^3 / 6
and made the SQP's steps in it hundreds of times too long).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import PPoly

from ..models.errors import ProblemError
from .boundaries import moving_ends, pinned_path_speed
from .evaluate import S_TOLERANCE
from .problem import Problem, torque_rate_monomials
from .retiming import Retiming
from .s_grid import VERIFY_RATE_HZ, VERIFY_TOLERANCE, simpson_weights

#: The damage density |f'(S)| sd |tau_out|^c samples |f'| at points that move with the timing, and
#: |f'| has a kink where the joint reverses (f' = 0): the NLP had a kink wherever a quadrature
#: point crossed a reversal, and its optima sat on one (a UR10 via-point move: a point on the worst
#: joint's reversal, where sqp-sparse stalled with its QPs still predicting a decrease and IPOPT
#: ran to its iteration limit). The time grid takes |f'| as sqrt(f'^2 + eps^2), eps this share of
#: the joint's largest |f'| on the path: smooth, and above |f'| by at most eps (only near a
#: reversal, where the density is small). The evaluator and the s grid, whose points are fixed
#: in s, keep |f'|.
REVERSAL_SMOOTHING = 1e-3


def smoothed_abs(u: np.ndarray, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(r, r', r'') of r(u) = sqrt(u^2 + eps^2), the smooth |u| (REVERSAL_SMOOTHING). Where eps
    and u are both 0 (a joint that never moves: eps is 0) r is |u| = 0 with r' = r'' = 0, as
    |u|'s one-sided limits average there, instead of 0 / 0."""
    r = np.sqrt(u ** 2 + eps ** 2)
    positive = r > 0.0
    r1 = np.divide(u, r, out=np.zeros_like(r), where=positive)
    r2 = np.divide(np.broadcast_to(eps ** 2, r.shape), r ** 3, out=np.zeros_like(r), where=positive)
    return r, r1, r2


@dataclass(frozen=True)
class PointValues:
    """Quantities at every transcription point with their gradients w.r.t. the point's scaled
    (S, V, A); arrays (n_points, n) and (n_points, n, 3)."""

    tau_up: np.ndarray
    tau_lo: np.ndarray
    dtau: np.ndarray        # same for both (Coulomb is piecewise constant)
    speed: np.ndarray       # |qd| [rad/s]
    dspeed: np.ndarray
    density: np.ndarray     # damage density per life joint |f'| sd |tau_out|^c / lambda [1/h]
    ddensity: np.ndarray


class TimeGrid:
    """The time-grid transcription of `problem` with K steps and `interior` points per step."""

    def __init__(self, problem: Problem, K: int, interior: int = 3):
        if not isinstance(K, (int, np.integer)) or K < 2:
            raise ProblemError(f"the time grid needs K >= 2 steps, got {K!r}")
        if not isinstance(interior, (int, np.integer)) or interior < 0 or (interior > 0 and interior % 2 == 0):
            raise ProblemError(f"interior must be 0 (knots only, the paper) or an odd number, got {interior!r}")
        self.problem, self.K, self.interior = problem, int(K), int(interior)
        self.T0 = problem.original_cycle_time_s
        self.dt = problem.cycle_time_s / self.K / self.T0          # scaled step
        self.n_x = 4 * self.K + 3
        # evaluation points: every step's start and interior points, and the final knot
        frac = np.arange(self.interior + 1) / (self.interior + 1)
        self.step = np.append(np.repeat(np.arange(self.K), frac.size), self.K - 1)
        self.tau = np.append(np.tile(frac * self.dt, self.K), self.dt)
        self.maps = self._linear_maps(self.tau)  # (n_points, 3, 4): (S, V, A) from (S_k, V_k, A_k, U_k)
        self._base_points = (self.step, self.tau, self.maps)
        # quadrature points: m + 2 per step (start, interior, end)
        q_frac = np.arange(self.interior + 2) / (self.interior + 1)
        self.q_step = np.repeat(np.arange(self.K), q_frac.size)
        self.q_tau = np.tile(q_frac * self.dt, self.K)
        self.q_maps = self._linear_maps(self.q_tau)
        if self.interior == 0:
            w = np.array([1.0, 0.0])                              # rectangle on the knots (eq. 9)
        else:
            w = simpson_weights(q_frac.size)
        self.q_weight = np.tile(w * self.dt, self.K)              # integral over scaled time
        joints = list(problem.life_joints)
        largest = np.abs(problem.path.dq_ds(np.linspace(0.0, 1.0, 1001))[:, joints]).max(axis=0)
        self.reversal_eps = REVERSAL_SMOOTHING * largest          # per life joint [rad per unit s]

    def _linear_maps(self, tau: np.ndarray) -> np.ndarray:
        """(S, V, A) at offset tau of a step from its (S_k, V_k, A_k, U_k), U = jerk * dt."""
        one, zero, dt = np.ones_like(tau), np.zeros_like(tau), self.dt
        return np.stack([np.stack([one, tau, tau ** 2 / 2, tau ** 3 / 6 / dt], -1),
                         np.stack([zero, one, tau, tau ** 2 / 2 / dt], -1),
                         np.stack([zero, zero, one, tau / dt], -1)], axis=1)

    # --- layout ----------------------------------------------------------------------------
    def step_vars(self, x: np.ndarray) -> np.ndarray:
        """(K, 4) rows (S_k, V_k, A_k, U_k)."""
        return np.concatenate([x, [0.0]]).reshape(self.K + 1, 4)[:-1]

    def initial_guess(self) -> np.ndarray:
        """The original timing s = t / T0 (the paper's start) if T = T0, else uniform at the new T,
        with the pinned end states (pinned_states) set (a start that breaks them by more than a QP
        step's radius leaves the SQP's box empty)."""
        T_ratio = self.problem.cycle_time_s / self.T0
        x = np.zeros(self.n_x)
        x[0::4] = np.linspace(0.0, 1.0, self.K + 1)
        x[1::4] = 1.0 / T_ratio
        index, value = self.pinned_states()
        x[index] = value
        return x

    def pinned_states(self) -> tuple[np.ndarray, np.ndarray]:
        """(indices into x, values) of the end knots' scaled V = sd T0 and A = sdd T0^2 that the
        boundary rule fixes at an end where the original moves: V = pinned speed * T0 (= 1), A = 0."""
        start, end = moving_ends(self.problem)
        index = [1, 2] * start + [4 * self.K + 1, 4 * self.K + 2] * end
        V = pinned_path_speed(self.problem) * self.T0
        return np.array(index, dtype=int), np.array([V, 0.0] * (start + end))

    def dynamics(self) -> tuple[sp.csr_matrix, np.ndarray]:
        """Equalities E x = e: s_0 = 0, s_K = 1 and z_{k+1} = A z_k + B v_k (sparse E: 3K + 2 rows
        of at most 5 entries; dense it was 9.6 GB at K = 10 000)."""
        dt, K = self.dt, self.K
        A = np.array([[1.0, dt, dt ** 2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        B = np.array([dt ** 2 / 6, dt / 2, 1.0])  # times U = v dt
        block = np.hstack([A, B[:, None], -np.eye(3)])                  # (3, 7) on (z_k, U_k, z_{k+1})
        rows = np.repeat(np.arange(3 * K).reshape(K, 3), 7, axis=1)      # (K, 21)
        cols = (4 * np.arange(K)[:, None, None] + np.arange(7)[None, None, :]).repeat(3, axis=1).reshape(K, 21)
        values = np.tile(block.ravel(), K)
        keep = values != 0.0
        E = sp.csr_matrix((np.concatenate([values[keep], [1.0, 1.0]]),
                           (np.concatenate([rows.ravel()[keep], [3 * K, 3 * K + 1]]),
                            np.concatenate([cols.ravel()[keep], [0, 4 * K]]))), shape=(3 * K + 2, self.n_x))
        e = np.zeros(3 * K + 2)
        e[-1] = 1.0
        return E, e

    def path_rows(self) -> tuple[sp.csr_matrix, np.ndarray]:
        """Linear rows G x <= h keeping every point on the path and moving forwards:
        S_p <= 1, -S_p <= 0, -V_p <= 0 at every point (the knots alone would let the cubic overshoot
        s = 1, where the path and its dynamics are not defined), and -(V_k + A_k dt / 2) <= 0 for
        every step: with V_k >= 0 and V_{k+1} >= 0 these are the Bernstein coefficients of the
        step's quadratic sd(tau), so sd >= 0 holds on the whole step, not only at its points
        (a dip below zero between points was found again after each point added near a rest end).
        Rows that repeat a knot's equality or bound are left out: S <= 1 at the final knot and
        -S <= 0 at the first (s_K = 1 and s_0 = 0 are equalities: the pair let a QP split one
        multiplier into +1e8 and -1e8, which then set the merit's penalty) and -V <= 0 at the
        knots (the bound V_k >= 0)."""
        K = self.K
        at_start = (self.step == 0) & (self.tau == 0.0)
        at_end = (self.step == K - 1) & (self.tau >= self.dt * (1.0 - 1e-12))
        at_knot = (self.tau == 0.0) | at_end
        parts = []
        for keep, row, sign, bound in ((~at_end, 0, 1.0, 1.0), (~at_start, 0, -1.0, 0.0), (~at_knot, 1, -1.0, 0.0)):
            points = np.flatnonzero(keep)
            parts.append((np.repeat(np.arange(points.size), 4), (4 * self.step[points, None] + np.arange(4)).ravel(),
                          sign * self.maps[points, row, :].ravel(), np.full(points.size, bound)))
        steps = np.arange(K)
        parts.append((np.concatenate([steps, steps]), np.concatenate([4 * steps + 1, 4 * steps + 2]),
                      np.concatenate([np.full(K, -1.0), np.full(K, -self.dt / 2)]), np.zeros(K)))
        offsets = np.cumsum([0] + [part[3].size for part in parts])
        rows = np.concatenate([part[0] + offset for part, offset in zip(parts, offsets, strict=False)])
        G = sp.csr_matrix((np.concatenate([part[2] for part in parts]),
                           (rows, np.concatenate([part[1] for part in parts]))), shape=(offsets[-1], self.n_x))
        return G, np.concatenate([part[3] for part in parts])

    # --- values at points ------------------------------------------------------------------
    def _states(self, x: np.ndarray, step: np.ndarray, maps: np.ndarray) -> np.ndarray:
        return np.einsum("prc,pc->pr", maps, self.step_vars(x)[step])

    def point_values(self, x: np.ndarray, quadrature: bool = False) -> PointValues:
        step, maps = (self.q_step, self.q_maps) if quadrature else (self.step, self.maps)
        return self._values(x, step, maps)

    def add_points(self, steps: np.ndarray, taus: np.ndarray) -> None:
        """Impose the limits also at (step, tau) (scaled tau in [0, dt])."""
        self.step = np.concatenate([self.step, np.asarray(steps, dtype=int)])
        self.tau = np.concatenate([self.tau, np.asarray(taus, dtype=float)])
        self.maps = self._linear_maps(self.tau)

    def drop_added_points(self) -> None:
        """Back to the points of construction (every step's start and interior points)."""
        self.step, self.tau, self.maps = self._base_points

    def worst_violations(self, x: np.ndarray, tolerance: float = VERIFY_TOLERANCE):
        """Dense check of the drive-torque, speed, acceleration, jerk and torque-rate limits inside
        every step, at points VERIFY_RATE_HZ apart in the original timing (at least 16 a step;
        each step's end with its own jerk, so a knot is checked on both sides), and of sd >= 0.
        Returns (steps, taus, max_ratio): for every gap between two neighbouring transcription
        points in which a limit ratio exceeds 1 + tolerance, the (step, tau) of its worst dense
        point (one point a step was too few: the optimum moved the breach to the next gap, round
        after round); for every step where sd < -S_TOLERANCE (the evaluator's), the tau of its
        lowest sd; and the largest limit ratio seen."""
        per_step = max(16, int(np.ceil(self.dt * self.T0 * VERIFY_RATE_HZ)) + 1)
        frac = np.linspace(0.0, 1.0, per_step)
        step = np.repeat(np.arange(self.K), per_step)
        tau = np.tile(frac * self.dt, self.K)
        maps = self._linear_maps(tau)
        pv = self._values(x, step, maps)
        robot = self.problem.robot
        dense = self.points_at(step, tau)
        accel, _, jerk, _ = self.kinematic_values(x, dense)
        rate, _ = self.torque_rate_values(x, dense)
        rate_max = robot.torque_rate_max_nm_s[np.isfinite(robot.torque_rate_max_nm_s)]
        ratio = np.maximum.reduce([(pv.tau_up / robot.torque_max_nm).max(axis=1),
                                   (-pv.tau_lo / robot.torque_max_nm).max(axis=1),
                                   (pv.speed / robot.speed_max_rad_s).max(axis=1),
                                   (np.abs(accel) / robot.accel_max_rad_s2[np.isfinite(robot.accel_max_rad_s2)]
                                    ).max(axis=1, initial=0.0),
                                   (np.abs(jerk) / robot.jerk_max_rad_s3[np.isfinite(robot.jerk_max_rad_s3)]
                                    ).max(axis=1, initial=0.0),
                                   (np.abs(rate) / rate_max).max(axis=1, initial=0.0)])
        # the gap of every dense point: keys step + tau / dt, searched among the points' keys
        shrink = 1.0 - 1e-9
        keys = np.sort(self.step + self.tau / self.dt * shrink)
        gap = np.searchsorted(keys, step + frac[np.tile(np.arange(per_step), self.K)] * shrink, side="right")
        bad = np.flatnonzero(ratio > 1.0 + tolerance)
        order = bad[np.lexsort((-ratio[bad], gap[bad]))]          # by gap, worst first
        worst = order[np.r_[True, gap[order][1:] != gap[order][:-1]]] if order.size else order
        # the cubic's sd is quadratic inside a step: it may dip below zero between points
        speed = self._states(x, step, maps)[:, 1].reshape(self.K, per_step)
        slowest = speed.argmin(axis=1)
        backwards = np.flatnonzero(speed[np.arange(self.K), slowest] < -S_TOLERANCE * self.T0)
        steps = np.concatenate([step[worst], backwards])
        taus = np.concatenate([tau[worst], frac[slowest[backwards]] * self.dt])
        return steps, taus, float(ratio.max())

    def _values(self, x: np.ndarray, step: np.ndarray, maps: np.ndarray) -> PointValues:
        S, V, Acc = self._states(x, step, maps).T
        problem, robot = self.problem, self.problem.robot
        T0 = self.T0
        sd, sdd = V / T0, Acc / T0 ** 2                       # physical path speed and acceleration
        c = problem.dynamics.at(S)
        dm, dc, dg = problem.dynamics.slopes_at(S)
        d2, d3 = problem.path.d2q_ds2(S), problem.path.d3q_ds3(S)
        Ir, fv = robot.reflected_inertia_kgm2, robot.viscous_friction_nm_s_per_rad
        # drive torque and its gradient in physical (s, sd, sdd)
        base = c.m_drv * sdd[:, None] + c.c_drv * sd[:, None] ** 2 + c.g + c.viscous_nm_s * sd[:, None]
        sign = np.sign(c.dq_ds)
        coulomb_up, coulomb_lo = self.coulomb_nm(problem.path.coulomb_sign(S), step)
        d_ds = ((dm + Ir * d2) * sdd[:, None] + (dc + Ir * d3) * sd[:, None] ** 2 + dg + fv * d2 * sd[:, None])
        d_dsd = 2.0 * c.c_drv * sd[:, None] + c.viscous_nm_s
        d_dsdd = c.m_drv
        dtau = np.stack([d_ds, d_dsd / T0, d_dsdd / T0 ** 2], axis=-1)   # w.r.t. scaled (S, V, A)
        speed = np.abs(c.dq_ds) * sd[:, None]
        dspeed = np.stack([sign * d2 * sd[:, None], np.abs(c.dq_ds) / T0, np.zeros_like(speed)], axis=-1)
        # damage density on tau_out for the life joints
        joints = list(problem.life_joints)
        tau_out = c.m_out * sdd[:, None] + c.c_out * sd[:, None] ** 2 + c.g
        dout = np.stack([dm * sdd[:, None] + dc * sd[:, None] ** 2 + dg, 2.0 * c.c_out * sd[:, None] / T0,
                         c.m_out / T0 ** 2], axis=-1)[:, joints]
        expo, lam = problem.life_exponents, problem.life_lambdas
        t_abs = np.abs(tau_out[:, joints])
        a1, slope, _ = smoothed_abs(c.dq_ds[:, joints], self.reversal_eps)
        powc = t_abs ** expo
        density = a1 * sd[:, None] * powc / lam
        dpow = expo * t_abs ** (expo - 1.0) * np.sign(tau_out[:, joints])
        ddensity = (a1 * sd[:, None] / lam)[..., None] * dpow[..., None] * dout
        ddensity[..., 0] += slope * d2[:, joints] * sd[:, None] * powc / lam
        ddensity[..., 1] += a1 * powc / lam / T0
        return PointValues(base + coulomb_up, base + coulomb_lo, dtau, speed, dspeed, density, ddensity)

    def coulomb_nm(self, sign: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The Coulomb friction for the upper and the lower torque limit at every point, given
        JointPath.coulomb_sign at the points (n_points, n): fc times the largest (upper) and the smallest
        (lower) sign among the points of the point's step, since the joint may reverse inside
        it. Piecewise constant in x: it carries no gradient."""
        per_step_hi = np.full((self.K, sign.shape[1]), -1.0)
        per_step_lo = np.full((self.K, sign.shape[1]), 1.0)
        np.maximum.at(per_step_hi, step, sign)
        np.minimum.at(per_step_lo, step, sign)
        fc = self.problem.robot.coulomb_friction_nm
        return fc * per_step_hi[step], fc * per_step_lo[step]

    # --- joint acceleration and jerk (optional limits) ------------------------------------
    def kinematic_points(self, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """(step, maps) of the acceleration ("accel") or jerk ("jerk") rows (see points_at).
        Acceleration: the grid's points. Jerk: those and the end of every step but the last,
        because the jerk v_k is constant in a step and jumps at the knots, so each knot is
        checked with both steps' jerks. The torque-rate rows, linear in v as well, are at the
        jerk points."""
        step, tau = self.step, self.tau
        if kind == "jerk":
            inner = np.arange(self.K - 1)
            step, tau = np.concatenate([step, inner]), np.concatenate([tau, np.full(inner.size, self.dt)])
        return self.points_at(step, tau)

    def points_at(self, step: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(step, maps) with maps (n_points, 4, 4) giving each point's (S, V, A, U) from its step's
        (S_k, V_k, A_k, U_k)."""
        jerk_row = np.zeros((tau.size, 1, 4))
        jerk_row[:, 0, 3] = 1.0
        return step, np.concatenate([self._linear_maps(tau), jerk_row], axis=1)

    def _kinematic_scale(self) -> np.ndarray:
        """d(s, sd, sdd, v) / d(S, V, A, U): v = U / (dt T0^3) with the scaled step dt."""
        T0 = self.T0
        return np.array([1.0, 1.0 / T0, 1.0 / T0 ** 2, 1.0 / (self.dt * T0 ** 3)])

    def _kinematic_states(self, x: np.ndarray, points):
        step, maps = points
        S, V, Acc, U = np.einsum("prc,pc->pr", maps, self.step_vars(x)[step]).T
        T0 = self.T0
        return S, (V / T0)[:, None], (Acc / T0 ** 2)[:, None], (U / (self.dt * T0 ** 3))[:, None]

    def kinematic_values(self, x: np.ndarray, points) -> tuple[np.ndarray, ...]:
        """At points = (step, maps) from kinematic_points: the joint acceleration of the joints with
        an acceleration limit, qdd = f'' sd^2 + f' sdd [rad/s^2], and the jerk of the joints with a
        jerk limit, qddd = f^(3) sd^3 + 3 f'' sd sdd + f' v [rad/s^3], each (n_points, joints), with
        their gradients w.r.t. the points' scaled (S, V, A, U), (n_points, joints, 4)."""
        S, sd, sdd, v = self._kinematic_states(x, points)
        robot, path = self.problem.robot, self.problem.path
        f1, f2, f3, f4 = path.dq_ds(S), path.d2q_ds2(S), path.d3q_ds3(S), path.d4q_ds4(S)
        scale = self._kinematic_scale()
        a_j, j_j = np.isfinite(robot.accel_max_rad_s2), np.isfinite(robot.jerk_max_rad_s3)
        zero = np.zeros_like(f1)
        accel = (f2 * sd ** 2 + f1 * sdd)[:, a_j]
        daccel = (np.stack([f3 * sd ** 2 + f2 * sdd, 2.0 * f2 * sd, f1, zero], -1) * scale)[:, a_j]
        jerk = (f3 * sd ** 3 + 3.0 * f2 * sd * sdd + f1 * v)[:, j_j]
        djerk = (np.stack([f4 * sd ** 3 + 3.0 * f3 * sd * sdd + f2 * v, 3.0 * f3 * sd ** 2 + 3.0 * f2 * sdd,
                           3.0 * f2 * sd, f1], -1) * scale)[:, j_j]
        return accel, daccel, jerk, djerk

    def kinematic_hessians(self, x: np.ndarray, points) -> tuple[np.ndarray, np.ndarray]:
        """Second derivatives of kinematic_values' acceleration and jerk w.r.t. each point's scaled
        (S, V, A, U), (n_points, joints, 4, 4). In physical (s, sd, sdd, v), with f^(k) = d^k f/ds^k:
        qdd: ss f^(4) sd^2 + f^(3) sdd, s-sd 2 f^(3) sd, s-sdd f'', sd-sd 2 f'';
        qddd: ss f^(5) sd^3 + 3 f^(4) sd sdd + f^(3) v, s-sd 3 f^(4) sd^2 + 3 f^(3) sdd,
        s-sdd 3 f^(3) sd, s-v f'', sd-sd 6 f^(3) sd, sd-sdd 3 f''."""
        S, sd, sdd, v = self._kinematic_states(x, points)
        robot, path = self.problem.robot, self.problem.path
        f2, f3, f4, f5 = path.d2q_ds2(S), path.d3q_ds3(S), path.d4q_ds4(S), path.d5q_ds5(S)
        scale = self._kinematic_scale()
        D = scale[:, None] * scale[None, :]

        def symmetric(entries):
            h = np.zeros(f2.shape + (4, 4))
            for (a, b), value in entries.items():
                h[..., a, b] = h[..., b, a] = value
            return h * D
        a_j, j_j = np.isfinite(robot.accel_max_rad_s2), np.isfinite(robot.jerk_max_rad_s3)
        h_accel = symmetric({(0, 0): f4 * sd ** 2 + f3 * sdd, (0, 1): 2.0 * f3 * sd, (0, 2): f2, (1, 1): 2.0 * f2})
        h_jerk = symmetric({(0, 0): f5 * sd ** 3 + 3.0 * f4 * sd * sdd + f3 * v,
                            (0, 1): 3.0 * f4 * sd ** 2 + 3.0 * f3 * sdd, (0, 2): 3.0 * f3 * sd, (0, 3): f2,
                            (1, 1): 6.0 * f3 * sd, (1, 2): 3.0 * f2})
        return h_accel[:, a_j], h_jerk[:, j_j]

    def torque_rate_values(self, x: np.ndarray, points) -> tuple[np.ndarray, np.ndarray]:
        """At points = (step, maps) from kinematic_points("jerk"): the drive-torque rate without
        its Coulomb term of the joints with a torque-rate limit, d tau_drv/dt = sum_i C_i(s)
        mu_i(sd, sdd, v) [N m/s] (C = ProjectedDynamics.torque_rate_terms, mu =
        torque_rate_monomials), (n_points, joints), and its gradient w.r.t. the points' scaled
        (S, V, A, U), (n_points, joints, 4): d/ds = sum_i C_i' mu_i, d/d(sd, sdd, v) = sum_i C_i
        d mu_i. Without such joints, empty arrays (and no spline is evaluated)."""
        S, sd, sdd, v = self._kinematic_states(x, points)
        joints = np.isfinite(self.problem.robot.torque_rate_max_nm_s)
        if not joints.any():
            return np.zeros((S.size, 0)), np.zeros((S.size, 0, 4))
        terms, slopes = (self.problem.dynamics.torque_rate_terms(S, k)[:, :, joints] for k in (0, 1))
        monomials = np.stack(torque_rate_monomials(sd, sdd, v))            # (6, n_points, 1)
        d_monomials, _ = _monomial_derivatives(sd, sdd)
        rate = (terms * monomials).sum(axis=0)
        drate = np.concatenate([(slopes * monomials).sum(axis=0)[..., None],
                                np.einsum("ipj,ipzw->pjw", terms, d_monomials)], axis=-1)
        return rate, drate * self._kinematic_scale()

    def torque_rate_hessians(self, x: np.ndarray, points) -> np.ndarray:
        """Second derivatives of torque_rate_values' rate w.r.t. each point's scaled (S, V, A, U),
        (n_points, joints, 4, 4). In physical (s, w), w = (sd, sdd, v): ss sum_i C_i'' mu_i,
        s-w sum_i C_i' d mu_i / dw, w-w' sum_i C_i d^2 mu_i / dw dw'."""
        S, sd, sdd, v = self._kinematic_states(x, points)
        joints = np.isfinite(self.problem.robot.torque_rate_max_nm_s)
        terms, slopes, curvatures = (self.problem.dynamics.torque_rate_terms(S, k)[:, :, joints] for k in (0, 1, 2))
        monomials = np.stack(torque_rate_monomials(sd, sdd, v))
        d_monomials, h_monomials = _monomial_derivatives(sd, sdd)
        h = np.zeros(terms.shape[1:] + (4, 4))
        h[..., 0, 0] = (curvatures * monomials).sum(axis=0)
        h[..., 0, 1:] = h[..., 1:, 0] = np.einsum("ipj,ipzw->pjw", slopes, d_monomials)
        h[..., 1:, 1:] = np.einsum("ipj,ipzwu->pjwu", terms, h_monomials)
        scale = self._kinematic_scale()
        return h * (scale[:, None] * scale[None, :])

    def point_states(self, x: np.ndarray) -> np.ndarray:
        """(S, V, A) at every point, (n_points, 3)."""
        return self._states(x, self.step, self.maps)

    def _hessian_inputs(self, x: np.ndarray, quadrature: bool):
        """What limit_hessians and density_hessians share at the grid's points (or the
        quadrature points): S, physical sd and sdd (n_points, 1), the dynamics' coefficients
        with their first and second slopes in s, and the outer product D of the scales
        d(s, sd, sdd) / d(S, V, A)."""
        step, maps = (self.q_step, self.q_maps) if quadrature else (self.step, self.maps)
        S, V, Acc = self._states(x, step, maps).T
        T0, dynamics = self.T0, self.problem.dynamics
        scale = np.array([1.0, 1.0 / T0, 1.0 / T0 ** 2])
        return (S, (V / T0)[:, None], (Acc / T0 ** 2)[:, None], dynamics.at(S), dynamics.slopes_at(S, 1),
                dynamics.slopes_at(S, 2), scale[:, None] * scale[None, :])

    def limit_hessians(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Second derivatives w.r.t. each point's scaled (S, V, A) of the drive torque and the
        speed per joint at the grid's points, (n_points, n, 3, 3) each.
        With tau = M sdd + C sd^2 + G + F sd (M = m_drv, C = c_drv, F = fv f'):
        tau_ss = M'' sdd + C'' sd^2 + G'' + F'' sd, tau_s,sd = 2 C' sd + F', tau_s,sdd = M',
        tau_sd,sd = 2 C; the speed sign(f') f' sd: ss sign(f') f^(3) sd, s-sd sign(f') f''.
        (Apart from density_hessians: each Hessian is wanted at its own points only.)"""
        S, sd, sdd, c, (dm, dc, _), (d2m, d2c, d2g), D = self._hessian_inputs(x, quadrature=False)
        path, robot = self.problem.path, self.problem.robot
        f2, f3, f4 = path.d2q_ds2(S), path.d3q_ds3(S), path.d4q_ds4(S)
        Ir, fv = robot.reflected_inertia_kgm2, robot.viscous_friction_nm_s_per_rad
        h_tau = _state_hessian((d2m + Ir * f3) * sdd + (d2c + Ir * f4) * sd ** 2 + d2g + fv * f3 * sd,
                               2.0 * (dc + Ir * f3) * sd + fv * f2, dm + Ir * f2, 2.0 * c.c_drv) * D
        sign = np.sign(c.dq_ds)
        zero = np.zeros_like(sign)
        return h_tau, _state_hessian(sign * f3 * sd, sign * f2, zero, zero) * D

    def density_hessians(self, x: np.ndarray) -> np.ndarray:
        """Second derivatives w.r.t. each point's scaled (S, V, A) of the damage density per
        life joint at the quadrature points, (n_points, L, 3, 3): density w u(tau_out),
        w = r(f') sd / lambda (r: the smooth |.|, smoothed_abs), u = |tau|^c:
        H = u Hw + u' (dw dtau^T + dtau dw^T) + w u'' dtau dtau^T + w u' Htau."""
        S, sd, sdd, c, (dm, dc, dg), (d2m, d2c, d2g), D = self._hessian_inputs(x, quadrature=True)
        problem = self.problem
        f2, f3 = problem.path.d2q_ds2(S), problem.path.d3q_ds3(S)
        joints = list(problem.life_joints)
        expo, lam = problem.life_exponents, problem.life_lambdas
        sdj = np.broadcast_to(sd, (S.size, len(joints)))
        tau = (c.m_out * sdd + c.c_out * sd ** 2 + c.g)[:, joints]
        g_tau = np.stack([(dm * sdd + dc * sd ** 2 + dg)[:, joints], (2.0 * c.c_out * sd)[:, joints],
                          c.m_out[:, joints]], -1)
        h_out = _state_hessian((d2m * sdd + d2c * sd ** 2 + d2g)[:, joints], (2.0 * dc * sd)[:, joints],
                               dm[:, joints], 2.0 * c.c_out[:, joints])
        r, r1, r2 = smoothed_abs(c.dq_ds[:, joints], self.reversal_eps)
        a = r / lam
        a1 = r1 * f2[:, joints] / lam
        a2 = (r1 * f3[:, joints] + r2 * f2[:, joints] ** 2) / lam
        w = a * sdj
        g_w = np.stack([a1 * sdj, a, np.zeros_like(a)], -1)
        h_w = np.zeros(w.shape + (3, 3))
        h_w[..., 0, 0], h_w[..., 0, 1], h_w[..., 1, 0] = a2 * sdj, a1, a1
        t_abs = np.abs(tau)
        u = t_abs ** expo
        u1 = expo * t_abs ** (expo - 1.0) * np.sign(tau)
        u2 = expo * (expo - 1.0) * t_abs ** (expo - 2.0)
        outer = lambda p, q: p[..., :, None] * q[..., None, :]  # noqa: E731
        return (u[..., None, None] * h_w + u1[..., None, None] * (outer(g_w, g_tau) + outer(g_tau, g_w))
                + (w * u2)[..., None, None] * outer(g_tau, g_tau) + (w * u1)[..., None, None] * h_out) * D

    def step_blocks(self, point_hessian: np.ndarray, quadrature: bool = False, points=None) -> np.ndarray:
        """Per-step 4x4 blocks sum_p L_p^T H_p L_p of per-point Hessians (n_points, r, r) w.r.t.
        the points' r = 3 states (S, V, A) or, with points = (step, maps) from kinematic_points,
        r = 4 (S, V, A, U)."""
        step, maps = points or ((self.q_step, self.q_maps) if quadrature else (self.step, self.maps))
        local = np.einsum("pri,prs,psj->pij", maps, point_hessian, maps)
        blocks = np.zeros((self.K, 4, 4))
        np.add.at(blocks, step, local)
        return blocks

    def chain(self, grad_point: np.ndarray, quadrature: bool = False) -> np.ndarray:
        """Gradients w.r.t. each point's (S, V, A), shape (n_points, ..., 3), to gradients w.r.t.
        x, shape (n_points, ..., n_x): each point depends on its step's (S_k, V_k, A_k, J_k) only."""
        step, maps = (self.q_step, self.q_maps) if quadrature else (self.step, self.maps)
        local = np.einsum("p...r,prc->p...c", grad_point, maps)   # (n_points, ..., 4)
        n_p = step.size
        flat = local.reshape(n_p, -1, 4)
        out = np.zeros((n_p, flat.shape[1], self.n_x))
        rows = np.arange(n_p)
        for c4 in range(4):  # within one point the four columns differ, so no index repeats
            out[rows, :, 4 * step + c4] += flat[:, :, c4]
        return out.reshape(grad_point.shape[:-1] + (self.n_x,))

    def chain_total(self, grad_point: np.ndarray, quadrature: bool = False) -> np.ndarray:
        """chain(grad_point).sum(axis=0) for (n_points, m, 3) gradients, shape (m, n_x), scattered
        straight into x's columns (chain's dense (n_points, m, n_x) array grows as K^2: 480 MB
        for the damage gradient at K = 1000)."""
        step, maps = (self.q_step, self.q_maps) if quadrature else (self.step, self.maps)
        local = np.einsum("pmr,prc->mpc", grad_point, maps)        # (m, n_points, 4)
        cols = (4 * step[:, None] + np.arange(4)).ravel()
        return np.stack([np.bincount(cols, weights=row.ravel(), minlength=self.n_x) for row in local])

    def chain_sparse(self, grad_point: np.ndarray, points=None) -> sp.csr_matrix:
        """Like chain for (n_points, n, r) gradients, as a sparse (n_points * n, n_x) matrix:
        each row has the 4 entries of its step (rows ordered point-major). points = (step, maps)
        as in step_blocks (default: the grid's points, r = 3)."""
        step, maps = points or (self.step, self.maps)
        local = np.einsum("pjr,prc->pjc", grad_point, maps)     # (n_points, n, 4)
        n_p, n = local.shape[:2]
        rows = np.repeat(np.arange(n_p * n), 4)
        cols = (4 * np.repeat(step, n)[:, None] + np.arange(4)).ravel()
        return sp.csr_matrix((local.ravel(), (rows, cols)), shape=(n_p * n, self.n_x))

    def damage(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(damage per life joint [s/h] in physical time, its gradient (n_life, n_x))."""
        pv = self.point_values(x, quadrature=True)
        w = self.q_weight * self.T0
        value = w @ pv.density
        grad = self.chain_total(pv.ddensity * w[:, None, None], quadrature=True)
        return value, grad

    def states_of(self, retiming: Retiming) -> np.ndarray:
        """x of a retiming on this grid: its knot states, jerks by differences of sdd."""
        T0 = self.T0
        s, sd, sdd = retiming.sample(np.arange(self.K + 1) * self.dt * T0)
        x = np.zeros(self.n_x)
        x[0::4], x[1::4], x[2::4] = s, sd * T0, sdd * T0 ** 2
        x[3::4] = np.diff(x[2::4])
        return x

    def retiming(self, x: np.ndarray) -> Retiming:
        """The paper's cubic reconstruction as a PPoly in physical time."""
        rows = self.step_vars(x)
        T0 = self.T0
        jerk = rows[:, 3] / self.dt / T0 ** 3
        coeffs = np.stack([jerk / 6, rows[:, 2] / 2 / T0 ** 2, rows[:, 1] / T0, rows[:, 0]])
        breaks = np.arange(self.K + 1) * self.dt * T0
        return Retiming(PPoly(coeffs, breaks))


def _state_hessian(tss, tsv, tsa, tvv) -> np.ndarray:
    """Symmetric 3 x 3 Hessians in (s, sd, sdd) from their ss, s-sd, s-sdd and sd-sd entries (the
    others are 0: every quantity here is linear in sdd and at most quadratic in sd), (..., 3, 3)."""
    z = np.zeros_like(tss)
    return np.stack([np.stack([tss, tsv, tsa], -1), np.stack([tsv, tvv, z], -1), np.stack([tsa, z, z], -1)], -2)


def _monomial_derivatives(sd: np.ndarray, sdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradients (6, n_points, 1, 3) and Hessians (6, n_points, 1, 3, 3) w.r.t. (sd, sdd, v) of
    torque_rate_monomials (v, sd sdd, sd^3, sd, sdd, sd^2), for sd, sdd (n_points, 1)."""
    zero, one = np.zeros_like(sd), np.ones_like(sd)
    gradients = np.stack([np.stack(row, axis=-1) for row in ((zero, zero, one), (sdd, sd, zero),
                                                             (3.0 * sd ** 2, zero, zero), (one, zero, zero),
                                                             (zero, one, zero), (2.0 * sd, zero, zero))])
    hessians = np.zeros((6,) + sd.shape + (3, 3))
    hessians[1, ..., 0, 1] = hessians[1, ..., 1, 0] = 1.0
    hessians[2, ..., 0, 0] = 6.0 * sd
    hessians[5, ..., 0, 0] = 2.0
    return gradients, hessians
