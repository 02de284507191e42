"""Parity of every re-implementation of the s grid's rows with the grid's own.

The DP evaluates the limit rows and the damage in numba kernels, the toppra constraint
rebuilds the drive-torque rows in toppra's form, and the time-grid NLP builds them again from
its (s, sd, sdd) states; each must agree with SGrid (its check points, limit_ratios and
damage) on the same points, or the back-ends solve different problems. The CasADi copy in
the IPOPT back-end is checked against the time-grid NLP's rows (tests/test_ipopt.py).
"""

import numpy as np
import pytest

from pathlife.problems import load_problem
from pathlife.problems.s_grid import SGrid
from pathlife.problems.time_grid_nlp import TimeGridNLP
from pathlife.solvers.dp_numba import GriddedDP, _admissible, _points_by_interval
from pathlife.solvers.time_optimal import _DriveLimits, _PathForToppra

CASES = ("planar2-swing", "m16ib-xz")


@pytest.fixture(scope="module", params=CASES)
def dp(request):
    problem = load_problem(request.param)
    return GriddedDP(problem, 16, **{**GriddedDP.default_options, "levels": 12})


def _random_b(dp, rng) -> np.ndarray:
    """b = sd^2 of a random level at every node, from the back-end's own level grid."""
    pick = rng.integers(0, dp.levels.shape[1], dp.levels.shape[0])
    return dp.levels[np.arange(dp.levels.shape[0]), pick] ** 2


def test_dp_admissibility_is_the_grids_limit_check(dp):
    """The numba kernel admits a transition exactly when SGrid.limit_ratios has every row of
    the interval within its limits (ties within 1e-9 of a limit are not counted)."""
    grid, rng = dp.grid, np.random.default_rng(7)
    n_int = grid.n_nodes - 1
    starts, f = _points_by_interval(dp.checks, n_int)
    admitted = rejected = 0
    for _ in range(40):
        b = _random_b(dp, rng)
        ratios = grid.limit_ratios(dp.checks, b)
        for j in range(n_int):
            rows = dp.checks.interval == j
            worst = ratios[rows].max()
            if abs(worst - 1.0) < 1e-9 or np.sqrt(b[j]) + np.sqrt(b[j + 1]) <= 0.0:
                continue
            kernel = _admissible(b[j], b[j + 1], grid.ds, starts[j], starts[j + 1], f["theta"], f["m"], f["c"],
                                 f["g"], f["viscous"], f["coulomb_hi"], f["coulomb_lo"], f["b_max"],
                                 grid.limits, grid.limits.size)
            assert kernel == (worst <= 1.0), f"interval {j}: kernel {kernel}, grid's worst ratio {worst}"
            admitted, rejected = admitted + kernel, rejected + (not kernel)
    assert admitted > 0 and rejected > 0  # both branches were exercised


def test_dp_tabulated_damage_is_the_grids_damage(dp):
    """The damage the DP tabulates along a level path, summed, is SGrid.damage of that path."""
    t = dp._tables
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(200):
        m = [int(rng.integers(0, dp.levels.shape[1]))]
        for j in range(t.lo.shape[0]):  # walk the admissible band
            width = np.flatnonzero(np.isfinite(t.time[t.band(j, m[-1])]))
            if width.size == 0:
                break
            m.append(int(t.lo[j, m[-1]] + rng.choice(width)))
        if len(m) != dp.levels.shape[0]:
            continue
        b = dp.levels[np.arange(len(m)), m] ** 2
        entries = [t.band(j, m[j]).start + m[j + 1] - t.lo[j, m[j]] for j in range(len(m) - 1)]
        tabulated = sum(t.damage[:, e].astype(float) for e in entries) * dp.d_ref
        assert tabulated == pytest.approx(dp.grid.damage(b), rel=1e-5)  # float32 tables
        assert sum(float(t.time[e]) for e in entries) == pytest.approx(dp.grid.interval_times(b).sum(), rel=1e-5)
        checked += 1
    assert checked > 10


@pytest.mark.parametrize("case", CASES)
def test_toppra_constraint_is_the_grids_drive_torque_rows(case, monkeypatch):
    """toppra's a u + b x + c at x = k^2 (where its viscous tangent is exact) equals the grid's
    drive-torque channel at the same s, for both limit sides, wherever sign(f') does not
    change between neighbouring grid points (there toppra takes both signs, as the grid does
    over an interval)."""
    problem = load_problem(case)
    grid = SGrid(problem, 41)
    speed = np.random.default_rng(5).uniform(0.3, 1.5, grid.n_nodes) / problem.original_cycle_time_s
    constraint = _DriveLimits(problem, speed)
    raw = {}

    def keep(a, b, c, F, g, *rest, **kwargs):  # the rows before toppra's interpolation re-shaping
        raw.update(a=a, b=b, c=c)
        return a, b, c, F, g, None, None

    monkeypatch.setattr("pathlife.solvers.time_optimal.canlinear_colloc_to_interpolate", keep)
    constraint.compute_constraint_params(_PathForToppra(problem), grid.s)
    n = problem.robot.n_joints
    u = np.random.default_rng(6).uniform(-2.0, 2.0, grid.n_nodes) / problem.original_cycle_time_s ** 2
    x = speed ** 2
    toppra_up = raw["a"][:, :n] * u[:, None] + raw["b"][:, :n] * x[:, None] + raw["c"][:, :n]
    toppra_lo = raw["a"][:, n:2 * n] * u[:, None] + raw["b"][:, n:2 * n] * x[:, None] + raw["c"][:, n:2 * n]

    # the grid's rows at the nodes: interval i's theta = 0 point (and the last interval's end)
    interval = np.minimum(np.arange(grid.n_nodes), grid.n_nodes - 2)
    theta = np.where(np.arange(grid.n_nodes) == grid.n_nodes - 1, 1.0, 0.0)
    pts = grid.check_points(interval, theta)
    base = (pts.m[:, :n] * u[:, None] + pts.c[:, :n] * x[:, None] + pts.g[:, :n]
            + pts.viscous[:, :n] * speed[:, None])
    # Coulomb's sign(f') at the nodes and the midpoints: toppra bounds Coulomb over a node's neighbours,
    # the grid over the points of the node's interval; compare where both see one sign
    half = problem.path.coulomb_sign(np.linspace(0.0, 1.0, 2 * grid.n_nodes - 1))
    around = np.stack([half[np.clip(2 * np.arange(grid.n_nodes) + k, 0, half.shape[0] - 1)] for k in (-2, -1, 0, 1, 2)])
    steady = np.all(around == around[2], axis=0)
    assert steady.sum() > 0.5 * steady.size
    assert np.allclose(toppra_up[steady], (base + pts.coulomb_hi[:, :n])[steady], rtol=1e-9, atol=1e-9)
    assert np.allclose(toppra_lo[steady], (base + pts.coulomb_lo[:, :n])[steady], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("case", CASES)
def test_the_time_grid_nlps_torque_rows_are_the_grids_drive_torque_rows(case):
    """At a perturbed timing, the time-grid NLP's torque rows (tau / limit - 1, both sides) at
    every point equal SGrid's drive-torque channel at the same s, with b_p = sd^2 and a = sdd,
    wherever neither grid sees sign(f') change around the point (there each bounds Coulomb
    over its own neighbours: the time grid over the step, the s grid over the interval)."""
    problem = load_problem(case)
    nlp = TimeGridNLP(problem, 12, 3, "paper")
    rng = np.random.default_rng(9)
    x = nlp.start()
    x = np.clip(x + 0.02 * rng.standard_normal(x.size) * np.abs(x).max(), nlp.lb, nlp.ub)
    S, V, A = nlp.grid.point_states(x).T
    sd, sdd = V / nlp.grid.T0, A / nlp.grid.T0 ** 2
    grid = SGrid(problem, 17)
    interval = np.minimum((S / grid.ds).astype(int), grid.n_nodes - 2)
    pts = grid.check_points(interval, (S - grid.s[interval]) / grid.ds)
    n, tau_max = problem.robot.n_joints, problem.robot.torque_max_nm
    base = (pts.m[:, :n] * sdd[:, None] + pts.c[:, :n] * sd[:, None] ** 2 + pts.g[:, :n]
            + pts.viscous[:, :n] * sd[:, None])
    c, _ = nlp.inequalities(x)
    up, down, speed = c[:3 * n * S.size].reshape(3, S.size, n)
    steady = (pts.coulomb_hi[:, :n] == pts.coulomb_lo[:, :n]) & np.isclose(up, -down - 2.0, rtol=0, atol=1e-12)
    assert steady.sum() > 0.5 * steady.size
    assert np.allclose(up[steady], ((base + pts.coulomb_hi[:, :n]) / tau_max - 1.0)[steady], rtol=1e-9, atol=1e-9)
    assert np.allclose(down[steady], (-(base + pts.coulomb_lo[:, :n]) / tau_max - 1.0)[steady], rtol=1e-9, atol=1e-9)
    # the speed rows: |qd| = |f'(s)| sd against the joint speed limits
    qd = np.abs(problem.path.dq_ds(S)) * sd[:, None]
    assert np.allclose(speed, qd / problem.robot.speed_max_rad_s - 1.0, rtol=1e-9, atol=1e-12)
