"""pytest-benchmark timings of the hot kernels and one small solve per back-end.

In the normal test run (--benchmark-disable) each runs once as a test; CI also runs this
folder with benchmarks enabled and writes the JSON beside the reports. No speed is asserted.
"""

import numpy as np
import pytest

from pathlife.problems import ProjectedDynamics, evaluate
from pathlife.problems.smoothness import limited_to_original
from pathlife.solvers import solve
from pathlife.solvers.convex_clarabel import ConvexClarabel
from pathlife.solvers.dp_numba import GriddedDP, _sweep, _weighted


@pytest.mark.benchmark(group="problem")
def test_projected_dynamics_build(benchmark, xz):
    dyn = benchmark(ProjectedDynamics, xz.robot, xz.path, 4001)
    assert dyn.s_nodes.size == 4001


@pytest.mark.benchmark(group="problem")
def test_projected_dynamics_at_1000_points(benchmark, xz):
    s = np.random.default_rng(0).uniform(0, 1, 1000)
    coeff = benchmark(xz.dynamics.at, s)
    assert coeff.m_drv.shape == (1000, 6)


@pytest.mark.benchmark(group="evaluator")
def test_evaluator_1khz(benchmark, xz):
    evaluation = benchmark(evaluate, xz, xz.original_retiming())
    assert evaluation.feasible


@pytest.mark.benchmark(group="convex")
def test_convex_solve_planar_k20(benchmark, planar):
    solution = benchmark.pedantic(solve, args=(planar, "convex"), kwargs={"K": 20}, rounds=3, iterations=1)
    assert solution.success


def solved_once(backend):
    """backend, its solve run once untimed (kernels compiled, caches warm)."""
    assert backend.solve().status.success
    return backend


def benchmark_solve(benchmark, backend):
    """A back-end's solve alone, set-up apart (three rounds: each solve takes a while)."""
    raw = benchmark.pedantic(backend.solve, rounds=3, iterations=1)
    assert raw.status.success


@pytest.fixture(scope="module")
def convex_xz_k100(xz):
    """The convex back-end on m16ib-xz at K = 100, set up and solved once."""
    return solved_once(ConvexClarabel(xz, 100))


@pytest.fixture(scope="module")
def convex_xz_k1000(xz):
    """The convex back-end on m16ib-xz at K = 1000 (issue 23: at most 2 s), set up and solved once."""
    return solved_once(ConvexClarabel(xz, 1000))


@pytest.mark.benchmark(group="convex")
def test_convex_solve_m16ib_xz_k100(benchmark, convex_xz_k100):
    """SCP steps, refinement rounds, dense checks."""
    benchmark_solve(benchmark, convex_xz_k100)


@pytest.mark.benchmark(group="convex")
def test_convex_solve_m16ib_xz_k1000(benchmark, convex_xz_k1000):
    benchmark_solve(benchmark, convex_xz_k1000)


@pytest.mark.benchmark(group="convex")
@pytest.mark.parametrize("torque_rate", [None, 1.0], ids=["jerk", "jerk-and-torque-rate"])
def test_convex_solve_m16ib_xz_k100_rate_limited(benchmark, xz, torque_rate):
    """The same solve with jerk limits (and torque-rate limits) at the original's peaks (linear
    acceleration, rate rows): issue 21 asks it to stay within 3x of test_convex_solve_m16ib_xz_k100."""
    backend = ConvexClarabel(limited_to_original(xz, jerk_factor=1.0, torque_rate_factor=torque_rate), 100)
    raw = benchmark.pedantic(backend.solve, rounds=3, iterations=1)
    assert raw.status.success


@pytest.mark.benchmark(group="convex")
@pytest.mark.parametrize("size", [100, 1000])
def test_clarabel_alone_on_the_final_conic_data_m16ib_xz(benchmark, request, size):
    """Clarabel alone on the back-end's final model, with the settings that solved it (the
    floor of test_convex_solve_m16ib_xz_k*: issue 23 asks those within 1.5x of it)."""
    final = request.getfixturevalue(f"convex_xz_k{size}").solve().floor_solve
    assert final.status.success
    benchmark.pedantic(final.time_alone_s, rounds=3, iterations=1)


@pytest.mark.benchmark(group="dp")
def test_dp_solve_planar_30x30(benchmark, planar):
    solve(planar, "dp", K=10, levels=10)  # JIT warm-up (or cache load), untimed
    solution = benchmark.pedantic(solve, args=(planar, "dp"), kwargs={"K": 30, "levels": 30}, rounds=3,
                                  iterations=1)
    assert solution.success


@pytest.fixture(scope="module", params=[100, 200], ids=lambda n: f"{n}x{n}")
def dp_xz(request, xz):
    """The DP on m16ib-xz at K = n with n levels (200: the issue's size), set up (tables built,
    kernels compiled)."""
    return GriddedDP(xz, request.param, **{**GriddedDP.default_options, "levels": request.param})


@pytest.mark.benchmark(group="dp")
def test_dp_tabulation(benchmark, dp_xz):
    """The first pass's tables (band search and every band transition's check points and
    damage, parallel over intervals; part of the set-up)."""
    tables = benchmark.pedantic(dp_xz._tabulate, args=(dp_xz.levels, dp_xz.checks), rounds=3, iterations=1)
    assert tables.count.max() > 0 and np.isfinite(tables.time).any()


@pytest.mark.benchmark(group="dp")
def test_dp_sweep_kernel(benchmark, dp_xz):
    """One backward sweep over the ragged tables (a solve runs a few hundred)."""
    tables = dp_xz._tables
    weights = np.full(tables.damage.shape[0], 1.0 / tables.damage.shape[0])
    weighted = np.empty(tables.time.shape, dtype=np.float32)
    _weighted(tables.damage, weights, weighted)
    path, total_time, total_damage = benchmark(_sweep, tables.time, weighted, tables.damage, tables.lo,
                                               tables.offset, 1.0)
    assert path[0] >= 0 and np.isfinite(total_time)


@pytest.mark.benchmark(group="dp")
def test_dp_solve_m16ib_xz(benchmark, dp_xz):
    """Weight and time-price search, refinement, dense checks (the solve alone, warm)."""
    benchmark_solve(benchmark, solved_once(dp_xz))


@pytest.mark.parametrize("solver", ["sqp-sparse", "sqp-dense", "slsqp", "ipopt"])
def test_time_grid_solve_planar_k10(benchmark, planar, solver):
    benchmark.group = solver
    solution = benchmark.pedantic(solve, args=(planar, solver), kwargs={"K": 10}, rounds=3, iterations=1)
    assert solution.success
