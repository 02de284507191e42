import pytest

from pathlife.models import ProblemError
from pathlife.solvers import (SOLVERS, SolverNotFound, SolverOptionError, Status, available_solvers,
                              solve)


def test_registry_lists_the_convex_reference():
    assert "convex" in SOLVERS and "convex" in available_solvers()
    for name, cls in SOLVERS.items():
        assert cls.name == name and cls.description and cls.transcription in ("s grid", "time grid")


def test_unknown_solver_names_the_registry(xz):
    with pytest.raises(SolverNotFound, match="unknown solver 'magic'.*convex"):
        solve(xz, "magic")


def test_unknown_option_is_refused_with_the_valid_ones(xz):
    with pytest.raises(SolverOptionError, match=r"no option\(s\) \['tolerance'\].*interior"):
        solve(xz, "convex", K=10, tolerance=1e-3)


@pytest.mark.parametrize("K", [1, 0, 2.5])
def test_bad_grid_size_is_refused(xz, K):
    with pytest.raises(ProblemError, match="K >= 2"):
        solve(xz, "convex", K=K)


def test_status_vocabulary():
    assert Status.OPTIMAL.success and Status.OPTIMAL_INACCURATE.success
    assert not any(s.success for s in (Status.INFEASIBLE, Status.MAX_ITER, Status.ERROR))


@pytest.mark.parametrize("solver", sorted(name for name, backend in SOLVERS.items() if "sum" not in backend.objectives))
def test_an_objective_a_back_end_does_not_optimise_is_refused(xz, solver):
    """The s-grid back-ends do not optimise the sum of lives (the convex one cannot: it is not
    concave; the DP's stage costs add damages, not lives): each says so instead of optimising the
    worst life under that name, and names the back-ends that do."""
    with pytest.raises(SolverOptionError, match=f"solver '{solver}' optimises objective 'worst' only, not 'sum'.*sqp-sparse"):
        solve(xz.replace(objective="sum"), solver, K=10)


def test_the_s_grid_back_ends_are_the_ones_without_the_sum():
    assert sorted(name for name, backend in SOLVERS.items() if "sum" not in backend.objectives) == ["convex", "dp"]
