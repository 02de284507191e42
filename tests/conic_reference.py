"""The convex back-end's conic model stated in cvxpy (ConicModel.as_cvxpy), solved as the
reference the direct assembly is held to: by Clarabel through cvxpy with the back-end's own
tries of settings (solvers/_conic.py, TRIES), the first that ends optimal. cvxpy's SOC tower
for |tau|^(10/3) is as badly scaled as the direct model, and one setting that ends inaccurate
on it says nothing about the model."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pathlife.solvers import Status
from pathlife.solvers._conic import TRIES


def solve_statement(statement) -> str:
    """Solve the cvxpy Problem `statement` in place; its final status."""
    with warnings.catch_warnings():  # 10/3 is rational: cvxpy's SOC tower is exact
        warnings.filterwarnings("ignore", message="Power atom with exponent")
        for settings in TRIES:
            # no warm start: cvxpy would lay each try's settings over the cached solver's last ones
            statement.solve(solver="CLARABEL", warm_start=False, **settings)
            if statement.status == "optimal":
                break
    return statement.status


def assert_direct_model_meets_cvxpy(backend) -> None:
    """The model `backend` (a ConvexClarabel) assembles for Clarabel and the same model stated in
    cvxpy have the same optimum: objective within 1e-6 relative, b within 1e-4 of its largest
    value (where the optimum is flat b is not unique to more)."""
    model = backend.conic_model()
    direct = model.solve(backend._settings)
    statement, beta, _, _, _ = model.as_cvxpy()
    assert direct.status is Status.OPTIMAL and solve_statement(statement) == "optimal"
    assert direct.objective == pytest.approx(statement.value, rel=1e-6)
    assert np.abs(direct.beta - beta.value).max() <= 1e-4 * np.abs(beta.value).max()
