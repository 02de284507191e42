"""The price of smoothness (issue 21): worst life against "no rougher than the original".

On each case, each back-end solves with no limit and "no rougher than" 1x, 2x and 4x the
original motion at 1 kHz: every joint's jerk and drive-torque rate limited to that multiple of
the original's peaks, as `--jerk-limit original|2x|4x` sets them (problems/smoothness.py,
roughness_factors and limited_to_original). Every row is the common evaluator's verdict: the worst life, its gain
over the original timing's, and the largest (over the joints) peak jerk, peak torque rate and
torque step over the original's. A back-end that refuses a setting (a SolverOptionError: an
s-grid back-end that cannot impose jerk limits) is a skipped row with its reason, never a
crash and never a number. The runner makes the tidy rows; the renderers only draw them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..models.errors import PathlifeError  # noqa: E402
from ..problems import evaluate  # noqa: E402
from ..problems.evaluate import Evaluation, joint_label  # noqa: E402
from ..problems.smoothness import limited_to_original  # noqa: E402
from ..runs.outputs import write_atomic, write_frame  # noqa: E402
from ..solvers import solve  # noqa: E402
from .cases import bench_problem  # noqa: E402
from .runner import size_options  # noqa: E402

PROBLEMS = ("m16ib-xz", "planar2-swing")
SOLVERS = ("convex", "sqp-sparse")
#: Jerk and torque-rate limits as factors of the original's peaks; None: no limit.
JERK_FACTORS = (None, 1.0, 2.0, 4.0)
REPORT_FILE = "smoothness.md"


def limit_label(factor: float | None) -> str:
    return "none" if factor is None else f"{factor:g}x"


def _largest(ratios: list[float | None]) -> float:
    known = [r for r in ratios if r is not None]
    return max(known) if known else float("nan")


@dataclass(frozen=True)
class SmoothnessRun:
    """The tidy rows (one per problem x limit x solver, and one for each original), the
    evaluations behind them, {(problem, solver, limit label): Evaluation}, and each problem's
    torque limits [N m], for the figures."""

    rows: pd.DataFrame
    evaluations: dict
    torque_max_nm: dict


def _roughness_columns(ev: Evaluation) -> dict:
    return {"worst_life_kh": ev.worst_life_kh, "jerk_vs_original": _largest(ev.jerk_vs_original),
            "torque_rate_vs_original": _largest(ev.torque_rate_vs_original),
            "torque_step_vs_original": _largest(ev.torque_step_vs_original),
            "max_torque_step_nm": max(ev.max_torque_step_nm), "max_jerk_ratio": _largest(ev.max_jerk_ratio)}


def run_smoothness(problems=PROBLEMS, solvers=SOLVERS, K: int = 100, factors=JERK_FACTORS,
                   progress=None) -> SmoothnessRun | None:
    """Solve every (problem, jerk factor, solver) at grid size K, for the cases of `problems` in
    PROBLEMS and the back-ends of `solvers` in SOLVERS (`pathlife bench` passes its sweep's);
    rows as the module says. None when the sweep covers no case or no back-end of these."""
    problems = [p for p in problems if p in PROBLEMS]
    solvers = [s for s in solvers if s in SOLVERS]
    if not (problems and solvers):
        return None
    rows, evaluations, torque_max_nm = [], {}, {}
    for name in problems:
        base = bench_problem(name)
        torque_max_nm[name] = base.robot.torque_max_nm
        original = evaluate(base, base.original_retiming())
        evaluations[name, "original", "none"] = original
        rows.append({"problem": name, "solver": "original", "jerk_limit": "-", "K": None, "status": "-",
                     "feasible": original.feasible, "gain": 0.0, **_roughness_columns(original),
                     "setup_s": None, "solve_s": None, "message": ""})
        for factor in factors:
            label = limit_label(factor)
            for solver in solvers:
                identity = {"problem": name, "solver": solver, "jerk_limit": label, "K": K}
                try:
                    problem = base if factor is None else limited_to_original(base, jerk_factor=factor,
                                                                              torque_rate_factor=factor)
                    solution = solve(problem, solver, K=K, **size_options(solver, K))
                except PathlifeError as exc:
                    rows.append({**identity, "status": "skipped", "feasible": False, "message": str(exc)})
                    continue
                ev = solution.evaluate()
                evaluations[name, solver, label] = ev
                feasible = solution.success and ev.feasible
                rows.append({**identity, "status": solution.status.value, "feasible": feasible,
                             "gain": ev.worst_life_kh / original.worst_life_kh - 1.0 if feasible else float("nan"),
                             **_roughness_columns(ev), "setup_s": solution.setup_s, "solve_s": solution.solve_s,
                             "message": solution.message})
                if progress:
                    progress(f"smoothness {name} {solver} jerk {label}")
    return SmoothnessRun(pd.DataFrame(rows), evaluations, torque_max_nm)


# --- rendering -------------------------------------------------------------------------------
def _cell(value, spec: str) -> str:
    return "—" if value is None or (isinstance(value, float) and np.isnan(value)) else format(value, spec)


def smoothness_markdown(rows: pd.DataFrame) -> str:
    """One table per problem: a row per (jerk limit, solver), the original first; a skipped
    row says why in its note."""
    lines = ["# The price of smoothness", "",
             "Worst-case reducer life when every joint's jerk and drive-torque rate are limited to a multiple "
             "of the original motion's peaks (`pathlife solve --jerk-limit original|2x|4x`), judged by the "
             "common evaluator "
             "at 1 kHz. Ratios are the largest over the joints of each peak over the original's: jerk, "
             "drive-torque rate (without the Coulomb term) and the torque step between samples.", ""]
    for name, group in rows.groupby("problem", sort=False):
        K = group["K"].dropna()
        lines += [f"## {name}" + (f", K = {int(K.iloc[0])}" if len(K) else ""), "",
                  "| solver | jerk & torque-rate limit | status | worst life (kh) | gain | jerk / orig "
                  "| torque rate / orig | torque step / orig | largest step (N m) | setup (s) | solve (s) | note |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for row in group.to_dict("records"):
            skipped = row["status"] == "skipped"
            note = row["message"].replace("|", "/") if skipped else ("" if row["feasible"] else "INFEASIBLE")
            lines.append(
                f"| {row['solver']} | {row['jerk_limit']} | {row['status']} | {_cell(row.get('worst_life_kh'), '.3f')} "
                f"| {_cell(row.get('gain'), '+.2%')} | {_cell(row.get('jerk_vs_original'), '.3f')} "
                f"| {_cell(row.get('torque_rate_vs_original'), '.3f')} "
                f"| {_cell(row.get('torque_step_vs_original'), '.3f')} "
                f"| {_cell(row.get('max_torque_step_nm'), '.3g')} | {_cell(row.get('setup_s'), '.2f')} "
                f"| {_cell(row.get('solve_s'), '.2f')} | {note} |")
        lines.append("")
    return "\n".join(lines)


def smoothness_figure(problem_name: str, solver: str, evaluations: dict, torque_max_nm: np.ndarray,
                      path: Path) -> Path | None:
    """Drive torque / limit (top) and jerk / the original's peak (bottom) against time, per
    joint: the original and each jerk limit `solver` solved. None when it solved none."""
    runs = [(label, ev) for (name, who, label), ev in evaluations.items() if name == problem_name and who == solver]
    if not runs:
        return None
    original = evaluations[problem_name, "original", "none"]
    peak = np.abs(original.trace.jerk_rad_s3).max(axis=0)
    scale = np.where(peak > 0, peak, 1.0)
    n = torque_max_nm.size
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n, 5.4), squeeze=False, sharex=True)
    fig.suptitle(f"{problem_name}, {solver}: drive torque and jerk, original vs each jerk limit")
    for label, ev in [("original", original)] + [(f"jerk {label}", ev) for label, ev in runs]:
        style = dict(color="k", lw=1.6) if label == "original" else dict(lw=1.0)
        tr = ev.trace
        for j in range(n):
            axes[0, j].plot(tr.t_s, tr.tau_drv_nm[:, j] / torque_max_nm[j], label=label, **style)
            axes[1, j].plot(tr.t_s[:-1], tr.jerk_rad_s3[:, j] / scale[j], label=label, **style)
    for j in range(n):
        axes[0, j].set_title(joint_label(j))
        axes[1, j].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("tau_drv / torque_max")
    axes[1, 0].set_ylabel("jerk / original's peak")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_smoothness(out: Path, run: SmoothnessRun | None) -> list[Path]:
    """smoothness.md, smoothness.csv and the figures smoothness_<solver>_<problem>.png of `run`
    in out/ (nothing for None); the paths written. Renders only: run_smoothness measured."""
    if run is None:
        return []
    out = Path(out)
    text = smoothness_markdown(run.rows)
    written = [write_atomic(out / REPORT_FILE, lambda tmp: tmp.write_text(text)),
               write_frame(out / "smoothness.csv", run.rows)]
    for name, limits in run.torque_max_nm.items():
        solvers = run.rows.loc[(run.rows["problem"] == name) & (run.rows["solver"] != "original"), "solver"]
        for solver in solvers.unique():
            figure = smoothness_figure(name, solver, run.evaluations, limits, out / f"smoothness_{solver}_{name}.png")
            if figure is not None:
                written.append(figure)
    return written
