"""The reports' tables, as Markdown, from the runner's tidy frame."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..problems import evaluate, load_problem
from ..problems.evaluate import joint_label
from .runner import loglog_slope

#: The paper's Table II (kilo-hours) and Table III (CPU seconds), quoted for reference. Its
#: robot data and path are not ours (our M-16iB inertials are an estimate): compare shapes,
#: not numbers.
PAPER_TABLE2_KH = {"Initial Trajectory": (1716.4, 203.4, 22.9), "Life-maximum Trajectory": (658.7, 126.6, 25.3)}
#: The outside peer every back-end's speed is measured against.
PEER = "ipopt"
PAPER_TABLE3_S = {10: (42.1, 9.5), 20: (184.0, 21.2), 30: (404.2, 27.7), 50: (1185.6, 51.3), 100: (3615.2, 103.1)}


def _fmt(x, digits=1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:,.{digits}f}"


def table2(frame: pd.DataFrame, problem_name: str, K: int) -> str:
    """Lives per joint: original vs each back-end at grid size K (median over repeats)."""
    problem = load_problem(problem_name)
    joints = [joint_label(j) for j in problem.life_joints]
    original = evaluate(problem, problem.original_retiming())
    lines = [f"### {problem_name}: reducer lives (kh), K = {K}, judged at 1 kHz", "",
             "| trajectory | " + " | ".join(joints) + " | worst | gain | feasible |",
             "|---|" + "---|" * (len(joints) + 3)]
    lines.append("| original | " + " | ".join(_fmt(original.life_kh[j]) for j in joints)
                 + f" | {_fmt(original.worst_life_kh)} | — | {'yes' if original.feasible else 'no'} |")
    sub = frame[(frame.problem == problem_name) & (frame.K == K) & (frame.status != "skipped")]
    for solver, runs in sub.groupby("solver", sort=False):
        med = runs.median(numeric_only=True)
        ok = bool(runs["feasible"].all())
        if not runs["success"].all():
            lines.append(f"| {solver} | " + " | ".join("—" for _ in joints)
                         + f" | — | — | no: {runs.status.iloc[0]}, original kept |")
            continue
        lines.append(f"| {solver} | " + " | ".join(_fmt(med[f'life_{j}_kh']) for j in joints)
                     + f" | {_fmt(med['worst_life_kh'])} | {100 * med['gain']:+.1f} % | {'yes' if ok else 'no'} |")
    if problem_name.startswith("m16ib"):
        lines += ["", "The paper's Table II (its own M-16iB data and path; J1, J2, J3 in kh):", "",
                  "| trajectory | J1 | J2 | J3 |", "|---|---|---|---|"]
        lines += [f"| {k} | " + " | ".join(_fmt(v) for v in vals) + " |" for k, vals in PAPER_TABLE2_KH.items()]
    return "\n".join(lines)


def table3(frame: pd.DataFrame, problem_name: str) -> str:
    """Solve time (s, median over repeats) vs K for every back-end, the fitted log-log slope."""
    sub = frame[frame.problem == problem_name]
    solvers = list(dict.fromkeys(sub.solver))
    sizes = sorted(sub.K.unique())
    lines = [f"### {problem_name}: solve time (s, median of repeats; setup apart) vs K", "",
             "| K | " + " | ".join(solvers) + (" | paper: standard SQP | paper: SQP with (13) |"
                                               if problem_name.startswith("m16ib") else " |"),
             "|---|" + "---|" * (len(solvers) + (2 if problem_name.startswith("m16ib") else 0))]
    for K in sizes:
        cells = []
        for solver in solvers:
            runs = sub[(sub.solver == solver) & (sub.K == K)]
            if runs.empty:
                cells.append("")
            elif (runs.status == "skipped").all():
                cells.append("skipped")
            else:
                ok = runs[runs.status != "skipped"]
                mark = "" if ok["success"].all() else f" ({ok.status.iloc[0]})"
                cells.append(f"{ok.solve_s.median():.3f}{mark}")
        paper = PAPER_TABLE3_S.get(int(K)) if problem_name.startswith("m16ib") else None
        extra = (f" | {paper[0]} | {paper[1]} |" if paper else " | | |") if problem_name.startswith("m16ib") else " |"
        lines.append(f"| {K} | " + " | ".join(cells) + extra)
    slopes = ", ".join(f"{s}: {loglog_slope(sub[sub.solver == s]):.2f}" for s in solvers)
    lines += ["", f"Fitted log-log slope of solve time against K: {slopes}."]
    if PEER in solvers and len(solvers) > 1:
        lines += ["", speedup_vs_peer(sub)]
    if problem_name.startswith("m16ib"):
        lines.append("")
        lines.append("The paper's times (its Table III) are MATLAB on a 2015 machine, for its SQP variants; "
                     "they are quoted for the shape of the growth, not as a like-for-like comparison.")
    return "\n".join(lines)


def _median_solve_s(runs: pd.DataFrame) -> float:
    """Median solve time of the successful runs, nan unless every run succeeded."""
    ok = runs[runs.status != "skipped"]
    return float(ok.solve_s.median()) if not ok.empty and ok["success"].all() else math.nan


def speedup_vs_peer(sub: pd.DataFrame) -> str:
    """IPOPT's median solve time over each back-end's at the same K, in the same run (> 1: faster
    than IPOPT); a dash where either did not succeed at every repeat."""
    solvers = [s for s in dict.fromkeys(sub.solver) if s != PEER]
    lines = [f"Speed-up against {PEER} (its solve time / the back-end's, same K, same run; > 1 is faster):", "",
             "| K | " + " | ".join(solvers) + " |", "|---|" + "---|" * len(solvers)]
    for K in sorted(sub.K.unique()):
        peer = _median_solve_s(sub[(sub.solver == PEER) & (sub.K == K)])
        cells = [_fmt(peer / _median_solve_s(sub[(sub.solver == s) & (sub.K == K)]), 2) for s in solvers]
        lines.append(f"| {K} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def knot_only_table(problem_name: str, sizes: tuple[int, ...] = (10, 20, 50, 100)) -> str:
    """The paper's formulation (limits and cost at the knots only) against what the 1 kHz
    evaluator measures on the same trajectory, and the verified default (interior points)."""
    from ..solvers import solve
    problem = load_problem(problem_name)
    original = evaluate(problem, problem.original_retiming())
    lines = [f"### {problem_name}: knot-only (interior = 0, the paper) vs verified (sqp-sparse)", "",
             f"Original worst life {original.worst_life_kh:.2f} kh. \"claimed\" is the NLP's own worst life "
             "(its knot-sum cost); \"measured\" is the common evaluator's on the same trajectory.", "",
             "| K | knot-only: claimed kh | knot-only: measured kh | knot-only: max torque ratio | "
             "verified: status | verified: measured kh | verified: max torque ratio |",
             "|---|---|---|---|---|---|---|"]
    for K in sizes:
        knot = solve(problem, "sqp-sparse", K=K, interior=0, refine_rounds=0)
        claimed = problem.cycle_time_s / float(np.max(knot.extras["grid_damage"])) / 1000.0
        trajectory = knot.retiming if knot.success else knot.last_retiming
        measured = evaluate(problem, trajectory)
        verified = solve(problem, "sqp-sparse", K=K)
        checked = evaluate(problem, verified.retiming)
        lines.append(f"| {K} | {claimed:.2f} | {measured.worst_life_kh:.2f} | {max(measured.max_torque_ratio):.3f} | "
                     f"{verified.status.value} | {checked.worst_life_kh:.2f}"
                     f"{'' if verified.success else ' (original kept)'} | {max(checked.max_torque_ratio):.3f} |")
    return "\n".join(lines)
