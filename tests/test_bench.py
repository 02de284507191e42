import pandas as pd

from pathlife.bench.runner import Sweep, loglog_slope, run_sweep
from pathlife.bench.tables import speedup_vs_peer
from pathlife.cli.entry import main


def test_sweep_gives_one_tidy_row_per_run():
    sweep = Sweep(problems=("planar2-swing",), solvers=("convex", "dp"), sizes={"convex": (10, 20), "dp": (10,)},
                  repeats=2)
    seen = []
    frame = run_sweep(sweep, lambda done, total, label: seen.append((done, total)))
    assert len(frame) == 6 and seen[-1] == (6, 6)
    for column in ("problem", "solver", "K", "repeat", "status", "life_J1_kh", "life_J2_kh", "worst_life_kh",
                   "gain", "max_torque_ratio", "max_speed_ratio", "cycle_time_s", "setup_s", "solve_s", "nit"):
        assert column in frame.columns
    assert frame["feasible"].all() and (frame["gain"] > 0).all()


def test_a_back_end_over_budget_is_skipped_with_the_reason():
    sweep = Sweep(problems=("planar2-swing",), solvers=("convex",), sizes={"convex": (10, 20, 30)}, repeats=1,
                  budget_s=0.0)
    frame = run_sweep(sweep)
    assert list(frame.status[1:]) == ["skipped", "skipped"]
    assert frame.message.iloc[1].startswith("skipped: K = 10 took")


def test_loglog_slope():
    frame = pd.DataFrame({"K": [10, 100, 1000], "solve_s": [0.1, 1.0, 10.0], "success": [True] * 3})
    assert abs(loglog_slope(frame) - 1.0) < 1e-12


def test_speedup_against_ipopt_is_the_ratio_of_medians_and_blank_on_failure():
    frame = pd.DataFrame({"solver": ["ipopt"] * 3 + ["dp"] * 3, "K": [10, 10, 20, 10, 10, 20],
                          "solve_s": [2.0, 4.0, 9.0, 1.0, 1.0, 3.0], "status": ["optimal"] * 5 + ["max_iter"],
                          "success": [True] * 5 + [False]})
    table = speedup_vs_peer(frame)
    assert "| 10 | 3.00 |" in table and "| 20 | — |" in table


def test_bench_cli_writes_the_reports(tmp_path, capsys):
    code = main(["bench", "--quick", "--problems", "planar2-swing", "--sizes", "10", "20", "--out", str(tmp_path)])
    assert code == 0
    names = {p.name for p in tmp_path.iterdir()}
    for name in ("runs.csv", "table2.md", "table3.md", "README.md", "fig3_joints_planar2-swing.png",
                 "fig5_mapping_planar2-swing.png", "cpu_vs_K_planar2-swing.png", "pareto_planar2-swing.png"):
        assert name in names
    assert "| convex |" in (tmp_path / "table2.md").read_text()
    assert "log-log slope" in (tmp_path / "table3.md").read_text()


def test_a_parallel_sweep_gives_the_serial_results_and_records_where_it_ran(tmp_path):
    """Two local workers, one (problem, solver) chain each: the same lives as one at a time, every
    row marked parallel with its worker's pid, and the reports' index says the runs were parallel."""
    from pathlife.bench.reports import _how_run
    from pathlife.runs.execute import Execution
    sweep = Sweep(problems=("planar2-swing",), solvers=("convex", "dp"), sizes={"convex": (10, 20), "dp": (10, 20)},
                  repeats=1)
    serial = run_sweep(sweep)
    parallel = run_sweep(sweep, execution=Execution(workers=2))
    columns = ["problem", "solver", "K", "status", "worst_life_kh"]
    pd.testing.assert_frame_equal(parallel[columns], serial[columns], check_exact=False, rtol=1e-9)
    assert (parallel["parallel_workers"] == 2).all() and parallel["pid"].nunique() == 2
    assert (parallel["numba_threads"] == 1).all() and (serial["parallel_workers"] == 1).all()
    assert _how_run(parallel).startswith("Runs were PARALLEL: 2 worker processes")
    assert _how_run(serial).startswith("Runs were one at a time")


def test_pareto_in_parallel_gives_the_serial_curve():
    from pathlife.bench.pareto import pareto_rows
    from pathlife.problems import load_problem
    from pathlife.runs.execute import Execution
    problem = load_problem("planar2-swing")
    serial = pareto_rows(problem, "convex", 20, 4)
    parallel = pareto_rows(problem, "convex", 20, 4, execution=Execution(workers=2))
    assert [r["cycle_time_s"] for r in parallel] == [r["cycle_time_s"] for r in serial]
    assert [r["worst_life_kh"] for r in parallel] == [r["worst_life_kh"] for r in serial]
