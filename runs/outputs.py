"""Writing results: every file is written to a temporary name and renamed into place, so an
interrupted or failed run leaves no partial file behind."""

from __future__ import annotations

import json
import math
import os
import secrets
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ..models.errors import PathlifeError
from ..problems.baseline import slowed_original
from ..problems.evaluate import Evaluation

#: Marks the temporary files write_atomic makes (".<name>.partial-<random><suffix>"), so
#: what a killed writer left behind can be found and removed (partial_files).
PARTIAL_MARK = ".partial-"


def write_atomic(path: Path, writer) -> Path:
    """Call writer(tmp_path), then rename tmp_path to path. The temporary file is created
    with mode 0666 less the umask, as open() would (mkstemp's 0600 would survive the rename);
    it keeps path's suffix, since writers such as savefig choose the format by it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}{PARTIAL_MARK}{secrets.token_hex(6)}{path.suffix}"
    os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    try:
        writer(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def partial_files(folder: Path) -> list[Path]:
    """The temporary files an interrupted write_atomic left in folder."""
    return sorted(Path(folder).glob(f".*{PARTIAL_MARK}*"))


def check_output_folder(folder: str | Path, flag: str = "--out") -> None:
    """Raise PathlifeError unless `folder` can be created or written: not an existing file,
    and its nearest existing ancestor accepts a new file (probed by creating and removing one,
    since os.access says yes to root for a read-only folder on a read-only mount). Run before
    a solve, so that no work is lost to an output folder that cannot be written."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise PathlifeError(f"{flag} {folder}: exists and is not a folder; give a folder path")
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        raise PathlifeError(f"{flag} {folder}: {existing} is a file, so the folder cannot be made there")
    try:
        tempfile.TemporaryFile(dir=existing).close()
    except OSError as exc:
        raise PathlifeError(f"{flag} {folder}: cannot write in {existing} ({exc.strerror}); give a writable "
                            f"folder") from None


def robot_record(robot) -> dict:
    """Which robot a verdict is about: its name and where it was loaded from (the TOML's path,
    or "embedded NAME"), so a verdict never leaves the robot to be guessed."""
    return {"name": robot.name, "source": robot.source}


def write_json(path: Path, data) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))


def write_frame(path: Path, frame: pd.DataFrame) -> Path:
    return write_atomic(path, lambda tmp: frame.to_csv(tmp, index=False))


def trajectory_file_name(rate_hz: float) -> str:
    """The sampled trajectory's file name, which says its rate: trajectory_1khz.csv,
    trajectory_4khz.csv, trajectory_500hz.csv, trajectory_2.5khz.csv."""
    if rate_hz >= 1000.0:
        return f"trajectory_{rate_hz / 1000.0:g}khz.csv"
    return f"trajectory_{rate_hz:g}hz.csv"


def trace_frame(evaluation: Evaluation) -> pd.DataFrame:
    """The evaluator's samples at its rate: t, s, sd, sdd, then q, qd, qdd, qddd, tau_out,
    tau_drv per joint (with q, qd and qdd, RNEA on the file alone reproduces tau_out: an
    independent check). qddd in row k is the evaluator's jerk from row k to row k + 1, the
    one it judged; the last row, with no next sample, holds the one before it."""
    tr = evaluation.trace
    jerk = tr.jerk_rad_s3
    qddd = np.vstack([jerk, jerk[-1:]]) if len(jerk) else np.zeros_like(tr.qdd_rad_s2)
    columns = {"t_s": tr.t_s, "s": tr.s, "sd_per_s": tr.sd, "sdd_per_s2": tr.sdd}
    for prefix, unit, values in (("q", "rad", tr.q_rad), ("qd", "rad_s", tr.qd_rad_s), ("qdd", "rad_s2", tr.qdd_rad_s2),
                                 ("qddd", "rad_s3", qddd), ("tau_out", "nm", tr.tau_out_nm),
                                 ("tau_drv", "nm", tr.tau_drv_nm)):
        for j in range(values.shape[1]):
            columns[f"{prefix}{j + 1}_{unit}"] = values[:, j]
    return pd.DataFrame(columns)


def _gain(solution, optimised: Evaluation, baseline: Evaluation, life: str = "worst_life_kh") -> float | None:
    """The relative gain of `life` (an Evaluation's worst_life_kh or sum_life_kh); 0 for a
    failed solve (it returns the original), None where either life is infinite."""
    if not solution.success:
        return 0.0
    new, old = getattr(optimised, life), getattr(baseline, life)
    return new / old - 1.0 if math.isfinite(new) and math.isfinite(old) and old > 0 else None


def solution_record(problem, solution, original: Evaluation, optimised: Evaluation) -> dict:
    """The JSON of one solve (`pathlife solve --json`, solution.json): the solver's status and
    times, the evaluator's verdict on the original and on the re-timing, the worst-life gain and
    its baseline ("original", with the original's verdict next to it). Where the original is
    infeasible, "slowed_original" holds the feasible baseline of problems/baseline.py and the gain
    against it, or null and "no_feasible_baseline" says why there is none."""
    record = {"problem": problem.name, "robot": robot_record(problem.robot), "solver": solution.solver,
              "status": solution.status.value, "message": solution.message, "K": solution.K,
              "setup_s": solution.setup_s, "solve_s": solution.solve_s, "nit": solution.nit,
              "original": original.to_dict(), "optimized": optimised.to_dict(),
              "worst_life_gain": _gain(solution, optimised, original),
              "worst_life_gain_baseline": "original", "baseline_feasible": original.feasible,
              "objective": problem.objective}
    if problem.objective == "sum":   # what was maximised; the worst life may fall for it
        record["sum_life_gain"] = _gain(solution, optimised, original, "sum_life_kh")
    if not original.feasible:
        slowed, why = slowed_original(problem)
        record["slowed_original"] = None if slowed is None else {
            "motion_time_s": slowed.motion_time_s, "evaluation": slowed.evaluation.to_dict(),
            "worst_life_gain": _gain(solution, optimised, slowed.evaluation)}
        record["no_feasible_baseline"] = why
    return record


def write_solution_outputs(out: Path, problem, solution, original: Evaluation, optimised: Evaluation,
                           with_figures: bool, record: dict | None = None) -> list[str]:
    """The evaluator's samples of the re-timing at its rate (trajectory_1khz.csv at 1 kHz,
    trajectory_file_name) and solution.json (`record`, default solution_record's) in out/, and
    with_figures the paper's Figs. 3, 6, 7 (joints.png, torques.png, costs.png); the names written."""
    from . import figures
    out = Path(out)
    trajectory = trajectory_file_name(optimised.rate_hz)
    write_frame(out / trajectory, trace_frame(optimised))
    write_json(out / "solution.json", record or solution_record(problem, solution, original, optimised))
    names = [trajectory, "solution.json"]
    if with_figures:
        figures.joint_trajectories(original, optimised, out / "joints.png")
        figures.torques_against_limits(problem, original, optimised, out / "torques.png")
        figures.costs(problem, original, optimised, out / "costs.png")
        names += ["joints.png", "torques.png", "costs.png"]
    return names
