"""The SQP back-ends' Hessian helpers: the one-step 4 x 4 blocks (TimeGridNLP.lagrangian_blocks)
made positive definite, and assembled into the sparse block-diagonal Hessian of the QP."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..problems.time_grid_nlp import TimeGridNLP


def positive_definite(blocks: np.ndarray, floor: float) -> np.ndarray:
    """Each symmetric block with its eigenvalues raised to at least `floor`."""
    vals, vecs = np.linalg.eigh(0.5 * (blocks + np.swapaxes(blocks, 1, 2)))
    return np.einsum("kij,kj,klj->kil", vecs, np.maximum(vals, floor), vecs)


def block_diagonal(nlp: TimeGridNLP, blocks: np.ndarray, floor: float) -> sp.csc_matrix:
    """The sparse Hessian: the step blocks on x, a small floor on the final knot (and t)."""
    K = blocks.shape[0]
    first = 4 * np.arange(K)[:, None, None]
    rows = np.broadcast_to(first + np.arange(4)[None, :, None], blocks.shape).ravel()
    cols = np.broadcast_to(first + np.arange(4)[None, None, :], blocks.shape).ravel()
    tail = np.arange(4 * K, nlp.n)
    return sp.csc_matrix((np.concatenate([blocks.ravel(), np.full(tail.size, floor)]),
                          (np.concatenate([rows, tail]), np.concatenate([cols, tail]))), shape=(nlp.n, nlp.n))
