"""The outside peer: the time-grid NLP written in CasADi, exact Hessians, solved by IPOPT.

The same NLP as the SQP back-ends (problems/time_grid_nlp.py, for the worst life its epigraph form, which
an interior-point method needs since max_i D_i is not smooth; for the sum of lives its paper
form, objective -sum_i 1 / C_K,i / ref on the accumulated damages below, and no t): the same
scaled variables y = (x, t), the same
points (knots, `interior` points per step, points added by the dense check), the same
quadrature, bounds and linear rows, taken from one TimeGridNLP:
    minimise t
    s.t. E x = e;  D_i(x) / d_ref <= t;  path rows G x <= h;
         -1 <= tau_drv / tau_max <= 1 and +-f'(S) sd / speed_max <= 1 at every point,
         and where the robot has them -1 <= qdd / accel_max <= 1 at every point, and
         -1 <= qddd / jerk_max <= 1 and -1 <= (d tau_drv/dt) / torque_rate_max <= 1 at the jerk
         points (TimeGrid.kinematic_points), the torque rate without its Coulomb term, the
         coefficients of ProjectedDynamics.torque_rate_terms times torque_rate_monomials.
The speed limit |f'| sd <= max is written as its two smooth halves. The path-dependent
coefficients m(s), c(s), g(s), f'(s), f''(s), f^(3)(s) enter through one CasADi B-spline interpolant
(cubic, on the projected dynamics' 16001 nodes), and where the robot has torque-rate limits its
six rate coefficients through a second one (only then: it costs every point an evaluation), so
CasADi's AD gives exact first and second derivatives of that model; the per-point functions are
mapped over the points (Function.map). The Coulomb
term is piecewise constant in x (TimeGrid.coulomb_nm): it is a parameter, fixed at the start
of a solve and re-solved (warm) until the signs at the solution agree.

Refinement differs from the SQP's in one respect, and why: a breach the dense check finds
becomes a point pinned in s, not in time. The M-16iB path's torque has kinks in s (where the
original S-curve's jerk jumps and at the blend ends); a point fixed in time lets the next
solve slide the kink into another gap, and it did, round after round (m16ib-xz K = 20: the
worst ratio 1.027, 1.022, 1.025, 1.051, 1.018, ... over 8 rounds). A pinned point j has its
own variable theta_j in [0, dt] inside its step k_j with S_k(theta_j) = s_j, and the limits
at (s_j, V_k(theta_j), A_k(theta_j)); k_j follows the solution (re-solved when it moves).

Settings (why each, and what was tried instead: docs/solvers.md): MUMPS (the linear solver
that ships with CasADi's IPOPT), exact Hessian, tol 1e-8 with acceptable_tol 1e-6, IPOPT's
default mu_strategy "monotone", the MX graph not expanded to SX. The start (option `start`,
solvers/_start.py, shared with the SQPs) is the DP's timing by default, as for sqp-sparse, so
both sides of a comparison start from the same point; "original" is the paper's start. From
a start that is already near the optimum the barrier starts small (`mu_init`) and the start
is pushed only a little into the interior of its bounds (`bound_push`, `bound_frac`), so the
first iterations do not undo it. A re-solve after a refinement round or a Coulomb update is
warm: the last primal and dual values, mu_init = WARM_MU_INIT and smaller bound pushes still.
Its BLAS (the OpenBLAS bundled with CasADi, which MUMPS calls) runs on one thread
(single_blas_thread), so it never competes with other processes for the second core.

One CasADi model serves every solve whose points are the same: the Coulomb terms, the only
data that changes between Coulomb updates, are its parameter p. A model is rebuilt only when
its shape changes: a refinement round adds pinned points (new variables theta and rows) or
time points (the grid grows), or a pinned point's step moves (the step selecting a pinned
point's states is part of the sparsity pattern; as a parameter it made every pinned row, and
the Hessian block of its states, dense).
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..problems.problem import Problem, torque_rate_monomials
from ..problems.time_grid_nlp import TimeGridNLP
from ._sqp_refine import add_time_points, verified, worse
from ._start import STARTS, TIME_GRID_INTERIOR, StartedBackend
from .base import RawResult, Rule, SolverOptionError, Status

_IPOPT_STATUS = {
    "Solve_Succeeded": Status.OPTIMAL,
    "Solved_To_Acceptable_Level": Status.OPTIMAL_INACCURATE,
    "Maximum_Iterations_Exceeded": Status.MAX_ITER,
    "Maximum_CpuTime_Exceeded": Status.TIME_LIMIT,     # IPOPT's own max_cpu_time / max_wall_time
    "Maximum_WallTime_Exceeded": Status.TIME_LIMIT,
}
#: IPOPT's Infeasible_Problem_Detected is a point where it could not reduce the constraint
#: violation further: local, no proof that no timing exists (INFEASIBLE means proven), so it
#: is an ERROR that says so (seen: a segment whose original meets every limit).
LOCAL_INFEASIBILITY = "Infeasible_Problem_Detected"

#: At most this many solves with updated Coulomb signs (each warm-started from the last).
COULOMB_ROUNDS = 4

#: Nodes beyond each end of [0, 1] in the coefficient interpolant (see IpoptCasadi._interpolant).
EDGE_NODES = 3

#: The barrier parameter a warm re-solve starts from.
WARM_MU_INIT = 1e-6

#: The bound pushes of a warm re-solve (IPOPT's warm_start_*_push and *_frac).
WARM_BOUND_PUSH = 1e-9


@functools.cache
def single_blas_thread() -> int | None:
    """Load CasADi's IPOPT plugin and set the OpenBLAS that CasADi bundles for it (and MUMPS)
    to one thread; return its thread count, None where this CasADi build has no such library.
    The plugin loads that OpenBLAS when it is first asked for (ca.has_nlpsol), and OpenBLAS
    starts as many threads as cores unless OPENBLAS_NUM_THREADS was set before. A guard: the
    NLP's fronts are small, a second thread cannot shorten the solve, and on a shared machine
    a busy one would take the core from another process. openblas_set_num_threads is
    OpenBLAS's own run-time control, so this holds whatever the environment or the import
    order."""
    if not ca.has_nlpsol("ipopt"):
        return None
    found = sorted(Path(ca.__file__).parent.glob("libcasadi-tp-openblas.so*"))
    if not found:
        return None
    blas = ctypes.CDLL(str(found[0]))       # already loaded by the plugin: the same handle
    blas.openblas_set_num_threads(1)
    return int(blas.openblas_get_num_threads())


@functools.cache
def ipopt_version() -> str:
    """The version of the IPOPT library CasADi loads (IPOPT's C API GetIpoptVersion), or
    "unknown" where this CasADi build does not ship it as libipopt.so."""
    found = sorted(Path(ca.__file__).parent.glob("libipopt.so*")) if ca.has_nlpsol("ipopt") else []
    if not found:
        return "unknown"
    parts = [ctypes.c_int() for _ in range(3)]
    ctypes.CDLL(str(found[0])).GetIpoptVersion(*(ctypes.byref(p) for p in parts))
    return ".".join(str(p.value) for p in parts)


class _DeadlineCallback(ca.Callback):
    """IPOPT's iteration callback: it counts each iteration on the back-end's deadline
    (Deadline.tick, IPOPT's objective the note), so a long solve is heard from inside an IPOPT
    call and a TIME_LIMIT result says where it stopped, and asks IPOPT to stop (a nonzero
    return, IPOPT's User_Requested_Stop) once the deadline has passed. It reads the deadline of
    the solve under way, so the solvers built in setup need not be rebuilt for each solve. On
    every solve: its cost was within the noise of the peer's solve time (docs/solvers.md)."""

    def __init__(self, backend: IpoptCasadi, n_z: int, n_g: int, n_p: int):
        ca.Callback.__init__(self)
        self.sizes = {"f": 1, "x": n_z, "lam_x": n_z, "g": n_g, "lam_g": n_g, "lam_p": n_p}
        self.backend = backend
        self.construct("deadline", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        size = self.sizes.get(ca.nlpsol_out(i), 0)
        return ca.Sparsity.dense(size) if size else ca.Sparsity(0, 0)

    def eval(self, arg):
        deadline = self.backend.deadline
        deadline.tick(f"IPOPT iteration: objective {float(arg[ca.nlpsol_out().index('f')]):.6g}")
        return [1 if deadline.expired() else 0]


def _dm(matrix: sp.spmatrix) -> ca.DM:
    """A scipy.sparse matrix as a sparse CasADi DM."""
    m = sp.csc_matrix(matrix)
    return ca.DM(ca.Sparsity(m.shape[0], m.shape[1], m.indptr.tolist(), m.indices.tolist()), m.data.tolist())


class IpoptCasadi(StartedBackend):
    name = "ipopt"
    description = "CasADi + IPOPT on the time-grid NLP (epigraph form, exact Hessians, MUMPS)"
    transcription = "time grid"
    objectives = ("worst", "sum")
    default_options = {"interior": 3, "maxiter": 3000, "tol": 1e-8, "acceptable_tol": 1e-6,
                       "mu_strategy": "monotone", "mu_init": 1e-4, "bound_push": 1e-8, "bound_frac": 1e-8,
                       "feasibility_tol": 1e-6, "refine_rounds": 8, "ipopt": {}, "expand": False, "start": "dp"}
    option_rules = {"interior": TIME_GRID_INTERIOR, "maxiter": Rule("int", low=1), "tol": Rule("float", low=0),
                    "acceptable_tol": Rule("float", low=0),
                    "mu_strategy": Rule("str", choices=("monotone", "adaptive")),
                    "mu_init": Rule("float", above=0), "bound_push": Rule("float", above=0),
                    "bound_frac": Rule("float", above=0, high=0.5),     # IPOPT's own ranges
                    "feasibility_tol": Rule("float", low=0), "refine_rounds": Rule("int", low=0),
                    "ipopt": Rule("table", table_of="IPOPT options"), "expand": Rule("bool"),
                    "start": Rule("str", choices=STARTS)}

    @classmethod
    def availability(cls) -> tuple[bool, str]:
        if not ca.has_nlpsol("ipopt"):
            return False, "this CasADi build has no IPOPT plugin"
        single_blas_thread()
        return True, ""

    @classmethod
    def configuration(cls, options: dict) -> str:
        """One line naming the peer's settings under `options` (the defaults where absent), for
        the bench's tables: linear solver, barrier start, bound pushes, start, Hessian, BLAS
        threads, CasADi and IPOPT versions. Read from the IPOPT options a solve passes."""
        merged = {**cls.default_options, **options}
        cold, warm = cls._ipopt_options(merged, warm=False), cls._ipopt_options(merged, warm=True)
        threads = single_blas_thread()
        hessian = cold.get("hessian_approximation", "exact")
        return (f"CasADi {ca.__version__} + IPOPT {ipopt_version()}, {cold['linear_solver'].upper()}, "
                f"{hessian} Hessian{' (SX)' if merged['expand'] else ''}, mu_strategy {cold['mu_strategy']}, "
                f"mu_init {cold['mu_init']:g} (warm re-solves {warm['mu_init']:g}), bound_push "
                f"{cold['bound_push']:g}, bound_frac {cold['bound_frac']:g}, tol {cold['tol']:g}, "
                f"start {merged['start']}, BLAS threads {threads if threads is not None else 'not set'}")

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        if not isinstance(self.options["ipopt"], dict):
            raise SolverOptionError(f"option 'ipopt' must be a dict of IPOPT options, got {self.options['ipopt']!r}")
        single_blas_thread()
        form = "paper" if problem.objective == "sum" else "epigraph"
        self.nlp = TimeGridNLP(problem, K, self.options["interior"], form)
        self._coefficients = self._interpolant("coefficients", self._path_coefficients)
        self._rate_terms = (self._interpolant("torque_rate_terms", self._torque_rate_terms)
                            if problem.robot.has_torque_rate_limits else None)
        self._pinned_s = np.empty(0)
        self._last = None
        self._build(np.empty(0, dtype=int))
        self._solver(warm=False)

    # --- the model -------------------------------------------------------------------------
    def _interpolant(self, name: str, columns) -> ca.Function:
        """s -> columns(s) (an (n_s, k n) array) as a (k n,) cubic B-spline through the projected
        dynamics' nodes and EDGE_NODES more on either side that hold the end values (columns clip
        s to [0, 1], as the shared NLP does): CasADi's B-spline is 0 outside its grid, and a point
        at S = -5e-40, which the path rows' tolerance allows, lost its limit rows that way
        (clipping S with fmin/fmax instead broke IPOPT's step computation at S = 0 on m16ib-xz)."""
        inner = self.problem.dynamics.s_nodes
        h = inner[1] - inner[0]
        edge = h * np.arange(1, EDGE_NODES + 1)
        s = np.concatenate([-edge[::-1], inner, 1.0 + edge])
        return ca.interpolant(name, "bspline", [s], columns(s).ravel(order="C"))

    def _path_coefficients(self, s: np.ndarray) -> np.ndarray:
        """(m, c, g, f', f'', f^(3)) at s, (n_s, 6 n)."""
        c, path = self.problem.dynamics.at(s), self.problem.path
        return np.hstack([c.m_out, c.c_out, c.g, path.dq_ds(s), path.d2q_ds2(s), path.d3q_ds3(s)])

    def _torque_rate_terms(self, s: np.ndarray) -> np.ndarray:
        """ProjectedDynamics.torque_rate_terms at s, (n_s, 6 n)."""
        return np.hstack(list(self.problem.dynamics.torque_rate_terms(s)))

    def _point_functions(self) -> tuple[ca.Function, ca.Function, ca.Function]:
        """The limit rows at one point, (S, V, A, Coulomb up, Coulomb down) -> (4 n + 2 n_accel,),
        the jerk and torque-rate rows at one jerk point, (S, V, A, U) -> (2 n_jerk + 2 n_rate,),
        and the damage density per life joint at one point, (S, V, A) -> (L,) [1/h]."""
        problem, robot = self.problem, self.problem.robot
        n, T0, dt = robot.n_joints, self.nlp.grid.T0, self.nlp.grid.dt
        S, V, A, U = ca.SX.sym("S"), ca.SX.sym("V"), ca.SX.sym("A"), ca.SX.sym("U")
        coulomb_up, coulomb_lo = ca.SX.sym("cu", n), ca.SX.sym("cl", n)
        coef = self._coefficients(S)
        m, c, g, f1, f2, f3 = (coef[k * n:(k + 1) * n] for k in range(6))
        sd, sdd, v = V / T0, A / T0 ** 2, U / (dt * T0 ** 3)
        Ir, fv = ca.DM(robot.reflected_inertia_kgm2), ca.DM(robot.viscous_friction_nm_s_per_rad)
        base = (m + Ir * f1) * sdd + (c + Ir * f2) * sd ** 2 + g + fv * f1 * sd
        tau_max, speed_max = ca.DM(robot.torque_max_nm), ca.DM(robot.speed_max_rad_s)
        accel_joints = np.flatnonzero(np.isfinite(robot.accel_max_rad_s2)).tolist()
        jerk_joints = np.flatnonzero(np.isfinite(robot.jerk_max_rad_s3)).tolist()
        accel = (f2 * sd ** 2 + f1 * sdd)[accel_joints] / ca.DM(robot.accel_max_rad_s2[accel_joints])
        jerk = (f3 * sd ** 3 + 3.0 * f2 * sd * sdd + f1 * v)[jerk_joints] / ca.DM(robot.jerk_max_rad_s3[jerk_joints])
        rate = ca.SX(0, 1)
        if self._rate_terms is not None:
            rate_joints = np.flatnonzero(np.isfinite(robot.torque_rate_max_nm_s)).tolist()
            terms = self._rate_terms(S)
            rate = sum(terms[k * n:(k + 1) * n] * monomial
                       for k, monomial in enumerate(torque_rate_monomials(sd, sdd, v)))
            rate = rate[rate_joints] / ca.DM(robot.torque_rate_max_nm_s[rate_joints])
        limits = ca.vertcat((base + coulomb_up) / tau_max - 1.0, -(base + coulomb_lo) / tau_max - 1.0,
                            f1 * sd / speed_max - 1.0, -f1 * sd / speed_max - 1.0, accel - 1.0, -accel - 1.0)
        # |f'| smoothed at reversals as in the shared NLP (problems/time_grid.py, REVERSAL_SMOOTHING);
        # a joint that never moves (eps 0) keeps fabs, whose derivative at 0 is 0 (sqrt's is 0 / 0)
        life = zip(problem.life_joints, problem.life_exponents, problem.life_lambdas, self.nlp.grid.reversal_eps,
                   strict=True)
        density = ca.vertcat(*[(ca.sqrt(f1[j] ** 2 + float(eps) ** 2) if eps > 0 else ca.fabs(f1[j])) * sd
                               * ca.fabs(m[j] * sdd + c[j] * sd ** 2 + g[j]) ** float(exponent) / float(lam)
                               for j, exponent, lam, eps in life])
        return (ca.Function("limits", [S, V, A, coulomb_up, coulomb_lo], [limits]),
                ca.Function("rates", [S, V, A, U], [ca.vertcat(jerk - 1.0, -jerk - 1.0, rate - 1.0, -rate - 1.0)]),
                ca.Function("density", [S, V, A], [density]))

    def _state_map(self, step: np.ndarray, maps: np.ndarray) -> ca.DM:
        """(r n_points, n_x) sparse: the points' r states ((S, V, A) or (S, V, A, U) as maps has
        3 or 4 rows), point-major, from x."""
        n_p, r = step.size, maps.shape[1]
        rows = np.repeat(np.arange(r * n_p), 4)
        cols = (4 * np.repeat(step, r)[:, None] + np.arange(4)).ravel()
        return _dm(sp.csr_matrix((maps.ravel(), (rows, cols)), shape=(r * n_p, self.nlp.n_x)))

    def _build(self, pin_step: np.ndarray) -> None:
        """The CasADi NLP and its IPOPT solver for the grid's current points, in
        z = (x, t, C, theta) (no t for the sum of lives): C (L x (K + 1)) is the damage
        accumulated up to each knot, scaled by d_ref, the standard quadrature-state lifting
        (C_0 = 0, C_{k+1} = C_k + the step's quadrature, C_K <= t). Without it every D_i is a
        dense Jacobian row, and CasADi's colouring needs n_x directional derivatives per
        Jacobian. theta: the pinned points' offsets in their steps
        pin_step (constants: as a parameter, the step selection made every pinned row dense).
        The x and t parts are the shared NLP's. Parameters: the Coulomb terms."""
        nlp, grid = self.nlp, self.nlp.grid
        n, n_p, L, K = self.problem.robot.n_joints, grid.step.size, len(self.problem.life_joints), grid.K
        n_pin = self._pinned_s.size
        limits_fn, rates_fn, density_fn = self._point_functions()
        z = ca.MX.sym("z", nlp.n + L * (K + 1) + n_pin)
        x = z[:nlp.n_x]
        accumulated = ca.reshape(z[nlp.n:nlp.n + L * (K + 1)], L, K + 1)
        theta = z[nlp.n + L * (K + 1):].T
        n_all = n_p + n_pin
        coulomb = ca.MX.sym("coulomb", 2 * n * n_all)
        states = ca.reshape(ca.mtimes(self._state_map(grid.step, grid.maps), x), 3, n_p)
        rows = ca.reshape(x[:4 * K], 4, K)[:, pin_step.tolist()]   # (4, n_pin): (S, V, A, U) of the steps
        dt = grid.dt
        pin_S = rows[0, :] + rows[1, :] * theta + rows[2, :] * theta ** 2 / 2 + rows[3, :] * theta ** 3 / (6 * dt)
        pin_V = rows[1, :] + rows[2, :] * theta + rows[3, :] * theta ** 2 / (2 * dt)
        pin_A = rows[2, :] + rows[3, :] * theta / dt
        S_all = ca.horzcat(states[0, :], ca.DM(self._pinned_s).T)
        V_all, A_all = ca.horzcat(states[1, :], pin_V), ca.horzcat(states[2, :], pin_A)
        limits = limits_fn.map(n_all)(S_all, V_all, A_all, ca.reshape(coulomb[:n * n_all], n, n_all),
                                      ca.reshape(coulomb[n * n_all:], n, n_all))
        jerk_step, jerk_maps = grid.kinematic_points("jerk")     # the jerk and torque-rate rows' points
        n_jerk = jerk_step.size + n_pin
        jerk_states = ca.reshape(ca.mtimes(self._state_map(jerk_step, jerk_maps), x), 4, jerk_step.size)
        rates = rates_fn.map(n_jerk)(ca.horzcat(jerk_states[0, :], ca.DM(self._pinned_s).T),
                                     ca.horzcat(jerk_states[1, :], pin_V), ca.horzcat(jerk_states[2, :], pin_A),
                                     ca.horzcat(jerk_states[3, :], rows[3, :]))
        n_q = grid.q_step.size
        q_states = ca.reshape(ca.mtimes(self._state_map(grid.q_step, grid.q_maps), x), 3, n_q)
        density = density_fn.map(n_q)(q_states[0, :], q_states[1, :], q_states[2, :])  # (L, n_q)
        self._step_weights = sp.csr_matrix((grid.q_weight * grid.T0 / nlp.d_ref, (np.arange(n_q), grid.q_step)),
                                           shape=(n_q, K))
        step_damage = ca.mtimes(density, _dm(self._step_weights))                              # (L, K)
        if self.problem.objective == "sum":     # no t: minimise -sum_i 1 / d_i relative to the start's
            objective, epigraph_rows = -ca.sum1(1.0 / accumulated[:, K]) / nlp.sum_ref, ca.MX(0, 1)
        else:
            objective = z[nlp.n_x]
            epigraph_rows = accumulated[:, K] - objective
        g = ca.vertcat(ca.mtimes(_dm(nlp.E_x), x) - ca.DM(nlp.e),
                       ca.vec(accumulated[:, 1:] - accumulated[:, :-1] - step_damage),
                       (pin_S - ca.DM(self._pinned_s).T).T,
                       epigraph_rows, ca.mtimes(_dm(nlp.G), x) - ca.DM(nlp.h), ca.vec(limits), ca.vec(rates))
        n_eq = nlp.E_x.shape[0] + L * K + n_pin
        n_limits, n_rate_rows = limits.numel(), rates.numel()
        n_epigraph = epigraph_rows.numel()
        self._lbg = np.concatenate([np.zeros(n_eq), np.full(n_epigraph + nlp.G.shape[0] + n_limits + n_rate_rows,
                                                            -np.inf)])
        self._ubg = np.zeros(self._lbg.size)
        free = np.full(L * K, np.inf)
        self._lbz = np.concatenate([nlp.lb, np.zeros(L), -free, np.zeros(n_pin)])   # C_0 = 0; 0 <= theta <= dt
        self._ubz = np.concatenate([nlp.ub, np.zeros(L), free, np.full(n_pin, dt)])
        self._model = {"x": z, "f": objective, "g": g, "p": coulomb}
        self._solvers = {}
        # one per model, shared by its warm and cold solvers, and kept alive here as CasADi requires
        self._callback = _DeadlineCallback(self, self._lbz.size, self._lbg.size, coulomb.numel())
        self._built_for = (n_p, pin_step.copy())
        self._blocks = [nlp.E_x.shape[0] + L * K, n_pin, n_epigraph + nlp.G.shape[0], n_limits, n_rate_rows]  # of g

    @staticmethod
    def _ipopt_options(options: dict, warm: bool) -> dict:
        """The IPOPT options of a cold solve (from the start, barrier from mu_init) or a warm
        re-solve (from the last solution's primal and dual values, which needs no iteration
        where nothing changed); the `ipopt` option table overrides both."""
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": options["maxiter"], "tol": options["tol"],
                 "acceptable_tol": options["acceptable_tol"], "mu_strategy": options["mu_strategy"],
                 "linear_solver": "mumps", "mu_init": options["mu_init"], "bound_push": options["bound_push"],
                 "bound_frac": options["bound_frac"]}
        if warm:
            ipopt.update({"warm_start_init_point": "yes", "mu_init": WARM_MU_INIT, **{
                key: WARM_BOUND_PUSH for key in ("warm_start_bound_push", "warm_start_bound_frac",
                                                 "warm_start_slack_bound_push", "warm_start_slack_bound_frac",
                                                 "warm_start_mult_bound_push")}})
        return {**ipopt, **options["ipopt"]}

    def _solver(self, warm: bool) -> ca.Function:
        """IPOPT on the current model, cold or warm (_ipopt_options), each made once per model."""
        if warm not in self._solvers:
            options = {"expand": self.options["expand"], "print_time": False,
                       "ipopt": self._ipopt_options(self.options, warm), "iteration_callback": self._callback}
            self._solvers[warm] = ca.nlpsol("ipopt_time_grid", "ipopt", self._model, options)
        return self._solvers[warm]

    def _warm_multipliers(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The last solve's multipliers laid out for the current model: every block of g (and
        theta in z) only grew at its end when points were pinned, so the old values are each
        block's prefix and the new rows start at 0. None when the time points changed."""
        last = self._last
        if last is None or last["n_points"] != self._built_for[0]:
            return None
        lam_g = np.zeros(sum(self._blocks))
        new_start, old_start = np.cumsum([0] + self._blocks[:-1]), np.cumsum([0] + last["blocks"][:-1])
        for new0, old0, old_size in zip(new_start, old_start, last["blocks"], strict=False):
            lam_g[new0:new0 + old_size] = last["lam_g"][old0:old0 + old_size]
        lam_x = np.zeros(self._lbz.size)
        lam_x[:last["lam_x"].size] = last["lam_x"]
        return lam_x, lam_g

    def _pin(self, nlp: TimeGridNLP, x: np.ndarray, steps: np.ndarray, taus: np.ndarray) -> None:
        """Refinement: pin a point at the path parameter s of every limit breach (see the module's
        doc); where sd < 0 between points (s is not monotone there) add a point in time."""
        S, V, _ = nlp.grid._states(x, np.asarray(steps, dtype=int), nlp.grid._linear_maps(np.asarray(taus))).T
        backwards = V < 0.0
        self._pinned_s = np.concatenate([self._pinned_s, np.clip(S[~backwards], 0.0, 1.0)])
        if backwards.any():
            add_time_points(nlp, x, steps[backwards], taus[backwards])

    def _locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The step of every pinned s on the timing x and its offset theta in it (bisection on the
        step's cubic, which is non-decreasing where sd >= 0)."""
        grid = self.nlp.grid
        knots_s = x[0:grid.n_x:4]
        step = np.clip(np.searchsorted(knots_s, self._pinned_s, side="right") - 1, 0, grid.K - 1)
        rows = grid.step_vars(x)[step]
        lo, hi = np.zeros(step.size), np.full(step.size, grid.dt)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            below = (rows[:, 0] + rows[:, 1] * mid + rows[:, 2] * mid ** 2 / 2
                     + rows[:, 3] * mid ** 3 / (6 * grid.dt)) < self._pinned_s
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return step, 0.5 * (lo + hi)

    def _lifted(self, y: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """z = (x, t, C, theta) of y = (x, t) (or x): C accumulated from the shared NLP's density."""
        grid = self.nlp.grid
        density = grid.point_values(y[:self.nlp.n_x], quadrature=True).density      # (n_q, L)
        step_damage = (self._step_weights.T @ density).T                               # (L, K)
        accumulated = np.hstack([np.zeros((step_damage.shape[0], 1)), np.cumsum(step_damage, axis=1)])
        return np.concatenate([y, accumulated.T.ravel(), theta])  # C column-major, as ca.reshape reads

    def _coulomb(self, y: np.ndarray, pin_step: np.ndarray) -> np.ndarray:
        """The Coulomb terms at every point and pinned point (TimeGrid.coulomb_nm over both),
        point-major with joints fastest."""
        grid = self.nlp.grid
        S = np.concatenate([np.clip(grid.point_states(y[:self.nlp.n_x])[:, 0], 0.0, 1.0), self._pinned_s])
        up, lo = grid.coulomb_nm(self.problem.path.coulomb_sign(S), np.concatenate([grid.step, pin_step]))
        return np.concatenate([up.ravel(), lo.ravel()])

    # --- the solve -------------------------------------------------------------------------
    def _run(self, y0: np.ndarray, reference: tuple[float, float]) -> RawResult:
        """IPOPT from y0, re-solved while the Coulomb signs or the pinned points' steps change."""
        nlp = self.nlp
        y, nit = y0, 0
        step, theta = self._locate(y[:nlp.n_x])
        coulomb = self._coulomb(y, step)
        for _ in range(COULOMB_ROUNDS):
            if nlp.grid.step.size != self._built_for[0] or not np.array_equal(step, self._built_for[1]):
                self._build(step)
            bounds = {"p": coulomb, "lbx": self._lbz, "ubx": self._ubz, "lbg": self._lbg, "ubg": self._ubg}
            z0, multipliers, status = self._lifted(y, theta), self._warm_multipliers(), Status.ERROR
            attempts = ([(True, {"lam_x0": multipliers[0], "lam_g0": multipliers[1]})] if multipliers else []) \
                + [(False, {})]         # warm, and cold from the same start if that fails
            for warm, duals in attempts:
                self.deadline.check()
                solver = self._solver(warm)
                result = solver(x0=z0, **duals, **bounds)
                stats = solver.stats()
                if stats["return_status"] == "User_Requested_Stop":   # _DeadlineCallback
                    self.deadline.check()
                nit += int(stats["iter_count"])
                status = _IPOPT_STATUS.get(stats["return_status"], Status.ERROR)
                if status.success:
                    break
            y = np.asarray(result["x"]).ravel()[:nlp.n]
            if not status.success:
                break
            self._last = {"n_points": self._built_for[0], "blocks": list(self._blocks),
                          "lam_x": np.asarray(result["lam_x"]).ravel(), "lam_g": np.asarray(result["lam_g"]).ravel()}
            new_step, theta = self._locate(y[:nlp.n_x])
            new = self._coulomb(y, new_step)
            if np.array_equal(new, coulomb) and np.array_equal(new_step, step):
                break
            step, coulomb = new_step, new
        return self._judge(y, stats["return_status"], nit, reference)

    def _judge(self, y: np.ndarray, ipopt_status: str, nit: int, reference: tuple[float, float]) -> RawResult:
        """IPOPT's status, checked on the shared NLP's own constraint functions."""
        nlp = self.nlp
        status = _IPOPT_STATUS.get(ipopt_status, Status.ERROR)
        goal = nlp.goal(y)
        violation = nlp.violation(y)
        message = f"IPOPT: {ipopt_status} ({nit} iterations; max violation {violation:.1e})"
        x, extras = y[:nlp.n_x], {"ipopt_status": ipopt_status}
        if status.success and violation > max(self.options["feasibility_tol"], reference[1]):
            return RawResult(Status.ERROR, None, nit=nit, message=message + "; the result breaks the limits",
                             extras=extras, x=x)
        if status.success and worse(goal, reference[0]):
            return RawResult(Status.ERROR, None, nit=nit, message=message + "; worse than the start", extras=extras,
                             x=x)
        if ipopt_status == LOCAL_INFEASIBILITY:
            message += ("; a point of local infeasibility, not a proof that no timing meets the limits: "
                        "try another start or back-end (convex)")
        if not status.success:
            return RawResult(status, None, nit=nit, message=message, extras=extras, x=x,
                             last_retiming=nlp.grid.retiming(x))
        return RawResult(status, nlp.grid.retiming(x), objective=nlp.reported(goal), nit=nit,
                         message=message, extras=extras, x=x)

    def _solve_from(self, y0: np.ndarray) -> RawResult:
        """verified IPOPT from y0, on the grid's own points: an earlier solve's pins and time
        points are dropped and its multipliers not reused."""
        self.nlp.drop_added_points()
        self._pinned_s, self._last = np.empty(0), None
        return verified(self.nlp, y0, self._run, self.options["refine_rounds"], self._pin)
