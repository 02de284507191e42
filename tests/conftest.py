import numpy as np
import pytest

from pathlife.models import RobotModel
from pathlife.problems import load_problem


@pytest.fixture(scope="session")
def m16ib() -> RobotModel:
    return RobotModel.m16ib()


@pytest.fixture(scope="session")
def xz():
    """The paper's case study on the M-16iB (built once per test session)."""
    return load_problem("m16ib-xz")


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)
