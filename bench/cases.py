"""The bench's cases: the embedded catalog, and real arms the repository brings in tests/data
(robot TOMLs with invented drives for URDFs of example-robot-data, the optional dependency
`pathlife[robots]`, and joint motions; tests/data/<arm>/README.md says how they were made).

A real arm is only measured where its data is at hand: `unavailable(name)` says why not
(example-robot-data not installed, or the bench running outside a clone of the repository),
and the runner records that reason in the arm's rows instead of failing the whole bench.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path

from ..models.errors import ModelError, PathlifeError
from ..problems.catalog import CATALOG, load_problem
from ..problems.problem import Problem


def _data_folder() -> Path:
    """The clone's tests/data: beside the package where it runs from the clone (an editable
    install), else under the working directory (the clone, with the package installed into a
    virtual environment: `pip install .` copies no test data)."""
    for root in (Path(__file__).resolve().parents[1], Path.cwd()):
        if (root / "tests" / "data").is_dir():
            return root / "tests" / "data"
    return Path(__file__).resolve().parents[1] / "tests" / "data"


#: Where the repository keeps the real arms' files.
DATA = _data_folder()
#: Real-arm cases: name -> (robot TOML, motion CSV), relative to DATA.
REAL_ARMS = {"ur10-rest-to-rest": ("ur10/ur10.toml", "ur10/ur10_rest_to_rest.csv"),
             "panda-rest-to-rest": ("panda/panda.toml", "panda/panda_rest_to_rest.csv")}


def known(name: str) -> bool:
    return name in CATALOG or name in REAL_ARMS


def unavailable(name: str) -> str:
    """Why case `name` cannot be measured here ('' if it can)."""
    if name not in REAL_ARMS:
        return ""
    from ..models.robot_file import ROBOT_DATA_VARIABLE, robot_data_urdfs
    missing = [str(DATA / f) for f in REAL_ARMS[name] if not (DATA / f).is_file()]
    if missing:
        return f"its files are not here ({', '.join(missing)}): run the bench from a clone of the repository"
    if ROBOT_DATA_VARIABLE not in os.environ:
        try:
            robot_data_urdfs()
        except ModelError as exc:
            return f"its URDF comes from example-robot-data: {exc}"
    return ""


@cache
def bench_problem(name: str) -> Problem:
    """The Problem of case `name` (built once per process); PathlifeError if it is unknown or
    unavailable (the reason)."""
    if name in CATALOG:
        return load_problem(name)
    if name not in REAL_ARMS:
        raise PathlifeError(f"unknown bench case {name!r}; the catalog has {', '.join(sorted(CATALOG))}, "
                            f"the real arms {', '.join(REAL_ARMS)}")
    why = unavailable(name)
    if why:
        raise PathlifeError(f"bench case {name!r} is unavailable: {why}")
    from ..models.robot_file import ROBOT_DATA_VARIABLE, robot_data_urdfs
    from ..problems.source import problem_from_source
    os.environ.setdefault(ROBOT_DATA_VARIABLE, str(robot_data_urdfs()[0]))   # the TOMLs name their URDF by it
    robot, motion = (DATA / f for f in REAL_ARMS[name])
    return problem_from_source(motion=str(motion), robot=str(robot)).replace(name=name)
