"""A URDF as it ships -> the pinocchio model of the joints a robot TOML drives.

Robot descriptions carry more than the arm: gripper fingers (often prismatic, one of them a
mimic of the other), fixed joints (pinocchio turns those into frames), continuous joints. The
TOML's [[joint]] tables name the joints that are driven; every other movable joint is locked
(pinocchio's `buildReducedModel`, which merges the bodies it carries into the parent link, so
their mass still loads the arm). A locked joint sits at its [locked] position, else at 0
clamped into its URDF limits. Joints between the base and the tool frame must be driven or
locked explicitly: locking one of them by default would silently change the path.

pathlife gives one position per driven joint (rad) and rotary drive data (N m, rpm, reducer
life), so a driven joint must be revolute. A `continuous` joint is a revolute joint without
position limits: pinocchio would represent it by (cos, sin) (nq = 2, nv = 1), so it is read as
a revolute joint whose position limits are -inf..inf (the same dynamics, one angle). Prismatic
joints can be locked but not driven: their units (m, N) do not fit the drive data.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import ModelError
from .schema import nearest

#: pinocchio's one-angle revolute joints (a URDF `revolute` or `continuous` joint read as such).
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


def read_urdf(urdf_path: Path) -> pin.Model:
    """The pinocchio model of a URDF file, `continuous` joints read as revolute joints with
    position limits -inf..inf (one angle each instead of pinocchio's cos, sin). Mimic joints
    are read as independent joints (pinocchio's default), so they can be locked or driven."""
    try:
        tree = ET.parse(urdf_path)
    except ET.ParseError as exc:
        raise ModelError(f"{urdf_path}: not a readable URDF ({exc})") from None
    unbounded = []
    for joint in tree.getroot().iter("joint"):
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
            limit.set("lower", "0")   # replaced by -inf..inf below; the URDF needs some
            limit.set("upper", "0")
            unbounded.append(joint.get("name"))
    try:
        model = pin.buildModelFromXML(ET.tostring(tree.getroot(), encoding="unicode"))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"{urdf_path}: pinocchio could not read the URDF ({exc})") from None
    for name in unbounded:
        if model.existJointName(name):
            joint = model.joints[model.getJointId(name)]
            model.lowerPositionLimit[joint.idx_q] = -math.inf
            model.upperPositionLimit[joint.idx_q] = math.inf
    return model


#: Which frame a name means where a URDF gives several frames that name (a link and the fixed
#: joint that carries it, e.g. a gripper's): the link first, then a frame of the user's, the
#: fixed joint, the joint, a sensor.
_FRAME_PREFERENCE = (pin.FrameType.BODY, pin.FrameType.OP_FRAME, pin.FrameType.FIXED_JOINT, pin.FrameType.JOINT,
                     pin.FrameType.SENSOR)


def frame_id(model: pin.Model, name: str) -> int:
    """The id of the frame `name` (_FRAME_PREFERENCE where several frames have that name:
    pinocchio's getFrameId refuses such a name unless told the type)."""
    for frame_type in _FRAME_PREFERENCE:
        if model.existFrame(name, frame_type):
            return int(model.getFrameId(name, frame_type))
    raise ModelError(f"'{name}' is not a frame of the URDF")


def _movable_joints(model: pin.Model) -> list[str]:
    return [model.names[j] for j in range(1, model.njoints)]


def driven_model(model: pin.Model, driven: list[str], locked: dict[str, float], tool_frame: str,
                 where: str) -> tuple[pin.Model, dict[str, tuple[float, str]]]:
    """The model whose joints are exactly `driven` (URDF joint names), every other movable joint
    locked: at `locked[name]` (rad or m) when given, else at 0 clamped into its limits; and the
    locked joints as {name: (position, "m" or "rad")}. Raises a
    ModelError naming the joints it cannot place: unknown names, a joint both driven and locked,
    a joint between the base and the tool frame that is neither, a driven joint that is not
    revolute, a locked position outside the joint's limits."""
    names = _movable_joints(model)
    unknown = [n for n in [*driven, *locked] if n not in names]
    if unknown:
        raise ModelError(f"{where}: joint '{unknown[0]}' is not a movable joint of the URDF"
                         f"{nearest(unknown[0], names)}")
    both = sorted(set(driven) & set(locked))
    if both:
        raise ModelError(f"{where}: joint(s) {', '.join(both)} are both driven ([[joint]]) and [locked]; "
                         f"give each joint one of them")
    if not model.existFrame(tool_frame):
        frames = [frame.name for frame in model.frames if frame.name != "universe"]
        raise ModelError(f"{where}: tool frame '{tool_frame}' is not a frame of the URDF"
                         f"{nearest(tool_frame, frames)}")
    chain = model.supports[model.frames[frame_id(model, tool_frame)].parentJoint]
    unplaced = [model.names[j] for j in chain if j > 0 and model.names[j] not in driven
                and model.names[j] not in locked]
    if unplaced:
        raise ModelError(f"{where}: joint(s) {', '.join(unplaced)} move the tool frame '{tool_frame}' but "
                         f"have no [[joint]] table; drive them or give their position in [locked]")
    for name in driven:
        kind = model.joints[model.getJointId(name)].shortname()
        if kind in _PRISMATIC:
            raise ModelError(f"{where}: joint '{name}' is prismatic; pathlife drives revolute joints only "
                             f"(rad, N m, rpm): lock it in [locked] (position in m)")
        if kind not in _REVOLUTE:
            raise ModelError(f"{where}: joint '{name}' is a {kind} joint; pathlife drives one-angle revolute "
                             f"joints only: lock it in [locked]")
    q_ref = pin.neutral(model)
    to_lock = []
    positions = {}
    for name in names:
        if name in driven:
            continue
        joint_id = model.getJointId(name)
        joint = model.joints[joint_id]
        if joint.nq != 1:
            raise ModelError(f"{where}: joint '{name}' ({joint.shortname()}) has {joint.nq} position "
                             f"coordinates; pathlife can lock one-coordinate joints only")
        low, high = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        position = locked.get(name, float(np.clip(0.0, low, high)))
        if not low - 1e-12 <= position <= high + 1e-12:
            raise ModelError(f"{where}: [locked] {name} = {position:g} is outside the joint's limits "
                             f"[{low:g}, {high:g}]")
        q_ref[joint.idx_q] = position
        to_lock.append(joint_id)
        positions[name] = (float(position), "m" if joint.shortname() in _PRISMATIC else "rad")
    if not to_lock:
        return model, positions
    return pin.buildReducedModel(model, to_lock, q_ref), positions
