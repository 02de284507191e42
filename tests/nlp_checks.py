"""Finite-difference checks of the time-grid NLP, written once for every kind of limit row, and
the SQP's first QP data at the NLP's start."""

from __future__ import annotations

import numpy as np

from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers._sqp_hessian import block_diagonal, positive_definite


def assert_lagrangian_blocks_match(nlp: TimeGridNLP, y: np.ndarray, mu: np.ndarray, h: float = 1e-6) -> None:
    """The one-step Hessian blocks of mu . c (lagrangian_blocks at mu less at 0, which leaves the
    damage's) equal central differences of J(y)^T mu, and are not all zero."""
    zero = np.zeros(mu.size)
    blocks = nlp.lagrangian_blocks(y, mu, 0) - nlp.lagrangian_blocks(y, zero, 0)
    analytic = np.zeros((nlp.n, nlp.n))
    for k in range(nlp.grid.K):
        analytic[4 * k:4 * k + 4, 4 * k:4 * k + 4] = blocks[k]
    numeric = np.array([(nlp.inequalities(y + h * e)[1].T @ mu - nlp.inequalities(y - h * e)[1].T @ mu) / (2 * h)
                        for e in np.eye(nlp.n)]).T
    assert np.abs(analytic).max() > 0
    assert np.allclose(numeric, analytic, rtol=1e-4, atol=1e-5 * np.abs(analytic).max())


def first_qp_data(nlp: TimeGridNLP, floor: float = 1e-6):
    """(y, H, g, c, J) of the SQP's first QP at the NLP's start: the blocks at zero multipliers
    made positive definite with `floor`."""
    y = nlp.start()
    damages = nlp.damages(y)
    _, g, worst = nlp.objective(y, damages)
    c, J = nlp.inequalities(y, damages)
    H = block_diagonal(nlp, positive_definite(nlp.lagrangian_blocks(y, np.zeros(c.size), worst), floor), floor)
    return y, H, g, c, J
