"""pytest-benchmark timing of sqp-sparse's QP (solvers/_sqp._solve_qp_rows, every row kept) on
m16ib-xz at its first iterate, by each QP solver that solves it reliably to 1e-8 (Clarabel,
PIQP; OSQP, ProxQP, QPALM and HiGHS took orders of magnitude longer or stopped short on these
QPs). No speed is asserted."""

import numpy as np
import pytest

from pathlife.problems import load_problem
from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers._qp_solvers import QP_SOLVERS
from pathlife.solvers._sqp_hessian import block_diagonal, positive_definite
from pathlife.solvers._sqp_qp import _solve_qp_rows
from pathlife.solvers.sqp_sparse import HESSIAN_FLOOR

K = 200


@pytest.fixture(scope="module")
def xz_qp():
    nlp = TimeGridNLP(load_problem("m16ib-xz"), K, 3, "epigraph")
    y = nlp.start()
    damages = nlp.damages(y)
    _, g, worst = nlp.objective(y, damages)
    c, J = nlp.inequalities(y, damages)
    blocks = positive_definite(nlp.lagrangian_blocks(y, np.zeros(c.size), worst), HESSIAN_FLOOR)
    return nlp, y, block_diagonal(nlp, blocks, HESSIAN_FLOOR), g, c, J


@pytest.mark.benchmark(group="qp")
@pytest.mark.parametrize("name", [name for name in ("clarabel", "piqp") if name in QP_SOLVERS])
def test_sqp_qp_m16ib_xz(benchmark, xz_qp, name):
    nlp, y, H, g, c, J = xz_qp
    qp = benchmark.pedantic(_solve_qp_rows, args=(nlp, y, H, g, c, J, 1.0, 10.0, np.arange(c.size), name),
                            rounds=3, iterations=1)
    assert qp.step is not None, qp.status
