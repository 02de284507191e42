"""The paper's method: SQP with the sparse Hessian of subproblem (13).

At every iteration the worst joint i (eq. 12) is fixed, the Lagrangian splits into K one-step
Lagrangians, and the Hessian is K blocks of 4 x 4 (one per step's (s, sd, sdd, v)), computed
analytically (TimeGrid.limit_hessians and density_hessians) and each made positive definite by
raising its eigenvalues to a floor. The QP is solved from scipy.sparse matrices by Clarabel, or by the QP
solver the option `qp_solver` names (solvers/_qp_solvers.py: PIQP, ProxQP, OSQP, QPALM, HiGHS
through qpsolvers, where installed).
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
from .base import Rule

#: The eigenvalue floor of the blocks. At a rest end of the path f' = f'' = 0, so the first
#: and last steps' path accelerations and jerks move almost no torque and the Hessian reduced
#: to the dynamics' null space has eigenvalues near 0 along them. A floor above those sets
#: the step length there and bounds the stationarity probe's predicted decrease with it, and
#: the loop stops short of the optimum; the floor must stay below them (docs/sqp.md).
HESSIAN_FLOOR = 1e-10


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
        return self._blocks

    def _blocks(self, y: np.ndarray, mu: np.ndarray, worst: int):
        """The paper's Hessian: the one-step blocks at y, each made positive definite."""
        floor = self.options["hessian_floor"]
        return block_diagonal(self.nlp, positive_definite(self.nlp.lagrangian_blocks(y, mu, worst), floor), floor)
