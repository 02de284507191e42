import ast
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pathlife.bench.cases as cases
from pathlife.bench.reports import write_reports
from pathlife.bench.runner import Sweep, loglog_slope, measure, peer_configuration, run_sweep
from pathlife.bench.tables import speedup_vs_peer, table3
from pathlife.cli.entry import main
from pathlife.solvers import SOLVERS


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


def test_convex_rows_time_clarabel_alone_as_their_floor_and_table3_shows_the_ratio():
    """floor_s: Clarabel alone on convex's final conic data, timed and positive; NaN for a
    back-end without a floor; table3 renders the ratio for convex only. (No comparison of
    the two times: where the solve is that one Clarabel solve, which is below the other is
    the machine's load, and it failed under load.)"""
    sweep = Sweep(problems=("planar2-swing",), solvers=("convex", "dp"), sizes={"convex": (10, 20), "dp": (10,)},
                  repeats=1)
    frame = run_sweep(sweep)
    convex, dp = frame[frame.solver == "convex"], frame[frame.solver == "dp"]
    assert (convex.floor_s > 0).all() and np.isfinite(convex.floor_s).all()
    assert dp.floor_s.isna().all()
    table = table3(frame, "planar2-swing")
    header = next(line for line in table.splitlines() if line.startswith("| K |"))
    assert header == "| K | convex | dp | convex: x floor |"
    ratio = convex.solve_s.iloc[0] / convex.floor_s.iloc[0]
    assert f"| 10 | {convex.solve_s.iloc[0]:.3f} | " in table and f" | {ratio:.2f}x |" in table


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
    assert "Every back-end is at least as fast as ipopt" in table


def test_a_back_end_slower_than_the_peer_is_said_so_with_its_sizes():
    frame = pd.DataFrame({"solver": ["ipopt"] * 2 + ["dp"] * 2, "K": [10, 20, 10, 20],
                          "solve_s": [2.0, 1.0, 1.0, 4.0], "status": ["optimal"] * 4, "success": [True] * 4})
    table = speedup_vs_peer(frame, "IPOPT with MUMPS")
    assert "against ipopt (IPOPT with MUMPS)" in table
    assert "dp is SLOWER than ipopt at K = 20 (0.25x)." in table and "K = 10 (" not in table


def test_the_peer_is_named_by_its_own_configuration_where_it_gives_one(monkeypatch):
    sweep = Sweep(problems=("planar2-swing",), solvers=("convex", "ipopt"), sizes={}, options={"ipopt": {"K": 1}})
    peer = SOLVERS["ipopt"]
    if hasattr(peer, "configuration"):
        monkeypatch.delattr(peer, "configuration")
    assert peer_configuration(sweep).startswith(peer.description + "; options ")
    monkeypatch.setattr(peer, "configuration", classmethod(lambda cls, options: f"tuned {sorted(options)}"),
                        raising=False)
    assert peer_configuration(sweep) == "tuned ['K']"


def test_the_reports_only_render():
    """bench/reports.py and bench/tables.py call no solve, evaluate or sweep: the runner
    measures, they render (read from the source, so an added call cannot slip in)."""
    measuring = {"solve", "evaluate", "pareto_rows", "run_sweep", "measure", "run_one", "load_problem",
                 "bench_problem"}
    for module in ("reports", "tables"):
        tree = ast.parse((Path(cases.__file__).parent / f"{module}.py").read_text())
        called = {node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
                  for node in ast.walk(tree) if isinstance(node, ast.Call)}
        assert not called & measuring, (module, called & measuring)


def test_table3_covers_a_real_arm_splits_the_time_and_names_the_peer(tmp_path, example_robot_data):
    """A tiny sweep over the embedded planar arm and the UR10: table3 has both, the set-up /
    solve / verification split for every back-end, the peer named, the speed-ups with the
    slower sizes in words; the runs carry the evaluator's time measured by the runner."""
    sweep = Sweep(problems=("planar2-swing", "ur10-rest-to-rest"), solvers=("convex", "ipopt"),
                  sizes={"convex": (10, 20), "ipopt": (10, 20)}, repeats=1)
    measured = measure(sweep, pareto_points=0)
    assert (measured.runs["verify_s"] > 0).all() and not measured.not_measured
    write_reports(measured, sweep, tmp_path, "quick")
    table3 = (tmp_path / "table3.md").read_text()
    for name in sweep.problems:
        assert f"### {name}: solve time" in table3
    assert table3.count("Time split, set-up / solve / verification") == 2
    assert f"Speed-up against ipopt ({measured.peer_configuration})" in table3
    assert table3.count("SLOWER than ipopt") + table3.count("at least as fast as ipopt") == 2
    assert "| ur10-rest-to-rest" not in table3 and "J6" in (tmp_path / "table2.md").read_text()


def test_a_real_arm_whose_files_are_missing_is_skipped_with_the_reason(tmp_path, monkeypatch):
    monkeypatch.setattr(cases, "DATA", tmp_path)
    sweep = Sweep(problems=("ur10-rest-to-rest",), solvers=("convex",), sizes={"convex": (10, 20)}, repeats=1)
    measured = measure(sweep, pareto_points=0)
    assert (measured.runs.status == "skipped").all()
    assert "run the bench from a clone of the repository" in measured.not_measured["ur10-rest-to-rest"]
    write_reports(measured, sweep, tmp_path / "out", "quick")
    assert "Not measured here: its files are not here" in (tmp_path / "out" / "table3.md").read_text()


@pytest.mark.slow   # a whole quick sweep with its smoothness rows: the fast tier's longest test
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
