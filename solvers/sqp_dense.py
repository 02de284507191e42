"""The "standard SQP" of the paper's Table III: the shared SQP loop with a dense quasi-Newton
Hessian, as in textbook and fmincon SQP.

The Hessian of the Lagrangian is one dense n x n matrix (n = 4K + 3) kept by damped BFGS
(Powell's damping keeps it positive definite: Nocedal & Wright, Procedure 18.2):
    s = y_new - y_old,  r = grad L(y_new, mu) - grad L(y_old, mu),  grad L = grad f + J^T mu
    if s.r < 0.2 s.B s:  r <- theta r + (1 - theta) B s,  theta = 0.8 s.B s / (s.B s - s.r)
    B <- B - (B s)(B s)^T / s.B s + r r^T / s.r
starting from the exact Hessian at the start (the paper's blocks, made positive definite, as
one dense matrix), and reset to r.r / s.r times I if rounding ever costs it definiteness.
Started from B = I instead (fmincon's choice) it stops at a worse KKT point of the
non-convex NLP than the sparse SQP and IPOPT reach on the same grid.
A quasi-Newton B can be large in directions it has not explored, so a small QP step does not
mean stationarity here: the loop stops only on the settled objective and the probe QP
(LoopOptions.stop_on_step_alone = False). The QP is the shared elastic QP with this dense matrix, solved by
Clarabel, so its factorisation is dense too: the cost grows like n^3, which is the point of
the comparison against the paper's K blocks of 4 x 4 (sqp_sparse.py).
"""

from __future__ import annotations

import numpy as np

from ..problems.time_grid_nlp import TimeGridNLP
from ._sqp_backend import Hessian, SQPBackend
from ._sqp_hessian import block_diagonal, positive_definite
from ._start import TIME_GRID_SQP_RULES

#: Eigenvalue floor of the start Hessian's blocks; after the first step the damped BFGS update,
#: not this floor, sets the curvature.
HESSIAN_FLOOR = 1e-6


class DampedBFGS:
    """The dense Hessian approximation, updated at every call with the step since the last one."""

    def __init__(self, nlp: TimeGridNLP, B0: np.ndarray | None = None):
        self.nlp = nlp
        self.B = np.eye(nlp.n) if B0 is None else np.array(B0, dtype=float)
        self._scale_first = B0 is None
        self._last = None     # (y, objective gradients of every joint, J) at the previous call
        self.updates = 0
        self.resets = 0

    def _objective_gradient(self, damage_grad: np.ndarray, worst: int) -> np.ndarray:
        if self.nlp.form == "paper":
            return damage_grad[worst]
        g = np.zeros(self.nlp.n)
        g[-1] = 1.0
        return g

    def __call__(self, y: np.ndarray, mu: np.ndarray, worst: int) -> np.ndarray:
        damages = self.nlp.damages(y)
        _, J = self.nlp.inequalities(y, damages)
        if self._last is not None and self._last[2].shape == J.shape:
            y_old, grad_old, J_old = self._last
            s = y - y_old
            r = (self._objective_gradient(damages[1], worst) - self._objective_gradient(grad_old, worst)
                 + (J - J_old).T @ mu)
            self._update(s, r)
        self._last = (y.copy(), damages[1], J)
        return self.B

    def _update(self, s: np.ndarray, r: np.ndarray) -> None:
        if not np.any(s):
            return
        if self.updates == 0 and self._scale_first and s @ r > 0:
            self.B = np.eye(s.size) * (r @ r) / (s @ r)
        Bs = self.B @ s
        sBs = float(s @ Bs)
        sr = float(s @ r)
        if sr < 0.2 * sBs:
            theta = 0.8 * sBs / (sBs - sr)
            r = theta * r + (1.0 - theta) * Bs
            sr = float(s @ r)
        B = self.B - np.outer(Bs, Bs) / sBs + np.outer(r, r) / sr
        B = 0.5 * (B + B.T)
        try:                      # rounding can still cost definiteness when B is ill-conditioned
            np.linalg.cholesky(B)
        except np.linalg.LinAlgError:
            B = np.eye(s.size) * (r @ r) / sr
            self.resets += 1
        self.B = B
        self.updates += 1


class DenseSQP(SQPBackend):
    name = "sqp-dense"
    description = "standard SQP: one dense damped-BFGS Hessian (4K x 4K), dense QP by Clarabel"
    default_options = {"interior": 3, "form": "paper", "maxiter": 500, "tol_step": 1e-6,
                       "tol_violation": 1e-7, "tol_objective": 1e-9, "refine_rounds": 4,
                       "rest_restarts": 3, "start": "original"}
    option_rules = TIME_GRID_SQP_RULES

    stop_on_step_alone = False

    def _hessian_for(self, y0: np.ndarray) -> Hessian:
        """A damped BFGS from the exact Hessian at y0 (its blocks made positive definite)."""
        worst = self.nlp.objective(y0)[2]
        blocks = positive_definite(self.nlp.lagrangian_blocks(y0, np.zeros(self.nlp.inequalities(y0)[0].size), worst),
                                   HESSIAN_FLOOR)
        return DampedBFGS(self.nlp, block_diagonal(self.nlp, blocks, HESSIAN_FLOOR).toarray())

    def _diagnostics(self, hessian: DampedBFGS) -> dict:
        return {"bfgs_updates": hessian.updates, "bfgs_resets": hessian.resets}
