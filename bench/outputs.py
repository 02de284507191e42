"""Writing results: every file is written to a temporary name and renamed into place, so an
interrupted or failed run leaves no partial file behind."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import pandas as pd

from ..problems.evaluate import Evaluation
from .report import robot_record


def write_atomic(path: Path, writer) -> Path:
    """Call writer(tmp_path), then rename tmp_path to path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        writer(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_json(path: Path, data) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))


def write_frame(path: Path, frame: pd.DataFrame) -> Path:
    return write_atomic(path, lambda tmp: frame.to_csv(tmp, index=False))


def trace_frame(evaluation: Evaluation) -> pd.DataFrame:
    """The evaluator's 1 kHz samples: t, s, sd, sdd, then q, qd, tau_out, tau_drv per joint."""
    tr = evaluation.trace
    columns = {"t_s": tr.t_s, "s": tr.s, "sd_per_s": tr.sd, "sdd_per_s2": tr.sdd}
    for prefix, unit, values in (("q", "rad", tr.q_rad), ("qd", "rad_s", tr.qd_rad_s),
                                 ("tau_out", "nm", tr.tau_out_nm), ("tau_drv", "nm", tr.tau_drv_nm)):
        for j in range(values.shape[1]):
            columns[f"{prefix}{j + 1}_{unit}"] = values[:, j]
    return pd.DataFrame(columns)


def solution_record(problem, solution, original: Evaluation, optimised: Evaluation) -> dict:
    """The JSON of one solve (`pathlife solve --json`, solution.json): the solver's status and
    times, the evaluator's verdict on the original and on the re-timing, the worst-life gain."""
    gain = optimised.worst_life_kh / original.worst_life_kh - 1.0 if solution.success else 0.0
    return {"problem": problem.name, "robot": robot_record(problem.robot), "solver": solution.solver,
            "status": solution.status.value, "message": solution.message, "K": solution.K,
            "setup_s": solution.setup_s, "solve_s": solution.solve_s, "nit": solution.nit,
            "original": original.to_dict(), "optimized": optimised.to_dict(), "worst_life_gain": gain}


def write_solution_outputs(out: Path, problem, solution, original: Evaluation, optimised: Evaluation,
                           with_figures: bool) -> list[str]:
    """trajectory_1khz.csv and solution.json in out/, and with_figures the paper's Figs. 3, 6, 7
    (joints.png, torques.png, costs.png); the names written."""
    from . import figures
    out = Path(out)
    write_frame(out / "trajectory_1khz.csv", trace_frame(optimised))
    write_json(out / "solution.json", solution_record(problem, solution, original, optimised))
    names = ["trajectory_1khz.csv", "solution.json"]
    if with_figures:
        figures.joint_trajectories(original, optimised, out / "joints.png")
        figures.torques_against_limits(problem, original, optimised, out / "torques.png")
        figures.costs(problem, original, optimised, out / "costs.png")
        names += ["joints.png", "torques.png", "costs.png"]
    return names
