import json

import pytest

from pathlife.cli.entry import main


def test_evaluate_json(capsys):
    assert main(["evaluate", "--problem", "m16ib-xz", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["life_kh"]) == {"J1", "J2", "J3"}
    assert out["worst_joint"] == "J3" and out["feasible"] is True
    assert len(out["max_torque_ratio"]) == len(out["max_speed_ratio"]) == 6
    assert out["cycle_time_s"] > 0


def test_evaluate_table(capsys):
    assert main(["evaluate", "--problem", "m16ib-xz"]) == 0
    out = capsys.readouterr().out
    assert "worst life" in out and "J3" in out and "feasible: yes" in out


def test_problems_lists_the_catalog(capsys):
    assert main(["problems"]) == 0
    assert "m16ib-xz" in capsys.readouterr().out


def test_bad_input_exits_2_with_one_line(capsys):
    assert main(["evaluate", "--problem", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pathlife: error: unknown problem") and "\n" not in err


def test_solvers_lists_the_registry(capsys):
    assert main(["solvers"]) == 0
    assert "convex" in capsys.readouterr().out


def test_solvers_says_which_back_ends_can_solve_a_problem(capsys):
    """With a problem, each back-end's line says whether it can solve it: Backend.supports, the
    check solve() makes, here refusing the s-grid back-ends a sum-of-lives objective."""
    from pathlife.problems import load_problem
    from pathlife.solvers import SOLVERS
    summed = load_problem("planar2-swing").replace(objective="sum")
    assert "optimises objective 'worst' only, not 'sum'" in SOLVERS["convex"].supports(summed)
    assert SOLVERS["sqp-sparse"].supports(summed) == ""
    assert all(SOLVERS[name].supports(load_problem("planar2-swing")) == "" for name in SOLVERS)
    assert main(["solvers", "--problem", "planar2-swing"]) == 0
    out = capsys.readouterr().out
    assert out.count("planar2-swing: can solve it") == len(SOLVERS) and "objectives: worst, sum" in out


def test_a_typo_in_the_command_exits_2_naming_the_commands(capsys):
    """The top-level parser knows every command without building their arguments."""
    with pytest.raises(SystemExit) as stopped:
        main(["slove"])
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'slove'" in err and "solve" in err


def test_tmin_json(capsys):
    assert main(["tmin", "--problem", "planar2-swing", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0 < out["t_min_s"] < out["original_cycle_time_s"]


def test_solve_json_and_outputs(tmp_path, capsys):
    code = main(["solve", "--problem", "planar2-swing", "--solver", "convex", "--K", "30", "--json",
                 "--out", str(tmp_path)])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("solver", "status", "K", "setup_s", "solve_s", "nit", "original", "optimized", "worst_life_gain"):
        assert key in out
    assert out["optimized"]["feasible"] and out["worst_life_gain"] > 0
    gain = out["optimized"]["worst_life_kh"] / out["original"]["worst_life_kh"] - 1
    assert out["worst_life_gain"] == gain
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["costs.png", "joints.png", "solution.json", "torques.png", "trajectory_1khz.csv"]
    header = (tmp_path / "trajectory_1khz.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["t_s", "s", "sd_per_s", "sdd_per_s2"] and "tau_drv2_nm" in header


def test_solve_the_sum_of_lives(capsys):
    """--objective sum with a time-grid back-end raises the sum of lives; an s-grid back-end
    refuses it (exit 2) and names the ones that optimise it."""
    assert main(["solve", "--problem", "planar2-swing", "--solver", "sqp-sparse", "--K", "20", "--objective", "sum",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "optimal" and out["optimized"]["feasible"]
    assert out["optimized"]["sum_life_kh"] > 1.2 * out["original"]["sum_life_kh"]
    assert out["objective"] == "sum"
    assert out["sum_life_gain"] == out["optimized"]["sum_life_kh"] / out["original"]["sum_life_kh"] - 1
    # the terminal names the gain of what was maximised, not only the worst life's
    assert main(["solve", "--problem", "planar2-swing", "--solver", "sqp-sparse", "--K", "20", "--objective",
                 "sum"]) == 0
    assert f"sum-of-lives gain (the objective): {100 * out['sum_life_gain']:+.2f} %" in capsys.readouterr().out
    assert main(["solve", "--problem", "planar2-swing", "--solver", "convex", "--objective", "sum"]) == 2
    err = capsys.readouterr().err
    assert "optimises objective 'worst' only, not 'sum'" in err and "sqp-sparse" in err


def test_solve_below_t_min_exits_2_and_says_why(capsys):
    assert main(["solve", "--problem", "planar2-swing", "--cycle-time", "0.5", "--K", "20"]) == 2
    assert "T_min" in capsys.readouterr().err


def test_pareto_writes_csv_and_png(tmp_path, capsys):
    assert main(["pareto", "--problem", "planar2-swing", "--K", "30", "--points", "4", "--out", str(tmp_path)]) == 0
    csv = (tmp_path / "pareto_planar2-swing.csv").read_text().splitlines()
    assert len(csv) == 1 + 4 and (tmp_path / "pareto_planar2-swing.png").stat().st_size > 0


def test_a_huge_life_keeps_the_table_columns():
    """A nearly unloaded joint's life (1.9e34 kh on a UR5's wrist) in digits overran its column."""
    from pathlife.cli.verdict import _life
    assert _life(1.886e34) == "1.886e+34" and _life(123.45) == "123.5" and _life(None) == "inf"
    assert len(_life(999_999_999.9)) <= 14
