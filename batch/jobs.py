"""Batch jobs: what one job names, how a jobs file is read and checked, and the key that makes
a job idempotent.

A jobs file is TOML (a [defaults] table and one [[job]] table per job) or CSV (one row per
job, the same field names as columns, `options` as JSON text):

    [defaults]                    # optional: every job starts from these
    solver = "convex"
    K = 50

    [[job]]
    name = "cell3-weld"           # unique; letters, digits, '.', '_', '-' (the job's folder name)
    motion = "weld.csv"           # or problem = "m16ib-xz" (a catalog case), or waypoints = "path.csv"
    robot = "cell3.toml"          # needed with motion or waypoints: a TOML, or m16ib / planar2
    cycle_time_s = 2.1            # default: the motion's own duration
    objective = "worst"
    jerk_limit = "original"       # no rougher than the original: "original" or a factor, "2x"
    torque_rate_limit = "2x"      # the drive-torque rate's own factor (default: jerk_limit's; "none")
    options = { interior = 3 }    # back-end options, checked against the back-end's rules
    figures = false               # also write the three PNG figures (plotting time in every job)
    out = "cell3/weld"            # the job's folder inside the batch folder (default: its name)
    q_start = [0.0, -0.5, 0.3, 0.0, 0.8, 0.0]   # waypoints: the IK seed, rad (or "q1,q2,...")
    blend_m = 0.05                # waypoints: corner blend distance, m

Relative input paths are relative to the jobs file. Every job writes only inside its folder,
which lies inside the batch folder: names and `out` parts that could leave it ("..", "/x",
"") are refused, as are two jobs with one folder. Everything is checked when the file is
loaded, before any job runs (JobError, exit code 2).

The key is a SHA-256 over the job's settings, the contents of every file it reads (robot
TOML, its URDF, the motion), read once when the jobs are loaded, and the code that computes
the result (a hash of pathlife's installed source and the versions of the numerical libraries
it calls): a finished job whose key has not changed is not run again; editing an input or the
code makes it run again.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import importlib
import io
import json
import math
import re
import tomllib
from dataclasses import dataclass, field, fields, replace
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from ..models.errors import ModelError, PathlifeError
from ..models.robot import EMBEDDED_ROBOTS, urdf_named_by
from ..models.sizes import checked_file, read_capped_text

SOURCES = ("problem", "motion", "waypoints")
FIELDS = {"name", "problem", "motion", "waypoints", "robot", "solver", "K", "cycle_time_s", "objective",
          "jerk_limit", "torque_rate_limit", "options", "out", "figures", "q_start", "blend_m"}
#: A job name, and every part of an `out` folder: a plain folder name that cannot climb out.
SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
#: Names in the batch folder that belong to the batch itself.
RESERVED_NAMES = {"batch_results.csv", ".batch.lock"}
#: The libraries whose versions enter every job's key (they compute or judge the result).
KEY_LIBRARIES = ("numpy", "scipy", "numba", "cvxpy", "clarabel", "pin", "casadi", "toppra", "pandas")
#: pathlife's installed packages, whose source and data files enter the key.
KEY_PACKAGES = ("models", "problems", "solvers", "runs", "batch")


class JobError(PathlifeError):
    """A jobs file or a job in it that cannot be run as written."""


@dataclass(frozen=True)
class Job:
    """One re-timing job: a source (catalog problem, motion CSV or waypoints CSV, with a robot
    TOML for the latter two), a back-end with its grid size and options, an output folder, and
    its key (computed when it was loaded)."""

    name: str
    out: str
    problem: str | None = None
    motion: str | None = None
    waypoints: str | None = None
    robot: str | None = None
    solver: str = "convex"
    K: int = 100
    cycle_time_s: float | None = None
    objective: str | None = None
    jerk_limit: str | None = None
    torque_rate_limit: str | None = None
    options: dict = field(default_factory=dict)
    figures: bool = False
    q_start: str | None = None
    blend_m: float | None = None
    key: str = ""

    def settings(self) -> dict:
        """What the result depends on besides the input files' contents and the code."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("name", "out", "key")}


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of pathlife's installed source and data files and the versions of KEY_LIBRARIES:
    it changes with any edit of the code (pathlife's own version has not) or a library upgrade."""
    digest = hashlib.sha256()
    for package in KEY_PACKAGES:
        root = Path(importlib.import_module(f"pathlife.{package}").__file__).parent
        for path in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".toml", ".urdf") and p.is_file()):
            digest.update(f"{package}/{path.relative_to(root)}".encode())
            digest.update(path.read_bytes())
    for library in KEY_LIBRARIES:
        try:
            digest.update(f"{library}={version(library)}".encode())
        except PackageNotFoundError:
            digest.update(f"{library}=absent".encode())
    return digest.hexdigest()


def load_jobs(path: str | Path, out_dir: str | Path) -> list[Job]:
    """The jobs of a TOML or CSV jobs file, checked: every job names one source, known fields of
    the right types, a safe unique name and folder, files that exist, a known back-end and
    options its rules accept. Job folders are out_dir/<out or name>."""
    path = Path(path)
    try:
        text = read_capped_text(path, "jobs file", "jobs file")
    except FileNotFoundError:
        raise JobError(f"{path}: jobs file not found") from None
    except UnicodeDecodeError:
        raise JobError(f"{path}: the jobs file is not UTF-8 text") from None
    if path.suffix.lower() == ".toml":
        try:
            spec = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise JobError(f"{path}: not valid TOML ({exc})") from None
        defaults, tables = spec.get("defaults", {}), spec.get("job", [])
        unknown = sorted(set(spec) - {"defaults", "job"})
        if unknown:
            raise JobError(f"{path}: unknown table(s) {unknown}; a jobs file has [defaults] and [[job]] tables")
        if not isinstance(defaults, dict):
            raise JobError(f"{path}: 'defaults' must be a table ([defaults]), got {defaults!r}")
        if not isinstance(tables, list) or not tables or not all(isinstance(t, dict) for t in tables):
            raise JobError(f"{path}: no [[job]] tables (each job is a [[job]] table)")
    elif path.suffix.lower() == ".csv":
        try:
            rows = csv.DictReader(io.StringIO(text))
            tables = [{k: v for k, v in row.items() if v not in (None, "")} for row in rows]
        except csv.Error as exc:
            raise JobError(f"{path}: not a readable CSV ({exc})") from None
        defaults = {}
        if not tables:
            raise JobError(f"{path}: no job rows")
        if any(None in row for row in tables):
            raise JobError(f"{path}: a row has more values than the header has columns")
    else:
        raise JobError(f"{path}: a jobs file is .toml or .csv")
    out_dir = Path(out_dir).resolve()
    seen = _Seen()
    jobs = [_job({**defaults, **table}, path, out_dir, i + 1, seen) for i, table in enumerate(tables)]
    _check_unique(jobs, path, out_dir)
    return jobs


def _check_unique(jobs: list[Job], path: Path, out_dir: Path) -> None:
    """Names unique, and no job folder equal to or inside another's (their files would mix)."""
    names = [job.name for job in jobs]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise JobError(f"{path}: job names must be unique; repeated: {', '.join(repeated)}")
    folders = sorted((Path(job.out).relative_to(out_dir).parts, job.name) for job in jobs)
    for (first, a), (second, b) in zip(folders, folders[1:], strict=False):
        if second[:len(first)] == first:
            raise JobError(f"{path}: jobs '{a}' and '{b}' would write into one folder ({'/'.join(second)}); "
                           f"give each job its own 'out'")


def _text(table: dict, key: str, where: str) -> str | None:
    value = table.get(key)
    if value is None:
        return None
    if not isinstance(value, str):
        raise JobError(f"{where}: '{key}' must be text (a string), got {value!r}")
    return value


def _safe_folder(value, key: str, where: str) -> str:
    parts = value.split("/") if isinstance(value, str) else [value]
    bad = [p for p in parts if not isinstance(p, str) or not SAFE_NAME.fullmatch(p) or p in RESERVED_NAMES]
    if bad or not parts:
        raise JobError(f"{where}: '{key}' = {value!r} is not a safe folder name: use letters, digits, '.', '_' "
                       f"and '-' (not starting with '.' or '-', at most 100 characters"
                       + (", parts separated by '/'" if key == "out" else "") + ", not batch_results.csv)")
    return "/".join(parts)


class _Seen:
    """What loading one jobs file has read: input paths resolved and checked, each file's
    digest, each robot's files; jobs share a few inputs, each is read once."""

    def __init__(self):
        self.paths: dict[tuple[Path, str], Path | None] = {}
        self.digests: dict[Path, str] = {}
        self.robot_files: dict[Path, list[Path]] = {}

    def path(self, folder: Path, value: str) -> Path | None:
        """folder / value resolved, or None when it is not a file."""
        if (folder, value) not in self.paths:
            file = (folder / value).resolve()
            self.paths[folder, value] = file if file.is_file() else None
        return self.paths[folder, value]

    def digest(self, file: Path) -> str:
        if file not in self.digests:
            self.digests[file] = hashlib.sha256(file.read_bytes()).hexdigest()
        return self.digests[file]


def _job(table: dict, jobs_file: Path, out_dir: Path, number: int, seen: _Seen) -> Job:
    where = f"{jobs_file} job #{number}"
    unknown = sorted(set(table) - FIELDS)
    if unknown:
        raise JobError(f"{where}: unknown field(s) {unknown}; known: {sorted(FIELDS)}")
    name = _safe_folder(table.get("name", f"job{number:04d}"), "name", where)
    where = f"{where} ('{name}')"
    sources = [s for s in SOURCES if table.get(s) not in (None, "")]
    if len(sources) != 1:
        raise JobError(f"{where}: give exactly one of {', '.join(SOURCES)}; got {sources or 'none'}")
    if table.get("robot") and sources[0] == "problem":
        raise JobError(f"{where}: 'robot' goes with 'motion' or 'waypoints' (a catalog problem brings its own robot)")
    if sources[0] != "problem" and not table.get("robot"):
        raise JobError(f"{where}: '{sources[0]}' needs 'robot' (the robot's TOML, models/README.md, or "
                       f"{' or '.join(EMBEDDED_ROBOTS)})")
    if sources[0] != "waypoints" and ("q_start" in table or "blend_m" in table):
        raise JobError(f"{where}: 'q_start' and 'blend_m' go with 'waypoints' (they seed and shape its IK)")
    files = {}
    for key in ("motion", "waypoints", "robot"):
        value = _text(table, key, where)
        if key == "robot" and value in EMBEDDED_ROBOTS and seen.path(jobs_file.parent, value) is None:
            files[key] = value          # an embedded robot: its files are in the code fingerprint
        elif value:
            file = seen.path(jobs_file.parent, value)
            if file is None:
                raise JobError(f"{where}: {key} file '{value}' not found (looked at "
                               f"{(jobs_file.parent / value).resolve()})")
            files[key] = str(file)
    solver = _text(table, "solver", where) or "convex"
    options = _options(table.get("options", {}), solver, where)
    K = _whole(table.get("K", 100), "K", where)
    cycle = _number(table.get("cycle_time_s"), "cycle_time_s", where)
    blend = _number(table.get("blend_m"), "blend_m", where)
    figures = table.get("figures", False)
    if isinstance(figures, str) and figures.strip().lower() in ("1", "0", "true", "false", "yes", "no"):
        figures = figures.strip().lower() in ("1", "true", "yes")
    if not isinstance(figures, bool):
        raise JobError(f"{where}: 'figures' must be true or false, got {figures!r}")
    out = out_dir / _safe_folder(table.get("out", name), "out", where)
    job = Job(name=name, out=str(out), problem=_text(table, "problem", where), solver=solver, K=K, cycle_time_s=cycle,
              objective=_text(table, "objective", where), jerk_limit=_factor(table, "jerk_limit", where),
              torque_rate_limit=_factor(table, "torque_rate_limit", where), options=options, figures=figures,
              q_start=_q_start(table.get("q_start"), where), blend_m=blend, **files)
    digest = hashlib.sha256(json.dumps(job.settings(), sort_keys=True).encode())
    for file in _input_files(job, seen):
        digest.update(file.name.encode())
        digest.update(seen.digest(file).encode())
    digest.update(code_fingerprint().encode())
    return replace(job, key=digest.hexdigest())


def _options(options, solver: str, where: str) -> dict:
    """The job's back-end options, parsed (JSON text in a CSV) and checked against the back-end's
    option rules now, so that a bad value stops the batch before any job runs."""
    from ..solvers import check_options
    if isinstance(options, str):
        try:
            options = json.loads(options)
        except json.JSONDecodeError:
            raise JobError(f"{where}: 'options' must be a JSON object, got {options!r}") from None
    if not isinstance(options, dict):
        raise JobError(f"{where}: 'options' must be a table of back-end options, got {options!r}")
    try:
        check_options(solver, options)
    except PathlifeError as exc:
        raise JobError(f"{where}: {exc}") from None
    return options


def _factor(table: dict, key: str, where: str) -> str | None:
    """A "no rougher than the original" setting as written ('original', '2x'), checked now."""
    from ..problems.smoothness import parse_factor
    value = _text(table, key, where)
    if value is not None:
        try:
            parse_factor(value, key, allow_none=key == "torque_rate_limit")
        except PathlifeError as exc:
            raise JobError(f"{where}: {exc}") from None
    return value


def _whole(value, key: str, where: str) -> int:
    if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < 2:
        raise JobError(f"{where}: '{key}' must be an integer >= 2, got {value!r}")
    return value


def _number(value, key: str, where: str) -> float | None:
    """A positive finite number (text in a CSV), or None when not given."""
    if value is None:
        return None
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise JobError(f"{where}: '{key}' must be a positive number, got {value!r}")
    return float(value)


def _q_start(value, where: str) -> str | None:
    """The IK seed as the CLI's --q-start text ("q1,q2,..."), from a list of numbers or that text."""
    if value is None:
        return None
    if isinstance(value, str):
        value = [v.strip() for v in value.split(",")]
        try:
            value = [float(v) for v in value]
        except ValueError:
            value = None
    if not isinstance(value, list) or not value or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
        raise JobError(f"{where}: 'q_start' must be a list of joint angles in rad, e.g. [0.0, -0.5, 0.3]")
    return ",".join(repr(float(v)) for v in value)


def _input_files(job: Job, seen: _Seen) -> list[Path]:
    """The files a job reads: its motion or waypoints, its robot TOML and the URDF that names
    (an embedded robot's are part of the code)."""
    files = [Path(p) for p in (job.motion, job.waypoints) if p]
    if job.robot and job.robot not in EMBEDDED_ROBOTS:
        robot = Path(job.robot)
        if robot not in seen.robot_files:
            try:
                urdf = urdf_named_by(checked_file(robot, "robot file", "robot TOML"))
            except (ModelError, UnicodeDecodeError):   # the job's run names what is wrong with it
                urdf = None
            seen.robot_files[robot] = [robot] + ([urdf] if urdf is not None and urdf.is_file() else [])
        files += seen.robot_files[robot]
    return files
