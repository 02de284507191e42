import json

from pathlife.bench.cli import main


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
