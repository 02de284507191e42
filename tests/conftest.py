from pathlib import Path

import numpy as np
import pytest

from pathlife.models import ModelError, RobotModel
from pathlife.models.robot_file import robot_data_urdfs
from pathlife.problems import load_problem

#: tests/data: robot TOMLs and motions the tests bring.
DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def m16ib() -> RobotModel:
    return RobotModel.m16ib()


@pytest.fixture(scope="session")
def xz():
    """The paper's case study on the M-16iB (built once per test session)."""
    return load_problem("m16ib-xz")


@pytest.fixture(scope="session")
def planar():
    """The small two-joint embedded case (built once per test session)."""
    return load_problem("planar2-swing")


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def _example_robot_data_dir() -> Path | None:
    """The robots/ folder of the installed example-robot-data package (a test extra), or None."""
    try:
        return robot_data_urdfs()[0]
    except ModelError:
        return None


@pytest.fixture(scope="session")
def example_robot_data() -> Path:
    """The robots/ folder of example-robot-data, exported as EXAMPLE_ROBOT_DATA for the whole
    session: the test robots' TOMLs name their URDFs through it, and `pathlife` subprocesses
    inherit it. Skips where the package is not installed."""
    folder = _example_robot_data_dir()
    if folder is None:
        pytest.skip("example-robot-data is not installed (it is in the test extra: pip install -e '.[test]')")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("EXAMPLE_ROBOT_DATA", str(folder))
        yield folder


@pytest.fixture(scope="session")
def ur10_toml(example_robot_data) -> Path:
    """The UR10 of example-robot-data with invented drives (tests/data/ur10/README.md)."""
    return DATA / "ur10" / "ur10.toml"


@pytest.fixture(scope="session")
def ur10(ur10_toml) -> RobotModel:
    return RobotModel.from_toml(ur10_toml)


@pytest.fixture(scope="session")
def ur10_motion_csv() -> Path:
    """A 3 s rest-to-rest joint motion of the UR10 (t, q1..q6 at 100 Hz), within its limits."""
    return DATA / "ur10" / "ur10_rest_to_rest.csv"


@pytest.fixture(scope="session")
def panda_toml(example_robot_data) -> Path:
    """The Panda of example-robot-data as it ships (hand, two prismatic fingers, one a mimic
    joint), seven driven joints, the fingers locked; invented drives (tests/data/panda/README.md)."""
    return DATA / "panda" / "panda.toml"


@pytest.fixture(scope="session")
def panda(panda_toml) -> RobotModel:
    return RobotModel.from_toml(panda_toml)


@pytest.fixture(scope="session")
def panda_motion_csv() -> Path:
    """A 3 s rest-to-rest joint motion of the Panda (t, q1..q7 at 100 Hz), within its limits."""
    return DATA / "panda" / "panda_rest_to_rest.csv"


#: The motions each real arm has in tests/data/<arm>/<arm>_<kind>.csv (t, q1..qn at 100 Hz, within
#: its limits): rest to rest, through a via point (rest at the ends, moving at the via point),
#: and a segment with moving ends (the middle 1.8 s of the rest-to-rest move).
MOTION_KINDS = ("rest_to_rest", "via_point", "moving_ends")


@pytest.fixture(scope="session")
def real_arm_motions(example_robot_data) -> dict[str, dict[str, Path]]:
    """{"ur10" | "panda": {kind: motion CSV}} for the kinds in MOTION_KINDS; the TOMLs are
    tests/data/<arm>/<arm>.toml (fixtures ur10_toml, panda_toml)."""
    return {arm: {kind: DATA / arm / f"{arm}_{kind}.csv" for kind in MOTION_KINDS} for arm in ("ur10", "panda")}
