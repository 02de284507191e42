"""Batch jobs: what one job names, how a jobs file is read, and the key that makes a job
idempotent.

A jobs file is TOML (a [defaults] table and one [[job]] table per job) or CSV (one row per
job, the same field names as columns, `options` as JSON text):

    [defaults]                    # optional: every job starts from these
    solver = "convex"
    K = 50

    [[job]]
    name = "cell3-weld"           # unique; the job's folder is <batch out>/<name> unless `out` is given
    motion = "weld.csv"           # or problem = "m16ib-xz" (a catalog case), or waypoints = "path.csv"
    robot = "cell3.toml"          # needed with motion or waypoints: a TOML, or m16ib / planar2
    cycle_time_s = 2.1            # default: the motion's own duration
    objective = "worst"
    options = { interior = 3 }    # back-end options
    figures = false               # also write the three PNG figures (slower: matplotlib per job)

Relative paths are relative to the jobs file. The key is a SHA-256 over the job's settings, the
contents of every file it reads (robot TOML, its URDF, the motion) and pathlife's version: a
finished job whose key has not changed is not run again.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from ..models.errors import ModelError, PathlifeError
from ..models.robot import EMBEDDED_ROBOTS, urdf_named_by

SOURCES = ("problem", "motion", "waypoints")
FIELDS = {"name", "problem", "motion", "waypoints", "robot", "solver", "K", "cycle_time_s", "objective",
          "options", "out", "figures"}


class JobError(PathlifeError):
    """A jobs file or a job in it that cannot be run as written."""


@dataclass(frozen=True)
class Job:
    """One re-timing job: a source (catalog problem, motion CSV or waypoints CSV, with a robot
    TOML for the latter two), a back-end with its grid size and options, and an output folder."""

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
    options: dict = field(default_factory=dict)
    figures: bool = False

    @property
    def key(self) -> str:
        """SHA-256 of the settings, the inputs' contents and pathlife's version."""
        settings = {k: v for k, v in asdict(self).items() if k not in ("name", "out")}
        digest = hashlib.sha256(json.dumps(settings, sort_keys=True).encode())
        for path in self._input_files():
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
        digest.update(_pathlife_version().encode())
        return digest.hexdigest()

    def _input_files(self) -> list[Path]:
        files = [Path(p) for p in (self.motion, self.waypoints, self.robot) if p and Path(p).is_file()]
        if self.robot and Path(self.robot).is_file():  # the URDF the robot TOML names (not an embedded robot)
            try:
                files.append(urdf_named_by(Path(self.robot)))
            except ModelError:  # the job's run names what is wrong with the TOML
                pass
        return files


def _pathlife_version() -> str:
    try:
        return version("pathlife")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "source"


def load_jobs(path: str | Path, out_dir: str | Path) -> list[Job]:
    """The jobs of a TOML or CSV jobs file, checked: every job names one source, a known field
    set, a unique name, and files that exist. Job folders default to out_dir/<name>."""
    path = Path(path)
    if not path.is_file():
        raise JobError(f"{path}: jobs file not found")
    if path.suffix.lower() == ".toml":
        try:
            spec = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise JobError(f"{path}: not valid TOML ({exc})") from None
        defaults, tables = spec.get("defaults", {}), spec.get("job", [])
        if not isinstance(tables, list) or not tables:
            raise JobError(f"{path}: no [[job]] tables")
    elif path.suffix.lower() == ".csv":
        with path.open(newline="") as handle:
            tables = [{k: v for k, v in row.items() if v not in (None, "")} for row in csv.DictReader(handle)]
        defaults = {}
        if not tables:
            raise JobError(f"{path}: no job rows")
    else:
        raise JobError(f"{path}: a jobs file is .toml or .csv")
    jobs = [_job({**defaults, **table}, path, Path(out_dir), i + 1) for i, table in enumerate(tables)]
    names = [job.name for job in jobs]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise JobError(f"{path}: job names must be unique; repeated: {', '.join(duplicates)}")
    return jobs


def _job(table: dict, jobs_file: Path, out_dir: Path, number: int) -> Job:
    where = f"{jobs_file} job #{number}"
    unknown = sorted(set(table) - FIELDS)
    if unknown:
        raise JobError(f"{where}: unknown field(s) {unknown}; known: {sorted(FIELDS)}")
    name = str(table.get("name", f"job{number:04d}"))
    where = f"{where} ('{name}')"
    sources = [s for s in SOURCES if table.get(s)]
    if len(sources) != 1:
        raise JobError(f"{where}: give exactly one of {', '.join(SOURCES)}; got {sources or 'none'}")
    if table.get("robot") and sources[0] == "problem":
        raise JobError(f"{where}: 'robot' goes with 'motion' or 'waypoints' (a catalog problem brings its own robot)")
    if sources[0] != "problem" and not table.get("robot"):
        raise JobError(f"{where}: '{sources[0]}' needs 'robot' (the robot's TOML, models/README.md, or "
                       f"{' or '.join(EMBEDDED_ROBOTS)})")
    files = {}
    for key in ("motion", "waypoints", "robot"):
        if table.get(key):
            file = (jobs_file.parent / str(table[key])).resolve()
            if key == "robot" and table[key] in EMBEDDED_ROBOTS and not file.is_file():
                files[key] = table[key]
                continue
            if not file.is_file():
                raise JobError(f"{where}: {key} file '{table[key]}' not found (looked at {file})")
            files[key] = str(file)
    options = table.get("options", {})
    if isinstance(options, str):
        try:
            options = json.loads(options)
        except json.JSONDecodeError:
            raise JobError(f"{where}: 'options' must be a JSON object, got {options!r}") from None
    if not isinstance(options, dict):
        raise JobError(f"{where}: 'options' must be a table of back-end options, got {options!r}")
    try:
        K = int(table.get("K", 100))
        cycle = table.get("cycle_time_s")
        cycle = None if cycle is None else float(cycle)
    except (TypeError, ValueError):
        raise JobError(f"{where}: K must be an integer and cycle_time_s a number of seconds") from None
    if cycle is not None and not (math.isfinite(cycle) and cycle > 0):
        raise JobError(f"{where}: cycle_time_s must be a positive number of seconds, got {cycle!r}")
    figures = table.get("figures", False)
    if isinstance(figures, str):
        figures = figures.strip().lower() in ("1", "true", "yes")
    out = table.get("out")
    out = str((jobs_file.parent / out).resolve()) if out else str((out_dir / name).resolve())
    return Job(name=name, out=out, problem=table.get("problem"), solver=str(table.get("solver", "convex")), K=K,
               cycle_time_s=cycle, objective=table.get("objective"), options=options, figures=bool(figures), **files)
