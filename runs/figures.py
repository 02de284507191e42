"""Figures a person would rather look at than read (matplotlib, written as PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..problems.evaluate import Evaluation, joint_label  # noqa: E402
from ..problems.problem import Problem  # noqa: E402

ORIGINAL = dict(color="tab:blue", lw=1.4, label="original")
OPTIMISED = dict(color="tab:red", lw=1.4, ls="--", label="life-optimal")


def _grid(n: int, title: str):
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False, sharex=True)
    fig.suptitle(title)
    return fig, axes.ravel()


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def joint_trajectories(original: Evaluation, optimised: Evaluation, path: Path) -> Path:
    """The paper's Fig. 3: joint positions over time, original vs life-optimal."""
    n = original.trace.q_rad.shape[1]
    fig, axes = _grid(n, "Joint trajectories")
    for j, ax in enumerate(axes[:n]):
        for ev, style in ((original, ORIGINAL), (optimised, OPTIMISED)):
            ax.plot(ev.trace.t_s, ev.trace.q_rad[:, j], **style)
        ax.set_title(joint_label(j))
        ax.set_ylabel("q [rad]")
    for ax in axes[n:]:
        ax.axis("off")
    axes[0].legend(fontsize=8)
    for ax in axes[max(n - 3, 0):n]:
        ax.set_xlabel("t [s]")
    return _save(fig, path)


def torques_against_limits(problem: Problem, original: Evaluation, optimised: Evaluation, path: Path) -> Path:
    """Drive torque over its limit, per joint: where the optimum rides the limits."""
    limit = problem.robot.torque_max_nm
    n = limit.size
    fig, axes = _grid(n, "Drive torque / limit")
    for j, ax in enumerate(axes[:n]):
        for ev, style in ((original, ORIGINAL), (optimised, OPTIMISED)):
            ax.plot(ev.trace.t_s, ev.trace.tau_drv_nm[:, j] / limit[j], **style)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(-1.0, color="k", lw=0.8)
        ax.set_title(joint_label(j))
        ax.set_ylim(-1.15, 1.15)
    for ax in axes[n:]:
        ax.axis("off")
    axes[0].legend(fontsize=8)
    return _save(fig, path)


def _damage_rate(problem: Problem, ev: Evaluation, j: int) -> np.ndarray:
    """|qd| |tau_out|^c / lambda [1/h]: damage per second of motion."""
    return problem.robot.reducers[j].damage_density(ev.trace.qd_rad_s[:, j], ev.trace.tau_out_nm[:, j])


def costs(problem: Problem, original: Evaluation, optimised: Evaluation, path: Path) -> Path:
    """The paper's Figs. 6 and 7: instantaneous and cumulative reducer cost per life joint."""
    joints = list(problem.life_joints)
    fig, axes = plt.subplots(2, len(joints), figsize=(4.2 * len(joints), 5.6), squeeze=False, sharex=True)
    fig.suptitle("Reducer cost: instantaneous (top), cumulative share of one cycle's damage (bottom)")
    for k, j in enumerate(joints):
        for ev, style in ((original, ORIGINAL), (optimised, OPTIMISED)):
            rate = _damage_rate(problem, ev, j)
            cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(ev.trace.t_s))])
            axes[0, k].plot(ev.trace.t_s, rate, **style)
            axes[1, k].plot(ev.trace.t_s, cumulative, **style)
        axes[0, k].set_title(joint_label(j))
        axes[0, k].set_ylabel("damage rate [1/h]")
        axes[1, k].set_ylabel("damage [s/h]")
        axes[1, k].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    return _save(fig, path)


def pareto(rows: list[dict], original_cycle_s: float, original_life_kh: float, path: Path, title: str) -> Path:
    """Evaluated worst-case life against cycle time, the original trajectory marked."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ok = [r for r in rows if r["feasible"]]
    ax.plot([r["cycle_time_s"] for r in ok], [r["worst_life_kh"] for r in ok], "o-", color="tab:red",
            label="life-optimal (evaluated at 1 kHz)")
    bad = [r for r in rows if not r["feasible"]]
    if bad:
        ax.plot([r["cycle_time_s"] for r in bad], [0.0] * len(bad), "x", color="grey", label="no solution")
    ax.plot([original_cycle_s], [original_life_kh], "s", color="tab:blue", ms=8, label="original")
    ax.set_xlabel("cycle time [s]")
    ax.set_ylabel("worst-case reducer life [kh]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def _tcp(problem: Problem, ev: Evaluation) -> np.ndarray:
    """TCP positions (m) along the evaluator's samples, by forward kinematics."""
    return np.array([problem.robot.tool_pose(q).translation for q in ev.trace.q_rad])


def tcp_positions(problem: Problem, original: Evaluation, optimised: Evaluation, path: Path) -> Path:
    """The paper's Fig. 4: TCP x, y, z over time, original vs life-optimal (same path, new timing)."""
    fig, axes = plt.subplots(1, 3, figsize=(12.6, 3.2), sharex=True)
    fig.suptitle("TCP position")
    for ev, style in ((original, ORIGINAL), (optimised, OPTIMISED)):
        p = _tcp(problem, ev)
        for k, ax in enumerate(axes):
            ax.plot(ev.trace.t_s, p[:, k], **style)
    for k, ax in enumerate(axes):
        ax.set_title("xyz"[k])
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{'xyz'[k]} [m]")
    axes[0].legend(fontsize=8)
    return _save(fig, path)


def point_to_point(problem: Problem, original: Evaluation, optimised: Evaluation, path: Path,
                   every_s: float = 0.1) -> Path:
    """The paper's Fig. 5: where the TCP is at the same instants on the two timings (x-z plane)."""
    p0, p1 = _tcp(problem, original), _tcp(problem, optimised)
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    ax.plot(p0[:, 0], p0[:, 2], color="lightgrey", lw=3, label="path")
    step = max(1, int(round(every_s * original.rate_hz)))
    idx = np.arange(0, min(len(p0), len(p1)), step)
    for k in idx:
        ax.plot([p0[k, 0], p1[k, 0]], [p0[k, 2], p1[k, 2]], color="k", lw=0.6)
    ax.plot(p0[idx, 0], p0[idx, 2], "o", color="tab:blue", ms=4, label="original")
    ax.plot(p1[idx, 0], p1[idx, 2], "o", color="tab:red", ms=4, label="life-optimal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal")
    ax.set_title(f"TCP at the same instants (every {every_s:g} s)")
    ax.legend(fontsize=8)
    return _save(fig, path)


def cpu_vs_k(frame, problem_name: str, path: Path) -> Path:
    """Median solve time against K on log-log axes, one line per back-end."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    sub = frame[(frame.problem == problem_name) & frame["success"].astype(bool)]
    for solver, runs in sub.groupby("solver", sort=False):
        med = runs.groupby("K")["solve_s"].median()
        ax.loglog(med.index, med.values, "o-", label=solver)
    ax.set_xlabel("K (grid size)")
    ax.set_ylabel("solve time [s]")
    ax.grid(alpha=0.3, which="both")
    ax.set_title(f"{problem_name}: solve time vs grid size")
    ax.legend(fontsize=8)
    return _save(fig, path)
