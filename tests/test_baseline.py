"""An infeasible original is said so (problems/baseline.py, cli/verdict.py): the gain names its
baseline, and the original slowed until feasible is offered where it fits the cycle time."""

import json
from pathlib import Path

import numpy as np
import pytest

from pathlife.cli.entry import main
from pathlife.problems import Problem, Retiming, evaluate, load_problem
from pathlife.problems.baseline import DURATION_RTOL, slowed_original
from pathlife.problems.motion import load_motion_csv

PLANAR2_TOML = Path(__file__).parents[1] / "models" / "planar2" / "planar2.toml"


def rushed_swing(path: Path, duration_s: float = 0.9) -> Path:
    """planar2's quintic swing in 0.9 s instead of 1.4: J1 above its torque limit, both joints
    above their speed limits."""
    t = np.linspace(0.0, duration_s, int(duration_s * 1000) + 1)
    x = t / duration_s
    blend = 10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5
    q = np.array([-1.2, 1.6]) + np.outer(blend, np.array([1.7, -1.9]))
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header="t,q1,q2", comments="", fmt="%.12f")
    return path


def test_the_slowed_original_is_the_least_slowing_that_is_feasible(tmp_path):
    planar2 = load_problem("planar2-swing")
    problem = Problem(planar2.robot, load_motion_csv(rushed_swing(tmp_path / "m.csv"), 2), cycle_time_s=1.4)
    assert not evaluate(problem, problem.original_retiming()).feasible
    slowed, why = slowed_original(problem)
    assert why == "" and slowed.evaluation.feasible
    assert 0.9 < slowed.motion_time_s < 1.4
    faster = slowed.motion_time_s - 2 * DURATION_RTOL * 0.9
    assert not evaluate(problem, Retiming.uniform(faster)).feasible
    assert not slowed_original(problem.replace(cycle_time_s=0.9))[0]


def test_no_slowed_baseline_for_a_segment_with_moving_ends(xz):
    q = xz.path.q_knots
    t = np.linspace(0.0, xz.original_cycle_time_s, q.shape[0])
    keep = (t > 0.3 * t[-1]) & (t < 0.8 * t[-1])
    from pathlife.problems.path import JointPath
    segment = Problem(xz.robot, JointPath.from_samples(t[keep] - t[keep][0], q[keep]))
    slowed, why = slowed_original(segment)
    assert slowed is None and "moves at an end" in why


def test_the_cli_says_the_original_is_infeasible_and_offers_the_slowed_one(tmp_path, capsys):
    motion = rushed_swing(tmp_path / "rushed.csv")
    base = ["solve", "--robot", str(PLANAR2_TOML), "--motion", str(motion), "--solver", "convex", "--K", "20"]
    assert main(base + ["--cycle-time", "1.4"]) == 0
    terminal = capsys.readouterr().out
    assert "against the original timing, which is INFEASIBLE" in terminal
    assert "against the original slowed uniformly to" in terminal
    assert main(base + ["--cycle-time", "1.4", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["worst_life_gain_baseline"] == "original" and record["baseline_feasible"] is False
    assert record["original"]["feasible"] is False
    slowed = record["slowed_original"]
    assert slowed["evaluation"]["feasible"] and 0.9 < slowed["motion_time_s"] < 1.4
    optimised = record["optimized"]["worst_life_kh"]
    assert slowed["worst_life_gain"] == pytest.approx(optimised / slowed["evaluation"]["worst_life_kh"] - 1.0)
    assert 0.0 < slowed["worst_life_gain"] < record["worst_life_gain"]
    # at its own duration as the cycle time there is no room to slow it down
    assert main(base + ["--json"]) in (0, 1)
    record = json.loads(capsys.readouterr().out)
    assert record["slowed_original"] is None and "still breaks a limit" in record["no_feasible_baseline"]


def test_a_feasible_original_is_the_named_baseline(capsys):
    assert main(["solve", "--problem", "planar2-swing", "--solver", "convex", "--K", "20"]) == 0
    assert "(against the original timing)" in capsys.readouterr().out
