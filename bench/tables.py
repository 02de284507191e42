"""The reports' tables, as Markdown, from what the runner measured (bench/runner.py): they
render, they never solve or evaluate."""

from __future__ import annotations

import math

import pandas as pd

from ..problems.evaluate import Evaluation
from .runner import PEER, loglog_slope

#: The paper's Table II (kilo-hours) and Table III (CPU seconds), quoted for reference. Its
#: robot data and path are not ours (our M-16iB inertials are an estimate): compare shapes,
#: not numbers.
PAPER_TABLE2_KH = {"Initial Trajectory": (1716.4, 203.4, 22.9), "Life-maximum Trajectory": (658.7, 126.6, 25.3)}
PAPER_TABLE3_S = {10: (42.1, 9.5), 20: (184.0, 21.2), 30: (404.2, 27.7), 50: (1185.6, 51.3), 100: (3615.2, 103.1)}


def _fmt(x, digits=1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:,.{digits}f}"


def table2(frame: pd.DataFrame, problem_name: str, K: int, original: Evaluation) -> str:
    """Lives per joint: the original (its verdict, as the runner measured it) vs each back-end
    at grid size K (median over repeats)."""
    joints = list(original.life_kh)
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


def table3(frame: pd.DataFrame, problem_name: str, peer_configuration: str = "") -> str:
    """Solve time (s, median over repeats) vs K for every back-end, the fitted log-log slope,
    the time split into set-up, solve and verification, and the speed-up against the peer
    (named with its configuration), with the sizes where a back-end is slower said in words."""
    sub = frame[frame.problem == problem_name]
    solvers = list(dict.fromkeys(sub.solver))
    floored = [s for s in solvers if "floor_s" in sub and sub[sub.solver == s].floor_s.notna().any()]
    sizes = sorted(sub.K.unique())
    paper = problem_name.startswith("m16ib")
    lines = [f"### {problem_name}: solve time (s, median of repeats; setup apart) vs K", "",
             "| K | " + " | ".join(solvers + [f"{s}: x floor" for s in floored])
             + (" | paper: standard SQP | paper: SQP with (13) |" if paper else " |"),
             "|---|" + "---|" * (len(solvers) + len(floored) + (2 if paper else 0))]
    for K in sizes:
        cells = [_cell(sub[(sub.solver == solver) & (sub.K == K)], lambda ok: f"{ok.solve_s.median():.3f}")
                 for solver in solvers]
        cells += [_cell(sub[(sub.solver == solver) & (sub.K == K)],
                        lambda ok: f"{ok.solve_s.median() / ok.floor_s.median():.2f}x") for solver in floored]
        quoted = PAPER_TABLE3_S.get(int(K)) if paper else None
        extra = (f" | {quoted[0]} | {quoted[1]} |" if quoted else " | | |") if paper else " |"
        lines.append(f"| {K} | " + " | ".join(cells) + extra)
    slopes = ", ".join(f"{s}: {loglog_slope(sub[sub.solver == s]):.2f}" for s in solvers)
    lines += ["", f"Fitted log-log slope of solve time against K: {slopes}.", "", time_split(sub)]
    if floored:
        lines += ["", "\"x floor\": the back-end's solve time over its inner solver's alone on its final data "
                      "(convex: Clarabel on the last conic model it solved, set-up included), timed in the "
                      "same run right after the solve (medians of repeats)."]
    if PEER in solvers and len(solvers) > 1:
        lines += ["", speedup_vs_peer(sub, peer_configuration)]
    if paper:
        lines.append("")
        lines.append("The paper's times (its Table III) are MATLAB on a 2015 machine, for its SQP variants; "
                     "they are quoted for the shape of the growth, not as a like-for-like comparison.")
    return "\n".join(lines)


def not_measured(problem_name: str, reason: str) -> str:
    """The section of a case the runner could not measure here, saying why."""
    return f"### {problem_name}\n\nNot measured here: {reason}."


def _cell(runs: pd.DataFrame, text) -> str:
    """A table cell for the runs of one (back-end, K): text(runs that ran), marked with the
    status where one did not succeed; "skipped" or empty where none ran."""
    if runs.empty:
        return ""
    if (runs.status == "skipped").all():
        return "skipped"
    ok = runs[runs.status != "skipped"]
    return text(ok) + ("" if ok["success"].all() else f" ({ok.status.iloc[0]})")


def time_split(sub: pd.DataFrame) -> str:
    """Set-up / solve / verification seconds (medians of repeats) per back-end and K: set-up is
    the back-end's construction (transcription, JIT, canonicalisation), verification the common
    evaluator's judgement of the result at 1 kHz, timed by the runner."""
    solvers = list(dict.fromkeys(sub.solver))
    lines = ["Time split, set-up / solve / verification (s, medians of repeats):", "",
             "| K | " + " | ".join(solvers) + " |", "|---|" + "---|" * len(solvers)]
    for K in sorted(sub.K.unique()):
        cells = [_cell(sub[(sub.solver == s) & (sub.K == K)],
                       lambda ok: f"{ok.setup_s.median():.3f} / {ok.solve_s.median():.3f} / "
                                  f"{ok.verify_s.median():.3f}") for s in solvers]
        lines.append(f"| {K} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _median_solve_s(runs: pd.DataFrame) -> float:
    """Median solve time of the successful runs, nan unless every run succeeded."""
    ok = runs[runs.status != "skipped"]
    return float(ok.solve_s.median()) if not ok.empty and ok["success"].all() else math.nan


def speedup_vs_peer(sub: pd.DataFrame, peer_configuration: str = "") -> str:
    """The peer's median solve time over each back-end's at the same K, in the same run (> 1:
    faster than the peer); a dash where either did not succeed at every repeat. The peer is
    named with its configuration, and every back-end slower than it somewhere is said so, with
    the sizes."""
    solvers = [s for s in dict.fromkeys(sub.solver) if s != PEER]
    named = f"{PEER} ({peer_configuration})" if peer_configuration else PEER
    lines = [f"Speed-up against {named} (its solve time / the back-end's, same K, same run; > 1 is faster):", "",
             "| K | " + " | ".join(solvers) + " |", "|---|" + "---|" * len(solvers)]
    slower: dict[str, list[str]] = {}
    for K in sorted(sub.K.unique()):
        peer = _median_solve_s(sub[(sub.solver == PEER) & (sub.K == K)])
        ratios = [peer / _median_solve_s(sub[(sub.solver == s) & (sub.K == K)]) for s in solvers]
        lines.append(f"| {K} | " + " | ".join(_fmt(r, 2) for r in ratios) + " |")
        for solver, ratio in zip(solvers, ratios, strict=True):
            if ratio < 1.0:
                slower.setdefault(solver, []).append(f"K = {K} ({ratio:.2f}x)")
    lines.append("")
    lines += [f"{solver} is SLOWER than {PEER} at {', '.join(where)}." for solver, where in slower.items()] \
        or [f"Every back-end is at least as fast as {PEER} wherever both succeeded."]
    return "\n".join(lines)


def knot_only_table(problem_name: str, original: Evaluation, rows: list[dict]) -> str:
    """The paper's formulation (limits and cost at the knots only) against what the 1 kHz
    evaluator measures on the same trajectory, and the verified default (interior points):
    the runner's knot-only rows (bench/runner.py, knot_only_row)."""
    lines = [f"### {problem_name}: knot-only (interior = 0, the paper) vs verified (sqp-sparse)", "",
             f"Original worst life {original.worst_life_kh:.2f} kh. \"claimed\" is the NLP's own worst life "
             "(its knot-sum cost); \"measured\" is the common evaluator's on the same trajectory.", "",
             "| K | knot-only: claimed kh | knot-only: measured kh | knot-only: max torque ratio | "
             "verified: status | verified: measured kh | verified: max torque ratio |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['K']} | {r['claimed_kh']:.2f} | {r['measured_kh']:.2f} | "
                     f"{r['measured_torque_ratio']:.3f} | {r['verified_status']} | {r['verified_kh']:.2f}"
                     f"{'' if r['verified_success'] else ' (original kept)'} | {r['verified_torque_ratio']:.3f} |")
    return "\n".join(lines)
