import math

import numpy as np
import pytest

from pathlife.models import ModelError, Reducer, life_h
from pathlife.models.reducer import RATED_SPEED_RAD_S


def test_rated_point_gives_rated_life():
    """Constant T0 at 15 rpm for a reducer rated L0 = 6000 h at (15 rpm, T0) lasts 6000 h."""
    reducer = Reducer.from_rating(rated_torque_nm=980.0)
    t = np.linspace(0.0, 10.0, 1001)
    damage = reducer.damage(t, np.full_like(t, math.pi / 2), np.full_like(t, 980.0))
    assert life_h(10.0, damage) == pytest.approx(6000.0, rel=1e-12)
    assert RATED_SPEED_RAD_S == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("life_lambda, rated_torque_nm", [(8.811e13, 980.0), (1.211e14, 1078.0), (1.127e12, 265.0)])
def test_paper_lambdas_are_rv_ratings(life_lambda, rated_torque_nm):
    """The paper's Table I lambdas are 6000 h * (pi/2 rad/s) * T0^(10/3) for RV-class T0."""
    assert Reducer(life_lambda).rated_torque_nm() == pytest.approx(rated_torque_nm, rel=2e-4)


def test_life_scales_with_torque_power_and_speed():
    reducer = Reducer(1e12)
    t = np.linspace(0.0, 1.0, 11)
    base = reducer.damage(t, np.ones_like(t), np.full_like(t, 100.0))
    assert reducer.damage(t, np.ones_like(t), np.full_like(t, 200.0)) == pytest.approx(base * 2 ** (10 / 3))
    assert reducer.damage(t, np.full_like(t, -3.0), np.full_like(t, -100.0)) == pytest.approx(3 * base)


def test_no_motion_means_infinite_life():
    reducer = Reducer(1e12)
    t = np.linspace(0.0, 1.0, 11)
    assert life_h(1.0, reducer.damage(t, np.zeros_like(t), np.full_like(t, 500.0))) == math.inf


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_lambda_is_refused(bad):
    with pytest.raises(ModelError, match="life_lambda"):
        Reducer(bad)
