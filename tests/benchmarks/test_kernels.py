"""pytest-benchmark timings of the hot kernels and one small solve per back-end.

In the normal test run (--benchmark-disable) each runs once as a test; CI also runs this
folder with benchmarks enabled and writes the JSON beside the reports. No speed is asserted.
"""

import numpy as np
import pytest

from pathlife.problems import ProjectedDynamics, evaluate, load_problem
from pathlife.problems.smoothness import limited_to_original
from pathlife.solvers import solve
from pathlife.solvers.convex_clarabel import ConvexClarabel
from pathlife.solvers.dp_numba import GriddedDP, _sweep, _weighted


@pytest.fixture(scope="module")
def xz():
    return load_problem("m16ib-xz")


@pytest.fixture(scope="module")
def planar():
    return load_problem("planar2-swing")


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


@pytest.fixture(scope="module")
def dp_xz_100x100(xz):
    """The DP on m16ib-xz at K = 100 with 100 levels, set up (tables built, kernels compiled)."""
    return GriddedDP(xz, 100, **{**GriddedDP.default_options, "levels": 100})


@pytest.mark.benchmark(group="dp")
def test_dp_tabulation_100x100(benchmark, dp_xz_100x100):
    """The transition tables (band search and every transition's check points, parallel)."""
    lo, time, damage, count = benchmark.pedantic(dp_xz_100x100._tabulate, args=(dp_xz_100x100.levels,
                                                                                 dp_xz_100x100.checks),
                                                 rounds=3, iterations=1)
    assert count.max() > 0 and np.isfinite(time).any()


@pytest.fixture(scope="module")
def dp_xz_200x200(xz):
    """The DP on m16ib-xz at K = 200 with 200 levels (the issue's size), set up and solved once."""
    return solved_once(GriddedDP(xz, 200, **{**GriddedDP.default_options, "levels": 200}))


@pytest.mark.benchmark(group="dp")
def test_dp_solve_m16ib_xz_200x200(benchmark, dp_xz_200x200):
    """Weight and time-price search, refinement, dense checks."""
    benchmark_solve(benchmark, dp_xz_200x200)


@pytest.mark.benchmark(group="dp")
def test_dp_sweep_kernel_100x100(benchmark, dp_xz_100x100):
    lo, time, damage, count = dp_xz_100x100._tables
    weights = np.full(damage.shape[3], 1.0 / damage.shape[3])
    weighted = np.empty(time.shape, dtype=np.float32)
    _weighted(damage, count, weights, weighted)
    path, total_time, total_damage = benchmark(_sweep, time, weighted, damage, lo, count, 1.0)
    assert path[0] >= 0 and np.isfinite(total_time)


@pytest.mark.parametrize("solver", ["sqp-sparse", "sqp-dense", "slsqp", "ipopt"])
def test_time_grid_solve_planar_k10(benchmark, planar, solver):
    benchmark.group = solver
    solution = benchmark.pedantic(solve, args=(planar, solver), kwargs={"K": 10}, rounds=3, iterations=1)
    assert solution.success
