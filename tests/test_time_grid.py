"""The time-grid transcription: exact discretisation, gradients against finite differences."""

import numpy as np
import pytest

from pathlife.models import ProblemError
from pathlife.problems import evaluate
from pathlife.problems.time_grid import TimeGrid, smoothed_abs


def _inside_point(grid, rng):
    """A perturbed start whose points all stay inside s in (0, 1), at least 1e-3 from either end
    (the splines are clipped outside, where their slopes are not the clipped values'): the
    start's states mapped to s in [0.02, 0.92] (S = 0.02 + 0.9 S0, V, A and U scaled alike),
    then perturbed."""
    x = grid.initial_guess()
    x[0::4] = 0.02 + 0.9 * x[0::4]
    x[1::4] *= 0.9 * (1.0 + rng.normal(0, 0.05, x[1::4].size))
    x[2::4] = 0.9 * x[2::4] + rng.normal(0, 0.05, x[2::4].size)
    x[3::4] = 0.9 * x[3::4] + rng.normal(0, 0.05, x[3::4].size)
    for quadrature in (False, True):
        S = _states(grid, x, quadrature)[:, 0]
        assert S.min() > 1e-3 and S.max() < 1.0 - 1e-3
    return x


def _states(grid, x, quadrature=False):
    step, maps = (grid.q_step, grid.q_maps) if quadrature else (grid.step, grid.maps)
    return np.einsum("prc,pc->pr", maps, grid.step_vars(x)[step])


@pytest.mark.parametrize("interior", [0, 3])
def test_gradients_match_finite_differences(planar, rng, interior):
    grid = TimeGrid(planar, 6, interior)
    x = _inside_point(grid, rng)
    pv = grid.point_values(x)
    jac_tau, jac_speed = grid.chain(pv.dtau), grid.chain(pv.dspeed)
    _, jac_damage = grid.damage(x)
    h = 1e-6
    for i in range(grid.n_x):
        e = np.zeros(grid.n_x)
        e[i] = h
        up, down = grid.point_values(x + e), grid.point_values(x - e)
        same_sign = np.all(up.tau_up - up.tau_lo == down.tau_up - down.tau_lo, axis=1)  # no Coulomb flip
        fd_tau = (up.tau_up - down.tau_up) / (2 * h)
        assert np.allclose(fd_tau[same_sign], jac_tau[same_sign, :, i], rtol=1e-5, atol=1e-4 * np.abs(jac_tau).max())
        fd_speed = (up.speed - down.speed) / (2 * h)
        assert np.allclose(fd_speed[same_sign], jac_speed[same_sign, :, i], rtol=1e-5, atol=1e-7)
        fd_damage = (grid.damage(x + e)[0] - grid.damage(x - e)[0]) / (2 * h)
        assert np.allclose(fd_damage, jac_damage[:, i], rtol=1e-4, atol=1e-6 * np.abs(jac_damage).max())


def test_the_discretisation_is_exact(planar):
    """Knots produced by z_{k+1} = A z_k + B v_k lie on the cubic reconstruction."""
    grid = TimeGrid(planar, 5, 1)
    E, e = grid.dynamics()
    x = np.zeros(grid.n_x)
    x[1], x[2] = 0.7, 0.3
    x[3::4] = np.linspace(0.4, -0.8, grid.K)
    for k in range(grid.K):  # roll the dynamics forward (U = jerk * dt)
        S, V, A, U = x[4 * k:4 * k + 4]
        dt = grid.dt
        x[4 * k + 4:4 * k + 7] = [S + V * dt + A * dt**2 / 2 + U * dt**2 / 6, V + A * dt + U * dt / 2, A + U]
    assert np.abs((E @ x - e)[:-2]).max() < 1e-12
    retiming = grid.retiming(x)
    s, sd, sdd = retiming.sample(np.arange(grid.K + 1) * grid.dt * grid.T0)
    assert s == pytest.approx(x[0::4], abs=1e-12)
    assert sd * grid.T0 == pytest.approx(x[1::4], abs=1e-12)


def test_original_timing_is_the_start_and_reproduces_the_original(planar):
    grid = TimeGrid(planar, 20, 3)
    x = grid.initial_guess()
    E, e = grid.dynamics()
    assert np.abs(E @ x - e).max() < 1e-12
    ev = evaluate(planar, grid.retiming(x))
    original = evaluate(planar, planar.original_retiming())
    assert ev.worst_life_kh == pytest.approx(original.worst_life_kh, rel=1e-9)
    damage, _ = grid.damage(x)
    assert planar.cycle_time_s / damage / 1000 == pytest.approx(list(original.life_kh.values()), rel=5e-3)


@pytest.mark.parametrize("kwargs, message", [(dict(K=1), "K >= 2"), (dict(K=10, interior=2), "odd")])
def test_bad_sizes(planar, kwargs, message):
    with pytest.raises(ProblemError, match=message):
        TimeGrid(planar, **kwargs)


def _sum_hessian_by_differences(grid, x, gradient_of, h=1e-6):
    """Central differences of the x-gradient of the sum over the points of a per-point quantity."""
    columns = []
    for i in range(grid.n_x):
        e = np.zeros(grid.n_x)
        e[i] = h
        columns.append(((gradient_of(x + e) - gradient_of(x - e)) / (2 * h)).sum(axis=0))
    return np.array(columns).T


@pytest.mark.parametrize("which", ["torque", "speed", "damage"])
def test_hessian_blocks_match_finite_differences(planar, rng, which):
    """The step blocks (eq. 13) of each per-point Hessian equal the Hessian, by central
    differences of the analytic gradients, of the sum of that quantity over the points."""
    grid = TimeGrid(planar, 6, 3)
    x = _inside_point(grid, rng)
    quadrature = which == "damage"
    h_tau, h_speed = grid.limit_hessians(x)
    h_density = grid.density_hessians(x)
    j = 1  # the second joint (moving, with a reducer)
    point_hessian = {"torque": h_tau, "speed": h_speed, "damage": h_density}[which][:, j]
    field = {"torque": "dtau", "speed": "dspeed", "damage": "ddensity"}[which]
    blocks = grid.step_blocks(point_hessian, quadrature=quadrature)
    analytic = np.zeros((grid.n_x, grid.n_x))
    for k in range(grid.K):
        analytic[4 * k:4 * k + 4, 4 * k:4 * k + 4] = blocks[k]
    step_maps = (grid.q_step, grid.q_maps) if quadrature else (grid.step, grid.maps)

    def gradient_of(xx):
        values = grid._values(xx, *step_maps)
        return grid.chain(getattr(values, field), quadrature=quadrature)[:, j]

    numeric = _sum_hessian_by_differences(grid, x, gradient_of)
    scale = np.abs(analytic).max()
    assert scale > 0
    assert np.allclose(numeric, analytic, rtol=1e-4, atol=1e-5 * scale)


def test_path_rows_forbid_sd_below_zero_inside_a_step(planar):
    """sd(tau) = V + A tau + U tau^2 / (2 dt) with V = 0 and V(dt) > 0 can dip below zero between the
    points; the step's Bernstein row catches it, and holds wherever sd >= 0 on the whole step."""
    grid = TimeGrid(planar, 4, interior=0)
    G, h = grid.path_rows()
    x = grid.initial_guess()
    x[1], x[2], x[3] = 0.0, -0.5, 4.0                      # V_0 = 0, A_0 < 0, V_1 > 0
    tau = np.linspace(0.0, grid.dt, 101)
    assert (x[2] * tau + x[3] * tau ** 2 / (2 * grid.dt)).min() < 0
    assert (G @ x - h).max() > 0
    x[2] = 0.0                                             # sd >= 0 on the whole step now
    assert (G[-grid.K:] @ x - h[-grid.K:]).max() <= 0


def test_the_damage_stays_smooth_where_a_point_sits_on_a_joint_reversal(xz):
    """The density samples |f'(S)| at points that move with the timing: on m16ib-xz J2 reverses
    inside the path, and with a knot (a quadrature point) right on that reversal the damage's
    gradient in that knot's S still equals central differences (REVERSAL_SMOOTHING; with |f'|
    itself the two one-sided slopes differ there and neither is the difference quotient)."""
    from scipy.optimize import brentq

    grid = TimeGrid(xz, 20, 3)
    joint = 1
    f1 = lambda s: xz.path.dq_ds(np.array([s]))[0, xz.life_joints[joint]]  # noqa: E731
    s_dense = np.linspace(0.05, 0.95, 2001)
    sign = np.sign([f1(s) for s in s_dense])
    crossing = np.flatnonzero(sign[1:] != sign[:-1])
    assert crossing.size, "the case must have a reversal inside the path"
    reversal = brentq(f1, s_dense[crossing[0]], s_dense[crossing[0] + 1], xtol=1e-14)
    x = grid.initial_guess()
    k = int(np.argmin(np.abs(x[0::4] - reversal)))
    x[4 * k] = reversal
    h = 1e-7
    e = np.zeros(grid.n_x)
    e[4 * k] = h
    numeric = (grid.damage(x + e)[0][joint] - grid.damage(x - e)[0][joint]) / (2 * h)
    analytic = grid.damage(x)[1][joint, 4 * k]
    assert numeric == pytest.approx(analytic, rel=1e-4, abs=1e-6 * np.abs(grid.damage(x)[1][joint]).max())


def test_the_smooth_abs_is_abs_for_a_joint_that_never_moves():
    """eps is 0 for a joint whose f' is 0 all along the path: r is then |u| with r' = sign(u)
    and r'' = 0, and at u = 0 every value is 0, not 0 / 0 (a NaN there broke the Hessian's
    eigendecomposition on a UR10 move with a joint at rest); with eps > 0, r' and r'' are the
    derivatives of sqrt(u^2 + eps^2)."""
    u = np.array([0.0, 1.0, -2.0])
    r, r1, r2 = smoothed_abs(u, np.array(0.0))
    assert np.array_equal(r, np.abs(u)) and np.array_equal(r1, np.sign(u)) and np.array_equal(r2, np.zeros(3))
    eps, h = 0.3, 1e-6
    r, r1, r2 = smoothed_abs(u, eps)
    assert r1 == pytest.approx((smoothed_abs(u + h, eps)[0] - smoothed_abs(u - h, eps)[0]) / (2 * h), rel=1e-6)
    assert r2 == pytest.approx((smoothed_abs(u + h, eps)[1] - smoothed_abs(u - h, eps)[1]) / (2 * h), rel=1e-5)
