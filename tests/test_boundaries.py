"""The boundary rule (problems/boundaries.py): a segment cut out of a longer motion keeps the
original's joint speed and acceleration at the ends where it moves, in every back-end, and the
evaluator names a re-timing that jumps there."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from independent_check import independent_torques
from scipy.interpolate import PPoly

from pathlife.cli.entry import main
from pathlife.problems import Problem, Retiming, evaluate, load_problem
from pathlife.problems.boundaries import original_end_motion
from pathlife.problems.path import JointPath
from pathlife.solvers import available_solvers, solve

PLANAR2 = Path(__file__).parents[1] / "models" / "planar2"


def cut(problem: Problem, start_share: float, end_share: float) -> Problem:
    """The part of the problem's original samples between two shares of its duration, as a motion
    of its own (its ends move where the cut is inside the motion)."""
    q = problem.path.q_knots
    t = np.linspace(0.0, problem.original_cycle_time_s, q.shape[0])
    keep = (t >= start_share * t[-1]) & (t <= end_share * t[-1])
    path = JointPath.from_samples(t[keep] - t[keep][0], q[keep])
    return Problem(problem.robot, path, name=f"{problem.name}[{start_share:g}:{end_share:g}]")


@pytest.fixture(scope="module")
def segment(xz):
    return cut(xz, 0.3, 0.8)


def assert_joins_the_original(problem: Problem, evaluation) -> None:
    qd_o, qdd_o = original_end_motion(problem)
    tr = evaluation.trace
    assert np.abs(tr.qd_rad_s[[0, -1]] - qd_o).max() <= 1e-6 * problem.robot.speed_max_rad_s.max()
    assert np.abs(tr.qdd_rad_s2[[0, -1]] - qdd_o).max() <= 1e-5 * np.abs(qdd_o).max()


def test_the_cut_moves_at_both_ends_and_its_original_is_feasible(segment):
    assert not segment.path.starts_at_rest and not segment.path.ends_at_rest
    original = evaluate(segment, segment.original_retiming())
    assert original.feasible, original.violations
    assert_joins_the_original(segment, original)


def test_a_faster_segment_is_named_at_both_ends(segment):
    """s = t / (0.9 T): the joints leave and arrive 11 % faster than the neighbours expect."""
    e = evaluate(segment, Retiming.uniform(0.9 * segment.original_cycle_time_s))
    speed = [v for v in e.violations if " speed at the " in v]
    assert any("at the start" in v for v in speed) and any("at the end" in v for v in speed)
    assert "J1 speed at the start" in " ".join(speed)


def test_a_moving_end_is_not_rested_away(segment):
    """The old verdict let a motion whose end moves stop at s = 1 within one sample and rest
    until the cycle time: now it is judged over its own duration, so the end jump is seen."""
    T = segment.original_cycle_time_s
    e = evaluate(segment, Retiming.uniform(0.95 * T))
    assert e.trace.t_s[-1] == pytest.approx(0.95 * T) and e.trace.sd[-1] > 0.0
    assert not e.feasible


def test_an_early_stop_that_keeps_the_end_speed_is_not_called_feasible(segment):
    """The original's speed until 2 ms before the end, then a constant braking to rest at s = 1:
    the evaluator sees the end speed and acceleration differ from the original's (it used to
    let such a stop pass)."""
    sd0, brake = 1.0 / segment.original_cycle_time_s, 0.002
    cruise = (1.0 - sd0 * brake / 2) / sd0
    timing = Retiming(PPoly(np.array([[0.0, -sd0 / brake / 2], [sd0, sd0], [0.0, sd0 * cruise]]),
                            np.array([0.0, cruise, cruise + brake])))
    e = evaluate(segment, timing)
    assert e.s_end == pytest.approx(1.0, abs=1e-9)
    assert any("speed at the end" in v for v in e.violations), e.violations
    assert any("acceleration at the end" in v for v in e.violations), e.violations


@pytest.mark.slow
@pytest.mark.parametrize("solver", available_solvers())
def test_every_back_end_keeps_the_moving_ends(segment, solver):
    """Every success on the cut is feasible at 1 kHz and joins the original at both ends."""
    K = 50 if solver in ("convex", "dp") else 20
    solution = solve(segment, solver, K=K)
    if not solution.success:
        pytest.fail(f"{solver}: {solution.status.value}: {solution.message}")
    evaluation = solution.evaluate()
    assert evaluation.feasible, evaluation.violations
    assert evaluation.motion_time_s <= segment.cycle_time_s * (1 + 1e-9)
    assert_joins_the_original(segment, evaluation)
    assert evaluation.worst_life_kh > solution.evaluate_original().worst_life_kh


def test_a_segment_that_starts_at_rest_and_ends_moving(xz):
    """Rest at s = 0 (free there), moving at s = 1 (pinned): convex on the first 60 %."""
    head = cut(xz, 0.0, 0.6)
    assert head.path.starts_at_rest and not head.path.ends_at_rest
    solution = solve(head, "convex", K=40)
    evaluation = solution.evaluate()
    assert solution.success and evaluation.feasible, (solution.message, evaluation.violations)
    assert_joins_the_original(head, evaluation)
    assert evaluation.worst_life_kh > solution.evaluate_original().worst_life_kh


@pytest.mark.slow
def test_the_multi_motion_cycle_still_solves():
    """m16ib-pick-place: four rest-to-rest moves, every end at rest, nothing pinned."""
    problem = load_problem("m16ib-pick-place")
    solution = solve(problem, "convex", K=60)
    assert solution.success and solution.evaluate().feasible
    assert solution.evaluate().worst_life_kh > solution.evaluate_original().worst_life_kh


def _planar2_segment_csv(path: Path, duration_s: float = 1.4, cut=(0.3, 0.8)) -> Path:
    """The planar2 quintic swing (1.4 s) in duration_s, between two shares of its duration,
    sampled at 1 kHz."""
    t = np.linspace(0.0, duration_s, int(round(duration_s * 1000)) + 1)
    x = t / duration_s
    blend = 10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5
    q = np.array([-1.2, 1.6]) + np.outer(blend, np.array([1.7, -1.9]))
    keep = (x >= cut[0]) & (x <= cut[1])
    np.savetxt(path, np.column_stack([t[keep] - t[keep][0], q[keep]]), delimiter=",", header="t,q1,q2",
               comments="", fmt="%.12f")
    return path


def test_the_cli_solves_a_moving_segment_and_the_csv_checks_out(tmp_path, capsys):
    """pathlife solve --robot --motion on a segment with moving ends: feasible, and RNEA on the
    exported 1 kHz CSV alone gives its torques and the verdict's torque ratios within 1e-3."""
    toml_path = PLANAR2 / "planar2.toml"
    motion = _planar2_segment_csv(tmp_path / "segment.csv")
    out = tmp_path / "out"
    code = main(["solve", "--robot", str(toml_path), "--motion", str(motion), "--solver", "convex", "--K", "30",
                 "--json", "--out", str(out)])
    record = json.loads(capsys.readouterr().out)
    assert code == 0, record["message"]
    verdict = record["optimized"]
    assert verdict["feasible"], verdict["violations"]
    lines = (out / "trajectory_1khz.csv").read_text().splitlines()
    names = lines[0].split(",")
    csv = np.loadtxt(lines[1:], delimiter=",")
    tau_out, tau_no_coulomb, fc, _ = independent_torques(toml_path, names, csv)
    qd_all = csv[:, [names.index(f"qd{j + 1}_rad_s") for j in range(tau_out.shape[1])]]
    tau_drv = tau_no_coulomb + fc * np.sign(qd_all)
    limits = np.array([j["torque_max_nm"] for j in tomllib.loads(toml_path.read_text())["joint"]])
    for j in range(2):
        assert np.abs(tau_out[:, j] - csv[:, names.index(f"tau_out{j + 1}_nm")]).max() <= 1e-3 * limits[j]
        assert np.abs(tau_drv[:, j] - csv[:, names.index(f"tau_drv{j + 1}_nm")]).max() <= 1e-3 * limits[j]
    assert np.abs(np.abs(tau_drv).max(axis=0) / limits - verdict["max_torque_ratio"]).max() <= 1e-3
    # the segment joins its neighbours: first and last samples move as the original's
    qd = csv[:, [names.index("qd1_rad_s"), names.index("qd2_rad_s")]]
    original = json.loads((out / "solution.json").read_text())["original"]
    assert original["feasible"] and np.all(np.abs(qd[[0, -1]]) > 0.1)


def test_the_cli_says_so_when_the_ends_cannot_be_kept(tmp_path, capsys):
    """The swing rushed into 0.9 s, cut between 40 % and 60 %: its joints already pass their
    speed limits at the cut, so no timing can join it there; exit 1 with the reason."""
    motion = _planar2_segment_csv(tmp_path / "rushed.csv", duration_s=0.9, cut=(0.4, 0.6))
    code = main(["solve", "--robot", str(PLANAR2 / "planar2.toml"), "--motion", str(motion), "--solver", "convex",
                 "--K", "20"])
    out = capsys.readouterr().out
    assert code == 1
    assert "infeasible" in out and "keeping the original's path speed at the moving start and end" in out
