"""How large a request may be: caps on the files the loaders read, and an estimate of the
memory a solve needs, checked before anything is allocated.

Files: a loader reads a file only if it is a regular file no larger than its cap (a device
such as /dev/zero, a fifo or a folder is refused at once, not read until memory runs out).

Memory: `solve_memory_bytes` is an upper estimate of the arrays a solve keeps alive, from the
sizes that scale them (grid size K, check points per interval, DP speed levels, the
evaluator's samples = cycle time x rate). `check_solve_size` refuses a request whose estimate
exceeds the memory available, naming the parameter that dominates it and the largest value of
it that fits. The coefficients are bytes per element of the largest structures each back-end
builds, rounded up; they are meant to catch requests that are orders of magnitude too large
(K = 1e9, a cycle time of 1e9 s), not to predict a solve's footprint closely.

Pure arithmetic and the standard library only: the loaders in models/ and problems/, the
solvers and the command line all call it.
"""

from __future__ import annotations

import math
import os
import stat
from collections.abc import Callable
from pathlib import Path

from .errors import PathlifeError

#: The largest file each loader reads [bytes]. A robot TOML is a page of drive data; a URDF
#: text names its meshes rather than holding them; a motion CSV at 1 kHz for an hour of a
#: 7-axis arm is a few hundred MB; a jobs file of 100 000 jobs is a few tens of MB.
FILE_CAPS_BYTES = {"robot TOML": 1 << 20, "URDF": 64 << 20, "CSV": 512 << 20, "jobs file": 64 << 20}

#: Bytes per evaluator sample and joint: q, qd, qdd, f', f'', tau_out, tau_drv, jerk and their
#: temporaries in float64, for the original and the re-timed evaluation kept side by side.
EVALUATOR_BYTES_PER_SAMPLE_JOINT = 8 * 32
#: Bytes per s-grid check point and joint: the grid's coefficient arrays (about 12 float64)
#: and, for the convex model, CVXPY's canonicalised problem and Clarabel's factorisation
#: (rounded up from the growth of a convex solve's peak memory with K).
S_GRID_BYTES_PER_POINT_JOINT = {"convex": 32 << 10, "dp": 8 * 16}
#: Bytes per DP transition (interval x level x next level): its time (float32) and one
#: damage (float32) per life joint, counted as if every joint had a reducer.
DP_BYTES_PER_TRANSITION_JOINT = 4
#: Bytes per time-grid check point and joint for the sparse back-ends (Jacobian nonzeros,
#: the QP's or IPOPT's factorisation fill, CasADi's expression graph): not measured apart,
#: taken as the convex model's.
TIME_GRID_BYTES_PER_POINT_JOINT = S_GRID_BYTES_PER_POINT_JOINT["convex"]
#: The dense back-ends keep the Jacobian (rows x variables) and a Hessian (variables^2) dense.
DENSE_TIME_GRID = ("sqp-dense", "slsqp")
#: Variables per time-grid step (s, sd, sdd, dt of the transcription) for the dense estimate.
TIME_GRID_VARIABLES_PER_STEP = 4


class SizeError(PathlifeError):
    """A request or a file too large for this machine or for a loader's cap."""


def checked_file(path: str | Path, what: str, cap_key: str) -> Path:
    """`path` if it is a regular file within FILE_CAPS_BYTES[cap_key]; else a one-line error
    (what: how the message names it, e.g. "motion file"). A missing file raises
    FileNotFoundError, as open() would, so each loader keeps its own not-found message."""
    path = Path(path)
    info = os.stat(path)                      # FileNotFoundError passes through
    if stat.S_ISDIR(info.st_mode):
        raise SizeError(f"{path}: the {what} is a folder; give the path of a file")
    if not stat.S_ISREG(info.st_mode):
        raise SizeError(f"{path}: the {what} is not a regular file (a device, fifo or socket is not read)")
    cap = FILE_CAPS_BYTES[cap_key]
    if info.st_size > cap:
        raise SizeError(f"{path}: the {what} is {_size(info.st_size)}, more than the {_size(cap)} a {cap_key} "
                        f"may have")
    return path


def read_capped_text(path: str | Path, what: str, cap_key: str) -> str:
    """The text of a file that `checked_file` accepts."""
    return checked_file(path, what, cap_key).read_text()


def available_memory_bytes() -> int:
    """Memory a new allocation can use now: MemAvailable on Linux, else the physical memory."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def evaluator_bytes(n_joints: int, horizon_s: float, rate_hz: float) -> float:
    """The evaluator's arrays for a horizon sampled at rate_hz."""
    return (horizon_s * rate_hz + 1.0) * (n_joints + 1) * EVALUATOR_BYTES_PER_SAMPLE_JOINT


def solve_memory_bytes(solver: str, n_joints: int, K: float, options: dict, horizon_s: float,
                       rate_hz: float = 1000.0) -> dict[str, float]:
    """Estimated bytes of one solve, by the parameter that scales each part: {"K": grid,
    "levels": DP table, "cycle time": evaluator}. options: the back-end's merged options."""
    interior = options.get("interior", 1 if solver == "dp" else 3) or 0
    parts = {"cycle time": evaluator_bytes(n_joints, horizon_s, rate_hz)}
    points = K * (interior + 2) * n_joints
    if solver in S_GRID_BYTES_PER_POINT_JOINT:
        parts["K"] = points * S_GRID_BYTES_PER_POINT_JOINT[solver]
    elif solver in DENSE_TIME_GRID:
        variables = TIME_GRID_VARIABLES_PER_STEP * K
        parts["K"] = 8.0 * variables * (variables + 2 * K * (interior + 1) * n_joints)
    else:
        parts["K"] = points * TIME_GRID_BYTES_PER_POINT_JOINT
    if solver == "dp":
        levels = options.get("levels") or 0
        parts["levels"] = K * levels * levels * (n_joints + 1) * DP_BYTES_PER_TRANSITION_JOINT
    return parts


def check_solve_size(solver: str, n_joints: int, K: float, options: dict, horizon_s: float,
                     rate_hz: float = 1000.0, available_bytes: int | None = None) -> None:
    """Raise SizeError when the estimate of a solve exceeds the memory available, naming the
    part that dominates and the largest value of its parameter that fits."""
    available = available_memory_bytes() if available_bytes is None else available_bytes

    def total(**change) -> float:
        args = {"K": K, "options": options, "horizon_s": horizon_s, "rate_hz": rate_hz, **change}
        return sum(solve_memory_bytes(solver, n_joints, **args).values())

    if total() <= available:
        return
    parts = solve_memory_bytes(solver, n_joints, K, options, horizon_s, rate_hz)
    worst = max(parts, key=parts.get)
    if worst == "K":
        largest = _largest_fitting(lambda k: total(K=k), 2, K, available)
        change = f"the largest K that fits is {int(largest)}"
    elif worst == "levels":
        largest = _largest_fitting(lambda m: total(options={**options, "levels": int(m)}), 3, options["levels"],
                                   available)
        change = f"the largest DP levels that fits is {int(largest)}"
    else:
        horizon = _largest_fitting(lambda h: total(horizon_s=h), 0, horizon_s, available, whole=False)
        change = f"the longest cycle time that fits (judged at {rate_hz:g} Hz) is {horizon:.4g} s"
    raise SizeError(f"{solver} at K = {K:g} on a cycle of {horizon_s:g} s needs about {_size(total())} for its "
                    f"{worst}, more than the {_size(available)} available; {change}")


def check_evaluation_size(n_joints: int, horizon_s: float, rate_hz: float, flag: str = "--rate-hz",
                          available_bytes: int | None = None) -> None:
    """Raise SizeError when sampling horizon_s at rate_hz cannot fit (`pathlife evaluate`)."""
    available = available_memory_bytes() if available_bytes is None else available_bytes
    need = evaluator_bytes(n_joints, horizon_s, rate_hz)
    if need > available:
        rate = _largest_fitting(lambda r: evaluator_bytes(n_joints, horizon_s, r), 0, rate_hz, available, whole=False)
        raise SizeError(f"{flag} {rate_hz:g} over {horizon_s:g} s needs about {_size(need)}, more than the "
                        f"{_size(available)} available; the largest {flag} that fits is {rate:.4g}")


def _largest_fitting(cost: Callable[[float], float], low: float, high: float, available: float, *,
                     whole: bool = True) -> float:
    """The largest x in [low, high] with cost(x) <= available (cost increasing), by bisection;
    low when even that does not fit."""
    if cost(low) > available:
        return low
    for _ in range(200):
        middle = math.floor((low + high) / 2) if whole else 0.5 * (low + high)
        if middle <= low or high - low <= (1 if whole else 1e-9 * high):
            break
        low, high = (middle, high) if cost(middle) <= available else (low, middle)
    return low


def _size(n_bytes: float) -> str:
    for unit, scale in (("TB", 1 << 40), ("GB", 1 << 30), ("MB", 1 << 20), ("kB", 1 << 10)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes:.0f} bytes"
