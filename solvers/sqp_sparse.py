"""The paper's method: SQP with the sparse Hessian of subproblem (13).

At every iteration the worst joint i (eq. 12) is fixed, the Lagrangian splits into K one-step
Lagrangians, and the Hessian is K blocks of 4 x 4 (one per step's (s, sd, sdd, v)), computed
analytically (TimeGrid.limit_hessians and density_hessians) and each made positive definite by
raising its eigenvalues to a floor, then scaled towards the exact curvature along the last step
(_CurvatureScaled: the convexified blocks overstate it where the Lagrangian is indefinite).
The QP is solved from scipy.sparse matrices by Clarabel, or by the QP solver the option
`qp_solver` names (solvers/_qp_solvers.py: PIQP, ProxQP, OSQP, QPALM, HiGHS through qpsolvers,
where installed).
`form="epigraph"` replaces the fixed worst joint by t >= D_i for all joints (no switching of i
between iterations; the damage rows' multipliers weight the Hessian blocks). It is the default
for the worst life (`form="auto"`): where two joints' lives nearly tie at the optimum the paper
form's worst joint flips between them at almost every iteration, each flip a new objective, and
the loop ran into its iteration limit (a UR10 move through a via point, issue 18), while on the
embedded cases both forms reach the same lives. It starts from the
DP's timing on a coarse s grid by default (`start="dp"`, solvers/_start.py); `start="original"`
is the paper's start.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..problems.problem import Problem
from ._qp_solvers import QP_SOLVER_NAMES, installed_qp_solver
from ._sqp_backend import Hessian, SQPBackend
from ._sqp_hessian import block_diagonal, positive_definite
from ._start import TIME_GRID_SQP_RULES
from .base import RawResult, Rule

#: The eigenvalue floor of the blocks. At a rest end of the path f' = f'' = 0, so the first
#: and last steps' path accelerations and jerks move almost no torque and the Hessian reduced
#: to the dynamics' null space has eigenvalues near 0 along them. A floor above those sets
#: the step length there and bounds the stationarity probe's predicted decrease with it, and
#: the loop stops short of the optimum; the floor must stay below them (docs/sqp.md).
HESSIAN_FLOOR = 1e-10
#: The least share of the convexified blocks' curvature the QP keeps (_CurvatureScaled). Lower
#: shares converged faster on the real arms' moves but led a coarse m16ib-xz grid to a worse
#: local optimum (docs/sqp.md).
CURVATURE_SCALE_MIN = 0.3


class SparseSQP(SQPBackend):
    name = "sqp-sparse"
    description = "the paper's SQP: K blocks of 4x4 Hessians (eq. 13), QP by Clarabel from scipy.sparse"
    default_options = {"interior": 3, "form": "auto", "maxiter": 300, "tol_step": 1e-6,
                       "tol_violation": 1e-7, "tol_objective": 1e-6, "hessian_floor": HESSIAN_FLOOR, "refine_rounds": 8,
                       "rest_restarts": 3, "start": "dp", "qp_solver": "clarabel"}
    option_rules = {**TIME_GRID_SQP_RULES, "hessian_floor": Rule("float", low=0),
                    "qp_solver": Rule("str", choices=QP_SOLVER_NAMES)}

    def __init__(self, problem: Problem, K: int, **options):
        super().__init__(problem, K, **options)
        self.loop = replace(self.loop, qp_solver=installed_qp_solver(self.options["qp_solver"]))

    def _hessian_for(self, y0: np.ndarray) -> Hessian:
        return _CurvatureScaled(self.nlp, self.options["hessian_floor"])

    def _run(self, hessian: _CurvatureScaled, y: np.ndarray, reference: tuple[float, float]) -> RawResult:
        """One SQP run (after a refinement round or a rest restart too): its first Hessian is
        the paper's, its scale measured only along that run's own moves."""
        hessian.restart()
        return super()._run(hessian, y, reference)


class _CurvatureScaled:
    """The paper's Hessian, the one-step blocks B_k at y each made positive definite (P_k),
    scaled by how much that overstates the curvature along the last move d = y - y_prev:

        H = sigma P,  sigma = clip(sum_k d_k^T B_k d_k / sum_k d_k^T P_k d_k, CURVATURE_SCALE_MIN, 1).

    Where the Lagrangian is indefinite (the UR10 moves, docs/sqp.md), P's curvature along every
    step was far above the true one, so each QP step fell short of the model's own optimum along
    it and the loop converged linearly, to its iteration limit where convex and IPOPT converge.
    sigma is the exact curvature along d over the convexified one (a ratio of quadratic forms
    of the exact and the convexified blocks at y), so no extra evaluation;
    where the blocks are convex it is 1 and H is the paper's. Kept between calls at the same y
    (the stationarity probe asks again there); `restart` forgets the last point."""

    def __init__(self, nlp, floor: float):
        self.nlp, self.floor = nlp, floor
        self.restart()

    def restart(self) -> None:
        """The next call gives the paper's blocks, unscaled (a new SQP run)."""
        self._y, self._scale = None, 1.0

    def __call__(self, y: np.ndarray, mu: np.ndarray, worst: int):
        raw = self.nlp.lagrangian_blocks(y, mu, worst)
        convex = positive_definite(raw, self.floor)
        if self._y is not None and not np.array_equal(y, self._y):
            K = self.nlp.grid.K
            d = (y - self._y)[:4 * K].reshape(K, 4)
            along = np.einsum("ki,kij,kj->", d, convex, d)
            if along > 0.0:
                self._scale = float(np.clip(np.einsum("ki,kij,kj->", d, raw, d) / along, CURVATURE_SCALE_MIN, 1.0))
        self._y = y.copy()
        return block_diagonal(self.nlp, self._scale * convex, self._scale * self.floor)
