"""The `pathlife` commands: for each, its help, its arguments and what it runs. Every import
beyond argparse happens inside the command that needs it (cli/entry.py builds only the named
command's arguments), so no command pays for another's libraries."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from . import robot_cmd

if TYPE_CHECKING:
    from ..problems.problem import Problem
    from ..runs.execute import Execution


def _progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _solve_progress(elapsed_s: float, iterations: int, note: str) -> None:
    """A long solve's heartbeat (solvers/base.py, Deadline): time, iterations, where it is."""
    _progress(f"  ... {elapsed_s:.0f} s, {iterations} iterations" + (f": {note}" if note else ""))


def _problem(args) -> Problem:
    """The problem the arguments name (problems/source.py)."""
    from ..problems.sampling import DEFAULT_RATE_HZ
    from ..problems.source import problem_from_source
    return problem_from_source(problem=args.problem, motion=args.motion, waypoints=args.waypoints,
                               robot=args.robot, q_start=args.q_start, blend_m=args.blend_m,
                               cycle_time_s=getattr(args, "cycle_time", None),
                               objective=getattr(args, "objective", None),
                               jerk_limit=getattr(args, "jerk_limit", None),
                               torque_rate_limit=getattr(args, "torque_rate_limit", None),
                               limit_rate_hz=getattr(args, "export_rate_hz", DEFAULT_RATE_HZ))


def _solver_options(pairs: list[str] | None) -> dict:
    """--option KEY=VALUE pairs; VALUE is read as JSON when it parses (numbers, true, lists), else text."""
    from ..models.errors import PathlifeError
    options = {}
    for pair in pairs or ():
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise PathlifeError(f"--option {pair!r}: write KEY=VALUE, e.g. --option interior=5")
        try:
            options[key] = json.loads(value)
        except json.JSONDecodeError:
            options[key] = value
    return options


def _positive_hz(text: str) -> float:
    """A finite rate in Hz > 0, for argparse (its type errors exit with code 2)."""
    try:
        rate = float(text)
    except ValueError:
        rate = float("nan")
    if not (0 < rate < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r}: give a rate in Hz > 0, e.g. 100")
    return rate


def _cmd_problems(args) -> int:
    from ..problems.catalog import CATALOG
    for name in sorted(CATALOG):
        print(f"{name:<14} {CATALOG[name].description}")
    return 0


def _cmd_solvers(args) -> int:
    """Each back-end: available here or why not, its transcription, the objectives it optimises,
    whether it imposes jerk limits, its options; with a problem named, whether it can solve
    that problem (Backend.supports, the check solve() makes)."""
    from ..solvers import SOLVERS
    problem = _problem(args) if any((args.problem, args.motion, args.waypoints)) else None
    for name in SOLVERS:
        ok, reason = SOLVERS.availability(name)
        if not ok:
            print(f"{name:<12} NOT available: {reason}")
            continue
        cls = SOLVERS[name]
        print(f"{name:<12} {'available':<12} {cls.transcription:<10} {cls.description}")
        def imposed(yes: bool) -> str:
            return "imposed" if yes else "not imposed (refused)"
        print(f"{'':<12} objectives: {', '.join(cls.objectives)}; jerk limits: {imposed(cls.imposes_jerk_limits)}; "
              f"torque-rate limits: {imposed(cls.imposes_torque_rate_limits)}")
        print(f"{'':<12} options: " + ", ".join(f"{key}={value!r}" for key, value in cls.default_options.items()))
        if problem is not None:
            why = cls.supports(problem)
            print(f"{'':<12} {problem.name}: " + (f"refused: it {why}" if why else "can solve it"))
    return 0


def _cmd_evaluate(args) -> int:
    from ..models.sizes import check_evaluation_size
    from ..problems.evaluate import evaluate
    from ..runs.outputs import robot_record
    from .verdict import evaluation_table, robot_line
    problem = _problem(args)
    check_evaluation_size(problem.robot.n_joints, max(problem.cycle_time_s, problem.original_cycle_time_s),
                          args.rate_hz)
    evaluation = evaluate(problem, problem.original_retiming(), rate_hz=args.rate_hz)
    if args.json:
        print(json.dumps({"problem": problem.name, "robot": robot_record(problem.robot), **evaluation.to_dict()},
                         indent=2))
    else:
        print(robot_line(problem.robot))
        print(evaluation_table(evaluation, f"{problem.name}: original trajectory"))
    return 0 if evaluation.feasible else 1   # as solve's: a script can tell a broken limit


def _cmd_tmin(args) -> int:
    from ..models.errors import PathlifeError
    from ..runs.outputs import robot_record
    from ..solvers import minimum_cycle_time
    from .verdict import robot_line
    problem = _problem(args)
    fastest = minimum_cycle_time(problem)
    if fastest is None:
        raise PathlifeError(f"{problem.name}: no timing of this path meets the limits")
    result = {"problem": problem.name, "robot": robot_record(problem.robot), "t_min_s": fastest.cycle_time_s,
              "original_cycle_time_s": problem.original_cycle_time_s,
              "ratio": fastest.cycle_time_s / problem.original_cycle_time_s,
              "grid_points": fastest.n_grid, "iterations": fastest.iterations, "solve_s": fastest.solve_s}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(robot_line(problem.robot))
        share = (f"{100 * result['ratio']:.1f} % of it is the least possible" if result["ratio"] <= 1.0 else
                 "no timing of this path runs in the original's duration: it breaks a limit")
        print(f"{problem.name}: T_min = {fastest.cycle_time_s:.4f} s (toppra, {fastest.n_grid} grid points, "
              f"{fastest.iterations} viscous iterations); original cycle {problem.original_cycle_time_s:.4f} s "
              f"({share})")
    return 0


def _cmd_solve(args) -> int:
    from ..models.errors import PathlifeError
    from ..models.sizes import check_evaluation_size
    from ..problems.sampling import DEFAULT_RATE_HZ
    from ..problems.smoothness import jerk_jitter_note, rounding_fit_note
    from ..runs.outputs import check_output_folder, solution_record, write_solution_outputs
    from ..solvers import below_minimum_cycle_time, solve
    from .verdict import evaluation_table, gain_lines, robot_line
    if args.out:
        check_output_folder(args.out)
    problem = _problem(args)
    options = _solver_options(args.option)
    if args.interior is not None:
        options["interior"] = args.interior
    too_fast = below_minimum_cycle_time(problem)
    if too_fast:
        raise PathlifeError(too_fast)
    for note in (rounding_fit_note(problem), jerk_jitter_note(problem)):
        if note:
            _progress(f"note: {note}")
    _progress(f"solving {problem.name} with {args.solver} at K = {args.K} ...")
    if args.export_rate_hz != DEFAULT_RATE_HZ:
        check_evaluation_size(problem.robot.n_joints, max(problem.cycle_time_s, problem.original_cycle_time_s),
                              args.export_rate_hz, flag="--export-rate-hz")
    solution = solve(problem, args.solver, K=args.K, progress=_solve_progress, **options)
    original, optimised = solution.evaluate_original(args.export_rate_hz), solution.evaluate(args.export_rate_hz)
    result = solution_record(problem, solution, original, optimised)
    written = []
    if args.out:
        written = write_solution_outputs(Path(args.out), problem, solution, original, optimised, with_figures=True,
                                         record=result)
    exported = _export_ros(args, problem, solution)
    if exported:
        result["export_ros"] = exported
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(robot_line(problem.robot))
        print(f"{args.solver}: {solution.status.value} in {solution.solve_s:.2f} s "
              f"(setup {solution.setup_s:.2f} s, {solution.nit} iterations) - {solution.message}")
        print(evaluation_table(original, "original"))
        print(evaluation_table(optimised, "re-timed" if solution.success else "re-timed (no success: original kept)"))
        print(gain_lines(result))
        if args.out:
            print(f"wrote {args.out}/: {', '.join(written)}")
        if exported:
            verdict = ("feasible: yes" if exported["feasible"] else "feasible: NO - " + "; ".join(
                exported["violations"]) + "; export at a higher --ros-rate-hz")
            print(f"wrote {exported['file']}: the re-timed motion as a ROS JointTrajectory at {args.ros_rate_hz:g} Hz; "
                  f"as a controller interpolates its points: worst life {exported['worst_life_kh']:.3f} kh, {verdict}")
        elif args.export_ros:
            print(f"{args.export_ros} not written: the solver did not succeed")
    return 0 if solution.success and optimised.feasible and (exported is None or exported["feasible"]) else 1


def _export_ros(args, problem: Problem, solution) -> dict | None:
    """--export-ros: the re-timed motion written as a JointTrajectory (never a failed solve's),
    then judged as a controller runs it (problems/ros_trajectory.py, replay_export); None when
    nothing was written."""
    from ..problems.ros_trajectory import replay_export, timed_trajectory, write_joint_trajectory
    from ..runs.outputs import write_atomic
    if not (args.export_ros and solution.success):
        return None
    export = Path(args.export_ros)
    write_atomic(export, lambda tmp: write_joint_trajectory(
        tmp, timed_trajectory(problem, solution.retiming, args.ros_rate_hz)))
    replayed = replay_export(problem, export, args.export_rate_hz)
    return {"file": str(export), "rate_hz": args.ros_rate_hz, "worst_life_kh": replayed.worst_life_kh,
            "feasible": replayed.feasible, "violations": replayed.violations}


def _cmd_pareto(args) -> int:
    import pandas as pd

    from ..bench.pareto import pareto_rows
    from ..problems.evaluate import evaluate
    from ..runs import figures
    from ..runs.outputs import write_frame
    from .verdict import robot_line
    problem = _problem(args)
    rows = pareto_rows(problem, args.solver, args.K, args.points, args.max_factor, _progress, _execution(args))
    original = evaluate(problem, problem.original_retiming())
    frame = pd.DataFrame(rows)
    out = Path(args.out)
    write_frame(out / f"pareto_{problem.name}.csv", frame)
    figures.pareto(rows, problem.original_cycle_time_s, original.worst_life_kh, out / f"pareto_{problem.name}.png",
                   f"{problem.name}: worst-case life vs cycle time ({args.solver}, K = {args.K})")
    print(robot_line(problem.robot))
    print(frame.to_string(index=False, float_format=lambda x: f"{x:.4f}"))
    print(f"original: T = {problem.original_cycle_time_s:.4f} s, worst life {original.worst_life_kh:.3f} kh")
    print(f"wrote {out}/pareto_{problem.name}.csv and .png")
    return 0


def _cmd_bench(args) -> int:
    from ..bench.reports import write_reports
    from ..bench.runner import DEFAULT, QUICK, Sweep, check_sweep, measure
    base = QUICK if args.quick else DEFAULT
    solvers = tuple(args.solvers) if args.solvers else base.solvers
    sizes = {s: tuple(args.sizes) if args.sizes else base.sizes.get(s, (20, 50, 100)) for s in solvers}
    sweep = Sweep(problems=tuple(args.problems) if args.problems else base.problems, solvers=solvers,
                  sizes=sizes, repeats=args.repeats if args.repeats else base.repeats,
                  budget_s=args.budget if args.budget else base.budget_s,
                  max_K={} if args.sizes else base.max_K)   # sizes asked for are run as asked
    check_sweep(sweep)   # bad names fail now, not after an hour
    try:
        from tqdm import tqdm
        bar = tqdm(total=sum(len(sweep.sizes_for(p, s)) for p in sweep.problems for s in solvers) * sweep.repeats,
                   desc="bench", unit="run", file=sys.stderr)

        def progress(done, total, label):
            bar.set_postfix_str(label)
            bar.update(done - bar.n)
    except ImportError:  # tqdm is a dependency; this only guards a stripped install
        def progress(done, total, label):
            _progress(f"[{done}/{total}] {label}")
    execution = _execution(args)
    if execution is not None:
        _progress(f"bench on {execution.describe()}: one (problem, solver) chain per worker at a time")
    measured = measure(sweep, progress, execution, pareto_points=8 if args.quick else 16,
                       knot_only_sizes=(10, 20) if args.quick else (10, 20, 50, 100))
    written = write_reports(measured, sweep, Path(args.out), "quick" if args.quick else "full")
    print((Path(args.out) / "table2.md").read_text())
    print((Path(args.out) / "table3.md").read_text())
    print(f"wrote {len(written)} files to {args.out}/")
    return 0


def _execution(args) -> Execution | None:
    """The execution the arguments ask for; None (here, one at a time) when they ask for none."""
    from ..runs.execute import Execution
    if args.workers is None and args.scheduler is None:
        return None
    return Execution(workers=args.workers, scheduler=args.scheduler,
                     worker_timeout_s=getattr(args, "worker_timeout", Execution.worker_timeout_s))


def _execution_arguments(p: argparse.ArgumentParser, default: str = "default: the number of cores") -> None:
    p.add_argument("--workers", type=int, metavar="N", help=f"local worker processes ({default})")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask cluster instead "
                                                                  "(needs the 'distributed' package)")


def _cmd_batch(args) -> int:
    from ..batch.jobs import load_jobs
    from ..batch.run import TABLE_FILE, batch_lock, finished_row, run_batch
    from ..runs.execute import Execution
    from ..runs.outputs import check_output_folder
    out = Path(args.out)
    check_output_folder(out)
    jobs = load_jobs(args.jobs, out)
    execution = _execution(args) or Execution(worker_timeout_s=args.worker_timeout)
    with batch_lock(out):
        skipped = 0 if args.force else sum(finished_row(job) is not None for job in jobs)
        _progress(f"batch of {len(jobs)} jobs ({skipped} already finished) on "
                  + (execution.describe() if skipped < len(jobs) else "no worker: nothing to run"))
        from tqdm import tqdm
        bar = tqdm(total=len(jobs), initial=skipped, desc="batch", unit="job", file=sys.stderr)

        def progress(state):
            bar.set_postfix_str(f"done {state['done']} failed {state['failed']} remaining {state['remaining']} "
                                f"(last: {state['job']})")
            bar.update(1)
        table_path = out / TABLE_FILE
        result = run_batch(jobs, execution, progress, table_path=table_path, force=args.force)
        bar.close()
    finished = len(jobs) - len(result.failures) - len(result.not_run)
    if result.signum:
        print(f"pathlife: stopped by {signal.Signals(result.signum).name}: {finished} of {len(jobs)} jobs finished "
              f"(table in {table_path}); run the same command again to resume", file=sys.stderr)
        return 128 + result.signum
    print(f"{len(jobs)} jobs: {result.ran} ran, {result.skipped} already finished (skipped), "
          f"{len(result.failures)} failed; {result.wall_s:.1f} s on {execution.describe()}")
    print(f"wrote {table_path} ({len(result.table)} rows, {finished} finished)")
    for name, message in result.failures:
        print(f"FAILED {name}: {message}")
    if result.invisible:
        print(f"WARNING: {len(result.invisible)} job(s) finished on a worker but their results are not visible in "
              f"{out} here ({', '.join(result.invisible[:5])}): skipping finished jobs needs the output folder on a "
              f"file system the workers share; a re-run will redo them")
    return 0 if result.complete else 1


def _source_arguments(p: argparse.ArgumentParser) -> None:
    from ..problems.motion import WAYPOINT_BLEND_M
    p.add_argument("--problem", metavar="NAME", help="a case from `pathlife problems`")
    p.add_argument("--motion", metavar="FILE", help="your own motion: a CSV with columns t, q1..qn (s, rad), >= 50 "
                                                     "Hz, or a ROS JointTrajectory .yaml (joints matched by name)")
    p.add_argument("--waypoints", metavar="CSV", help="your own TCP move: columns x_m, y_m, z_m, roll_rad, "
                                                       "pitch_rad, yaw_rad [, speed_m_s]")
    p.add_argument("--robot", metavar="TOML", help="the robot of --motion or --waypoints (needed): a TOML, schema "
                                                    "in models/README.md, or m16ib / planar2 (embedded)")
    p.add_argument("--q-start", metavar="Q1,Q2,...", help="--waypoints: IK seed at the first waypoint, rad "
                                                          "(default: the middle of the joint ranges)")
    p.add_argument("--blend-m", type=float, default=WAYPOINT_BLEND_M,
                   help=f"--waypoints: corner blend distance, m (default {WAYPOINT_BLEND_M})")


def _problems_arguments(p: argparse.ArgumentParser) -> None:
    p.set_defaults(func=_cmd_problems)


def _solvers_arguments(p: argparse.ArgumentParser) -> None:
    _source_arguments(p)
    p.set_defaults(func=_cmd_solvers)


def _evaluate_arguments(p: argparse.ArgumentParser) -> None:
    _source_arguments(p)
    p.add_argument("--rate-hz", type=float, default=1000.0, help="resampling rate (default 1000)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_evaluate)


def _tmin_arguments(p: argparse.ArgumentParser) -> None:
    _source_arguments(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_tmin)


def _solve_arguments(p: argparse.ArgumentParser) -> None:
    from ..problems.problem import OBJECTIVES
    from ..problems.ros_trajectory import EXPORT_RATE_HZ
    from ..problems.sampling import DEFAULT_RATE_HZ
    from ..solvers import DEFAULT_SOLVER, SOLVERS
    _source_arguments(p)
    p.add_argument("--solver", default=DEFAULT_SOLVER, choices=sorted(SOLVERS))
    p.add_argument("--K", type=int, default=100, help="grid size (default 100)")
    p.add_argument("--cycle-time", type=float, metavar="SECONDS", help="default: the original cycle time")
    p.add_argument("--objective", choices=OBJECTIVES, help="worst: the worst joint's life (default); sum: the sum of "
                                                           "lives (the time-grid back-ends: sqp-sparse, sqp-dense, "
                                                           "slsqp, ipopt; convex and dp refuse it)")
    p.add_argument("--interior", type=int, metavar="M", help="check points inside every interval")
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="a back-end option (repeatable), e.g. --option refine_rounds=8")
    p.add_argument("--jerk-limit", metavar="original|FACTORx",
                   help="no rougher than the original: limit each joint's jerk and drive-torque rate to this "
                        "multiple of the original motion's peaks (at --export-rate-hz), e.g. original, 2x; a "
                        "tighter limit in the robot file is kept")
    p.add_argument("--torque-rate-limit", metavar="original|FACTORx|none",
                   help="the drive-torque rate's own multiple (N m/s, without the Coulomb term), or none; "
                        "default: that of --jerk-limit")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", metavar="DIR", help="write the sampled trajectory (CSV), the JSON and figures here")
    p.add_argument("--export-rate-hz", type=_positive_hz, default=DEFAULT_RATE_HZ,
                   help="the controller's rate: the CSV's samples (trajectory_1khz.csv at the default 1000, "
                        "e.g. trajectory_4khz.csv), the verdict and the --jerk-limit peaks are taken at it")
    p.add_argument("--export-ros", metavar="YAML", help="write the re-timed motion as a ROS trajectory_msgs/"
                                                        "JointTrajectory (positions, velocities, accelerations, "
                                                        "time_from_start) here, then judge the file as a controller "
                                                        "interpolates it (exit code 1 if that breaks a limit); not "
                                                        "written unless the solver succeeds")
    p.add_argument("--ros-rate-hz", type=_positive_hz, default=EXPORT_RATE_HZ,
                   help=f"--export-ros: points per second (default {EXPORT_RATE_HZ:g})")
    p.set_defaults(func=_cmd_solve)


def _pareto_arguments(p: argparse.ArgumentParser) -> None:
    from ..solvers import SOLVERS
    _source_arguments(p)
    p.add_argument("--solver", default="convex", choices=sorted(SOLVERS))
    p.add_argument("--K", type=int, default=100)
    p.add_argument("--points", type=int, default=16, help="cycle times, T_min included (default 16)")
    p.add_argument("--max-factor", type=float, default=1.5, help="last cycle time / original (default 1.5)")
    p.add_argument("--out", default="reports", metavar="DIR")
    _execution_arguments(p, "solve the cycle times in parallel; default: one at a time")
    p.set_defaults(func=_cmd_pareto)


def _batch_arguments(p: argparse.ArgumentParser) -> None:
    from ..runs.execute import Execution
    p.add_argument("jobs", metavar="JOBS", help="a .toml ([[job]] tables) or .csv (one row per job) jobs file")
    p.add_argument("--out", default="batch", metavar="DIR", help="the table and the job folders (default batch/)")
    p.add_argument("--force", action="store_true", help="run every job again, finished or not")
    p.add_argument("--worker-timeout", type=float, default=Execution.worker_timeout_s, metavar="SECONDS",
                   help="--scheduler: end the batch when the cluster has had no worker this long (default "
                        f"{Execution.worker_timeout_s:g})")
    _execution_arguments(p)
    p.set_defaults(func=_cmd_batch)


def _bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a reduced sweep (about 2 minutes on 2 cores)")
    p.add_argument("--problems", nargs="+", metavar="NAME")
    p.add_argument("--solvers", nargs="+", metavar="NAME")
    p.add_argument("--sizes", nargs="+", type=int, metavar="K", help="grid sizes for every solver")
    p.add_argument("--repeats", type=int, metavar="N")
    p.add_argument("--budget", type=float, metavar="SECONDS", help="skip larger sizes once a solve takes longer")
    p.add_argument("--out", default="reports", metavar="DIR")
    _execution_arguments(p, "run (problem, solver) chains in parallel, one per worker process; default: one "
                            "run at a time")
    p.set_defaults(func=_cmd_bench)


@dataclass(frozen=True)
class Command:
    """One `pathlife` command: its one-line help, its description, and add_arguments(parser),
    which adds its arguments (importing what their defaults and choices need) and its function."""

    help: str
    description: str
    add_arguments: Callable[[argparse.ArgumentParser], None]


COMMANDS: dict[str, Command] = {
    "problems": Command("list the embedded cases", "List the embedded cases.", _problems_arguments),
    "solvers": Command("list the back-ends", "List the back-ends, whether each can run here, what it "
                                             "imposes and its options; with a problem (--problem, or "
                                             "--motion/--waypoints and --robot), whether each can solve it.",
                       _solvers_arguments),
    "evaluate": Command("judge the original trajectory of a case",
                        "Evaluate the original trajectory (s = t/T) with the common evaluator: lives per "
                        "joint, limit ratios, feasibility.", _evaluate_arguments),
    "tmin": Command("minimum feasible cycle time (toppra)",
                    "The least cycle time any timing of the path can have under the drive-torque and speed "
                    "limits (toppra).", _tmin_arguments),
    "solve": Command("re-time a case for the longest worst-case life",
                     "Solve one case with one back-end; judge the result with the common evaluator (at 1 kHz, "
                     "or --export-rate-hz). Exit code 0 on success, 1 if the solver did not succeed or the "
                     "verdict at that rate breaks a limit.", _solve_arguments),
    "pareto": Command("worst-case life against cycle time",
                      "Sweep the cycle time from T_min to max-factor x the original and solve each; CSV and "
                      "PNG.", _pareto_arguments),
    "batch": Command("re-plan many motions: a TOML or CSV of jobs, in parallel",
                     "Run every job of a jobs file (batch/jobs.py documents the fields) on local worker "
                     "processes or a Dask cluster; finished jobs are skipped on a re-run, failed ones retried. "
                     "One row per job in OUT/batch_results.csv (rewritten after every job); each job's outputs "
                     "in its folder. Exit code 1 if a job failed, 2 for bad input, 130 / 143 when stopped by "
                     "SIGINT / SIGTERM (a re-run resumes).", _batch_arguments),
    "bench": Command("benchmark the back-ends; write tables and figures to reports/",
                     "Problems x solvers x sizes x repeats, one run at a time, judged at 1 kHz; writes runs.csv, "
                     "table2.md, table3.md, figures, an index (README.md) and index.html, all of it on one page "
                     "that opens offline.", _bench_arguments),
    "robot": Command(robot_cmd.HELP, robot_cmd.DESCRIPTION, robot_cmd.add_arguments),
}
