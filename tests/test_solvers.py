import json
import re

import numpy as np
import pytest

from pathlife.cli.entry import main
from pathlife.models import ProblemError
from pathlife.problems import load_problem
from pathlife.solvers import SOLVERS, SolverNotFound, SolverOptionError, Status, available_solvers, base, solve


def test_registry_lists_the_convex_reference():
    assert "convex" in SOLVERS and "convex" in available_solvers()
    for name, cls in SOLVERS.items():
        assert cls.name == name and cls.description and cls.transcription in ("s grid", "time grid")


def test_unknown_solver_names_the_registry(xz):
    with pytest.raises(SolverNotFound, match="unknown solver 'magic'.*convex"):
        solve(xz, "magic")


def test_unknown_option_is_refused_with_the_valid_ones(xz):
    with pytest.raises(SolverOptionError, match=r"no option\(s\) \['tolerance'\].*interior"):
        solve(xz, "convex", K=10, tolerance=1e-3)


@pytest.mark.parametrize("K", [1, 0, 2.5])
def test_bad_grid_size_is_refused(xz, K):
    with pytest.raises(ProblemError, match="K >= 2"):
        solve(xz, "convex", K=K)


def test_status_vocabulary():
    assert Status.OPTIMAL.success and Status.OPTIMAL_INACCURATE.success
    assert not any(s.success for s in (Status.INFEASIBLE, Status.MAX_ITER, Status.TIME_LIMIT, Status.ERROR))


@pytest.mark.parametrize("solver", sorted(name for name, backend in SOLVERS.items() if "sum" not in backend.objectives))
def test_an_objective_a_back_end_does_not_optimise_is_refused(xz, solver):
    """The s-grid back-ends do not optimise the sum of lives (the convex one cannot: it is not
    concave; the DP's stage costs add damages, not lives): each says so instead of optimising the
    worst life under that name, and names the back-ends that do."""
    refusal = f"solver '{solver}' optimises objective 'worst' only, not 'sum'.*sqp-sparse"
    with pytest.raises(SolverOptionError, match=refusal):
        solve(xz.replace(objective="sum"), solver, K=10)


def test_the_s_grid_back_ends_are_the_ones_without_the_sum():
    assert sorted(name for name, backend in SOLVERS.items() if "sum" not in backend.objectives) == ["convex", "dp"]


@pytest.mark.parametrize("solver, K, options", [("dp", 50, {"levels": 50}), ("convex", 10, {}), ("sqp-sparse", 10, {}),
                                                ("sqp-dense", 10, {}), ("slsqp", 10, {}), ("ipopt", 20, {})])
def test_a_back_end_solved_twice_gives_the_same_timing(solver, K, options):
    """Each of these first solves adds points where a limit broke between the grid's own (the
    message counts the rounds); a second solve of the same set-up back-end starts on the set-up's
    points again, not on those, and so repeats the first (it once did not: DP, convex and
    sqp-sparse kept the first solve's points)."""
    if not SOLVERS[solver].availability()[0]:
        pytest.skip(SOLVERS[solver].availability()[1])
    problem = load_problem("m16ib-xz")
    backend = SOLVERS[solver](problem, K, **options)
    first, second = backend.solve(), backend.solve()
    rounds = re.findall(r"(\d+) (?:verification|refinement) round", first.message)
    assert first.status.success and rounds and int(rounds[-1]) >= 1
    assert (second.status, second.nit, second.message) == (first.status, first.nit, first.message)
    t = np.linspace(0.0, problem.cycle_time_s, 200)
    assert np.array_equal(second.retiming.sample(t)[1], first.retiming.sample(t)[1])


#: A limit far below any back-end's solve time on planar2-swing at K = 20.
TINY_LIMIT_S = 1e-3


@pytest.mark.parametrize("solver", available_solvers())
def test_every_back_end_stops_at_its_time_limit(solver):
    """time_limit_s stops each back-end's loop (SQP iterations, SLSQP's callback, IPOPT's
    iteration callback, Clarabel's time_limit between SCP steps, the DP between weight updates):
    the status says so, the message names the limit, and the original timing is kept. The solve
    ran at least as long as the limit, so it was stopped, not finished within it."""
    problem = load_problem("planar2-swing")
    solution = solve(problem, solver, K=20, time_limit_s=TINY_LIMIT_S)
    assert solution.status is Status.TIME_LIMIT and not solution.success
    assert "time_limit_s = 0.001 s" in solution.message
    assert solution.solve_s >= TINY_LIMIT_S
    t = np.linspace(0.0, problem.cycle_time_s, 50)
    assert np.array_equal(solution.retiming.sample(t)[0], problem.original_retiming().sample(t)[0])


#: How each back-end's loop names its iterations (Deadline.tick).
LOOP_NOTES = {"convex": "SCP step 1: objective", "dp": "DP weight update 1: worst damage",
              "sqp-sparse": "SQP iteration 1: objective", "sqp-dense": "SQP iteration 1: objective",
              "slsqp": "SLSQP iteration 1: objective", "ipopt": "IPOPT iteration: objective"}


@pytest.mark.parametrize("solver", available_solvers())
def test_a_stopped_solve_counts_its_iterations_and_says_where_the_last_ended(solver, monkeypatch):
    """A TIME_LIMIT result's nit is the iterations its own loop ran (a start's are its own) and
    its message names where the last one ended, instead of 0 iterations and no clue whether the
    solve was still gaining. The limit is made to pass after the loop's first iteration,
    whatever the machine's speed; m16ib-xz at K = 20 takes more than one of each loop."""
    monkeypatch.setattr(base.Deadline, "expired", lambda self: self._parent is None and self.iterations >= 1)
    stopped = solve(load_problem("m16ib-xz"), solver, K=20, time_limit_s=3600.0)
    assert stopped.status is Status.TIME_LIMIT and stopped.nit == 1
    assert f"and 1 iteration; the last ended at {LOOP_NOTES[solver]}" in stopped.message


def test_a_long_solve_reports_its_progress_with_its_start_labelled(monkeypatch):
    """`progress` hears every tick with the interval at 0: the DP start's weight updates
    labelled as the start's and not counted as the SQP's, then the SQP's iterations, counted
    from 1 and each once."""
    monkeypatch.setattr(base, "PROGRESS_INTERVAL_S", 0.0)
    heard = []
    solution = solve(load_problem("planar2-swing"), "sqp-sparse", K=20, progress=lambda *report: heard.append(report))
    assert solution.status is Status.OPTIMAL
    start = [k for k, (_, _, note) in enumerate(heard) if note.startswith("the dp start: DP weight update")]
    sqp = [k for k, (_, _, note) in enumerate(heard) if note.startswith("SQP iteration")]
    assert start and sqp and max(start) < min(sqp)
    assert all(heard[k][1] == 0 for k in start)
    assert [heard[k][1] for k in sqp] == list(range(1, len(sqp) + 1)) and len(sqp) >= solution.nit


def test_ipopt_is_heard_from_inside_an_ipopt_call_without_a_time_limit(monkeypatch):
    """The peer's iteration callback is on every solve: with the interval at 0, `progress`
    hears each IPOPT iteration, counted from 1, though no time_limit_s is set."""
    if "ipopt" not in available_solvers():
        pytest.skip("casadi is not installed")
    monkeypatch.setattr(base, "PROGRESS_INTERVAL_S", 0.0)
    heard = []
    solution = solve(load_problem("planar2-swing"), "ipopt", K=20, progress=lambda *report: heard.append(report))
    assert solution.status is Status.OPTIMAL
    ipopt = [count for _, count, note in heard if note.startswith("IPOPT iteration: objective")]
    assert ipopt == list(range(1, len(ipopt) + 1)) and len(ipopt) >= 2


def test_progress_is_heard_at_most_every_interval(monkeypatch):
    """Ticks 3 s apart on a fake clock reach `progress` only once PROGRESS_INTERVAL_S (10 s)
    have passed since the last report, with the count and note of that tick."""
    clock = iter(np.arange(0.0, 100.0, 3.0))
    monkeypatch.setattr(base.time, "perf_counter", lambda: float(next(clock)))
    heard = []
    deadline = base.Deadline(None, progress=lambda *report: heard.append(report))   # starts at 0
    for k in range(1, 9):
        deadline.tick(f"step {k}")   # at 3, 6, ..., 24 s
    assert heard == [(12.0, 4, "step 4"), (24.0, 8, "step 8")]


@pytest.mark.parametrize("value", [0, -1.0, float("nan"), "10", True])
def test_a_bad_time_limit_is_refused(xz, value):
    with pytest.raises(SolverOptionError, match="option time_limit_s must be a finite number > 0 or None"):
        solve(xz, "convex", K=10, time_limit_s=value)


def test_a_generous_time_limit_changes_nothing():
    """Clarabel gets the time left as its time_limit setting; with plenty left the answer is the same."""
    problem = load_problem("planar2-swing")
    free, limited = solve(problem, "convex", K=20), solve(problem, "convex", K=20, time_limit_s=3600.0)
    assert (limited.status, limited.nit, limited.message) == (free.status, free.nit, free.message)


def test_the_time_limit_through_the_command_line(capsys):
    """`--option time_limit_s=...`: exit code 1 (no success), the status and the limit in the JSON."""
    code = main(["solve", "--problem", "planar2-swing", "--solver", "convex", "--K", "20",
                 "--option", f"time_limit_s={TINY_LIMIT_S}", "--json"])
    verdict = json.loads(capsys.readouterr().out)
    assert code == 1 and verdict["status"] == "time_limit"
    assert "time_limit_s = 0.001 s" in json.dumps(verdict)
