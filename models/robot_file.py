"""A robot TOML written from a URDF (`pathlife robot init`): what the URDF gives, filled in;
what it cannot give, a placeholder (models/schema.py) the loader refuses until it is filled.

From the URDF (pinocchio's model of it, models/urdf.py's read_urdf):
- the driven joints: the revolute (or continuous) joints on the chain from the base to the tool
  frame, in URDF order; every other movable joint (fingers, mimic joints, joints off that chain,
  a prismatic joint on it) is written to [locked] at 0 clamped into its limits (a mimic joint at
  multiplier x its primary's position + offset, its own limits applied);
- torque_max_nm = the joint's `effort`; reducer_max_rpm = its `velocity` (rad/s) in rpm, so the
  URDF's speed limit is imposed (speed limit = min(motor_max_rpm / gear_ratio, reducer_max_rpm)).
From the datasheets (placeholders): motor speed, gear ratio, rotor inertia, friction, and the
reducer's rating (rated torque, rated output speed, rated life, life exponent), from which the
loader computes lambda = life x speed x torque^c (models/reducer.py).
"""

from __future__ import annotations

import difflib
import importlib.metadata
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import ModelError
from .robot import RPM_TO_RAD_S
from .schema import PLACEHOLDER, nearest
from .urdf import _PRISMATIC, _REVOLUTE, frame_id, read_urdf

#: The distribution whose robots/ folder `--from NAME` reads, and the variable that names it in
#: the written TOML (as tests/data/ur10 and tests/data/panda do).
ROBOT_DATA_PACKAGE = "example-robot-data"
ROBOT_DATA_VARIABLE = "EXAMPLE_ROBOT_DATA"

#: What each datasheet field is and where to find it; the text of its placeholder.
DRIVE_FIELDS = {
    "motor_max_rpm": "the motor's maximum speed, rpm, from the motor datasheet",
    "gear_ratio": "the reduction ratio (motor turns per joint turn), from the reducer datasheet",
    "rotor_inertia_kgm2": "the motor's rotor inertia, kg m^2 (motor side, brake included), from the motor datasheet",
    "coulomb_friction_nm": "Coulomb friction at the joint, N m, from the reducer datasheet (no-load running "
                           "torque) or a friction identification",
    "viscous_friction_nm_s_per_rad": "viscous friction at the joint, N m s/rad, from a friction identification "
                                     "or the reducer datasheet's efficiency curves",
}
REDUCER_FIELDS = {
    "rated_torque_nm": "the reducer's rated output torque, N m, from the reducer datasheet",
    "rated_speed_rpm": "the output speed of that rating, rpm, from the reducer datasheet (RV reducers: 15)",
    "rated_life_h": "the rated life at that torque and speed, h, from the reducer datasheet (RV reducers: 6000)",
    "life_exponent": "the life exponent c, from the reducer datasheet (10/3 for RV reducers, 3 for strain-wave "
                     "gears)",
}
TORQUE_FIELD = "the drive-torque limit at the joint, N m (the URDF gives no effort limit)"


def placeholder(meaning: str) -> str:
    return f"{PLACEHOLDER} {meaning}"


@dataclass(frozen=True)
class UrdfJoint:
    """A movable joint as the URDF gives it (SI units: rad or m, N m or N, rad/s or m/s)."""

    name: str
    kind: str            # "revolute", "continuous" or "prismatic" (or pinocchio's name of another)
    effort: float
    velocity: float
    lower: float
    upper: float


@dataclass(frozen=True)
class Locked:
    """A joint `robot init` locks: at `position`, for `reason`."""

    joint: UrdfJoint
    position: float
    reason: str


def _kind(model: pin.Model, joint_id: int) -> str:
    shortname = model.joints[joint_id].shortname()
    idx_q = model.joints[joint_id].idx_q
    if shortname in _REVOLUTE:
        return "continuous" if math.isinf(model.lowerPositionLimit[idx_q]) else "revolute"
    return "prismatic" if shortname in _PRISMATIC else shortname


def _mimics(urdf_path: Path) -> dict[str, tuple[str, float, float]]:
    """{mimic joint: (primary joint, multiplier, offset)}, from pinocchio's mimic-aware model."""
    try:
        model = pin.buildModelFromUrdf(str(urdf_path), mimic=True)
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{urdf_path}: pinocchio could not read its mimic joints ({exc})") from None
    primary_at = {model.joints[j].idx_q: model.names[j] for j in range(1, model.njoints)
                  if "Mimic" not in model.joints[j].shortname()}
    found = {}
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if "Mimic" in joint.shortname():
            mimic = joint.extract()
            found[model.names[j]] = (primary_at[joint.idx_q], float(mimic.scaling), float(mimic.offset))
    return found


def split_joints(urdf_path: Path, tool_frame: str) -> tuple[list[UrdfJoint], list[Locked]]:
    """The joints a TOML for this URDF and tool frame drives (revolute joints on the chain from the
    base to the tool frame, URDF order) and the ones it locks, with why and where."""
    model = read_urdf(urdf_path)
    if not model.existFrame(tool_frame):
        frames = [frame.name for frame in model.frames if frame.name != "universe"]
        raise ModelError(f"{urdf_path}: --tool '{tool_frame}' is not a frame of the URDF{nearest(tool_frame, frames)}")
    chain = set(model.supports[model.frames[frame_id(model, tool_frame)].parentJoint]) - {0}
    if not chain:
        raise ModelError(f"{urdf_path}: no joint moves the tool frame '{tool_frame}' (it is fixed to the base); "
                         f"give --tool a frame at the end of the arm")
    mimics = _mimics(urdf_path)
    driven, locked, positions = [], [], {}
    for j in range(1, model.njoints):
        idx_q, idx_v = model.joints[j].idx_q, model.joints[j].idx_v
        joint = UrdfJoint(model.names[j], _kind(model, j), float(model.effortLimit[idx_v]),
                          float(model.velocityLimit[idx_v]), float(model.lowerPositionLimit[idx_q]),
                          float(model.upperPositionLimit[idx_q]))
        if j in chain and joint.kind in ("revolute", "continuous") and joint.name not in mimics:
            driven.append(joint)
            continue
        if joint.name in mimics:
            primary, multiplier, offset = mimics[joint.name]
            wanted = multiplier * positions.get(primary, 0.0) + offset
            reason = f"mimic of {primary} (x {multiplier:g} + {offset:g})"
        else:
            wanted = 0.0
            reason = (f"{joint.kind} joint on the chain to '{tool_frame}': pathlife drives revolute joints only, "
                      f"so the path keeps it here" if j in chain else f"off the chain to '{tool_frame}'")
        position = float(np.clip(wanted, joint.lower, joint.upper))
        positions[joint.name] = position
        locked.append(Locked(joint, position, reason))
    return driven, locked


def _line(assignment: str, comment: str = "") -> str:
    """`key = value` with its comment aligned (or alone when it is long)."""
    return f"{assignment:<38} # {comment}" if comment else assignment


def _value(x) -> str:
    """A TOML literal: repr of a float (finite), json of a string (a TOML basic string)."""
    return json.dumps(x) if isinstance(x, str) else repr(float(x))


def robot_toml(urdf_path: Path, urdf_ref: str, tool_frame: str, payload_kg: float | None,
               header: list[str]) -> str:
    """The commented robot TOML for this URDF: `urdf_ref` is how the file names the URDF, `header`
    comment lines to put first (where the URDF came from)."""
    if payload_kg is not None and not (math.isfinite(payload_kg) and payload_kg > 0):
        raise ModelError(f"--payload-kg {payload_kg!r}: give the payload's mass in kg, > 0")
    driven, locked = split_joints(urdf_path, tool_frame)
    out = [f"# {line}" for line in header] + [
        "# Written by `pathlife robot init`; schema: models/README.md. Every value that reads",
        f'# "{PLACEHOLDER} ..." is still to be filled from a datasheet: the loader refuses the file until',
        "# none is left (`pathlife robot check` lists them and shows what the loader makes of the rest).",
        "",
        "[robot]",
        _line(f"name = {_value(urdf_path.stem)}", "free text"),
        _line(f"urdf = {_value(urdf_ref)}"),
        _line(f"tool_frame = {_value(tool_frame)}", "the TCP, a frame of the URDF"),
        ""]
    if locked:
        out.append("[locked]                               # URDF joints held still: name = position (rad, or m)")
        for lock in locked:
            unit = "m" if lock.joint.kind == "prismatic" else "rad"
            out.append(_line(f"{lock.joint.name} = {_value(lock.position)}",
                             f"{lock.joint.kind}, {lock.joint.lower:g}..{lock.joint.upper:g} {unit}; {lock.reason}"))
        out.append("")
    if payload_kg is None:
        out += ["# [payload]                            # a rigid body carried at the tool frame, e.g.",
                "# mass_kg = 5.0", "# com_m = [0.0, 0.0, 0.05]                # in the tool frame",
                "# inertia_kgm2 = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]   # about the COM"]
    else:
        out += ["[payload]", _line(f"mass_kg = {_value(payload_kg)}", "--payload-kg"),
                _line("com_m = [0.0, 0.0, 0.0]", "in the tool frame: where its centre of mass is"),
                _line("inertia_kgm2 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
                      "ixx, iyy, izz, ixy, ixz, iyz about the COM (0: a point mass)")]
    for joint in driven:
        out += ["", "[[joint]]", _line(f"name = {_value(joint.name)}", f"{joint.kind}, position "
                                       f"{joint.lower:g}..{joint.upper:g} rad (URDF)")]
        if joint.effort > 0:
            out.append(_line(f"torque_max_nm = {_value(joint.effort)}", "the URDF's effort limit"))
        else:
            out.append(f"torque_max_nm = {_value(placeholder(TORQUE_FIELD))}")
        if joint.velocity > 0:
            out.append(_line(f"reducer_max_rpm = {_value(joint.velocity / RPM_TO_RAD_S)}",
                             f"the URDF's velocity limit, {joint.velocity:g} rad/s, in rpm at the joint"))
        out += [f"{key} = {_value(placeholder(meaning))}" for key, meaning in DRIVE_FIELDS.items()]
        out += ["# accel_max_rad_s2 = 10.0                # optional |qdd| limit",
                "# jerk_max_rad_s3 = 200.0                # optional |d qdd/dt| limit",
                "# torque_rate_max_nm_s = 5000.0          # optional |d tau_drv/dt| limit",
                "[joint.reducer]                        # delete it for a joint without life data (not optimised)",
                "# model = \"RV-40E\"                       # optional, free text"]
        out += [f"{key} = {_value(placeholder(meaning))}" for key, meaning in REDUCER_FIELDS.items()]
    return "\n".join(out) + "\n"


def robot_data_urdfs() -> tuple[Path, dict[str, str]]:
    """The robots/ folder of the installed example-robot-data and {name: URDF path under it}:
    a name is the URDF's file name without `.urdf` and a `_robot` suffix ("ur10", "panda"); one
    that two URDFs share is given as "<folder>/<name>" for each."""
    try:
        dist = importlib.metadata.distribution(ROBOT_DATA_PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        raise ModelError(f"--from needs the {ROBOT_DATA_PACKAGE} package: pip install \"pathlife[robots]\"") from None
    files = [str(f) for f in dist.files or () if str(f).endswith(".urdf") and "/robots/" in str(f)]
    if not files:
        raise ModelError(f"--from: the installed {ROBOT_DATA_PACKAGE} has no robots/ folder with URDFs")
    prefix = files[0][:files[0].index("/robots/") + len("/robots/")]
    root = Path(dist.locate_file(prefix))
    relative = sorted(f[len(prefix):] for f in files if f.startswith(prefix))
    by_name: dict[str, list[str]] = {}
    for path in relative:
        by_name.setdefault(Path(path).stem.removesuffix("_robot"), []).append(path)
    names = {}
    for name, paths in by_name.items():
        for path in paths:
            names[name if len(paths) == 1 else f"{path.split('/')[0]}/{name}"] = path
    return root, names


def from_robot_data(name: str) -> tuple[Path, str, list[str]]:
    """(URDF path, how the TOML names it, header lines) of example-robot-data's robot `name`."""
    root, names = robot_data_urdfs()
    if name not in names:
        close = difflib.get_close_matches(name, list(names), n=1, cutoff=0.6)
        hint = f"did you mean '{close[0]}'? " if close else ""
        raise ModelError(f"--from {name!r}: {ROBOT_DATA_PACKAGE} has no such robot; {hint}"
                         f"it has: {', '.join(sorted(names))}")
    relative = names[name]
    return root / relative, f"${{{ROBOT_DATA_VARIABLE}}}/{relative}", [
        f"{name} from {ROBOT_DATA_PACKAGE} ({relative}). Set {ROBOT_DATA_VARIABLE} to the package's robots/",
        f"folder before loading this file, here: export {ROBOT_DATA_VARIABLE}={root}"]


def from_urdf_file(urdf_path: Path, toml_folder: Path) -> tuple[Path, str, list[str]]:
    """(URDF path, how a TOML in `toml_folder` names it: relative to that folder, the loader's
    rule; absolute where the two share no folder but the root, or sit on different drives;
    header lines)."""
    if not urdf_path.is_file():
        raise ModelError(f"{urdf_path}: URDF not found")
    urdf, folder = urdf_path.resolve(), toml_folder.resolve()
    try:
        shared = Path(os.path.commonpath([urdf, folder]))
    except ValueError:   # different drives
        shared = None
    reference = urdf.as_posix() if shared is None or shared == Path(shared.anchor) else \
        Path(os.path.relpath(urdf, folder)).as_posix()
    return urdf_path, reference, [f"Robot file for {urdf_path.name}."]
