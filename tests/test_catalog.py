import numpy as np
import pytest

from pathlife.models import ProblemError
from pathlife.problems import available_problems, evaluate, load_problem


def test_m16ib_xz_original_is_loaded_as_the_issue_asks(xz):
    """Peak drive-torque ratio over J1-J3 in 0.85 +- 0.05 and no joint above 0.95."""
    e = evaluate(xz, xz.original_retiming())
    assert e.feasible
    assert max(e.max_torque_ratio[:3]) == pytest.approx(0.85, abs=0.05)
    assert max(e.max_torque_ratio) <= 0.95 and max(e.max_speed_ratio) <= 0.95
    assert e.worst_joint == "J3"  # as in the paper's Table II


def test_m16ib_xz_path_is_rest_to_rest(xz):
    assert xz.path.starts_at_rest and xz.path.ends_at_rest
    assert np.abs(xz.path.dq_ds(np.array([0.0, 1.0]))).max() < 1e-9


def test_catalog_lists_and_refuses_unknown_names():
    assert "m16ib-xz" in available_problems()
    with pytest.raises(ProblemError, match="unknown problem 'nope'.*m16ib-xz"):
        load_problem("nope")


def test_load_problem_applies_changes(xz):
    p = load_problem("m16ib-xz", objective="sum")
    assert p.objective == "sum" and p.path is xz.path
