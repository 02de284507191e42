"""What the loader made of a robot TOML (`pathlife robot check`): joints, limits, reducers, payload,
and the gravity torque at a pose against each torque limit, so a wrong unit shows before a solve.

Flags (each names the joint and what to look at):
- gravity ratio |g(q)| / torque_max_nm > 1 at the pose checked: the drive cannot even hold the arm
  there (a limit in kN m, masses in the wrong unit, or a pose the arm never takes);
- torque_max_nm below SMALL_TORQUE_FRACTION of the moving mass's weight x the chain length: that
  product is the scale of the arm's gravity torques (a body's moment arm about a joint is about
  the chain length, joint 1 to tool, at most), so a limit a thousand times smaller is likely in kN m;
- torque_max_nm above LARGE_TORQUE_FACTOR times that bound: likely in N mm or mN m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import schema
from .errors import ModelError
from .robot import RobotModel

SMALL_TORQUE_FRACTION = 1e-3
LARGE_TORQUE_FACTOR = 10.0


@dataclass(frozen=True)
class Check:
    """The report: `record` (JSON-ready) and `flags` (one line each; empty when nothing looks wrong)."""

    record: dict
    flags: list[str]


def unfilled(toml_path: Path) -> list[dict]:
    """The placeholders still in a robot TOML: [{"table", "field", "note"}] (models/schema.py)."""
    spec = schema.read(toml_path)
    return [{"table": table, "field": key, "note": note} for table, key, note in schema.placeholders(spec)]


def home_pose(robot: RobotModel, q_rad=None) -> np.ndarray:
    """`q_rad` (one angle per driven joint), else q = 0 clamped into the joint limits."""
    if q_rad is None:
        return np.clip(np.zeros(robot.n_joints), robot.q_lower, robot.q_upper)
    q = np.asarray(q_rad, dtype=float)
    if q.shape != (robot.n_joints,) or not np.isfinite(q).all():
        raise ModelError(f"--q: give {robot.n_joints} finite angles in rad (one per driven joint: "
                         f"{', '.join(robot.joint_names)}), got {list(q_rad)}")
    outside = [f"{name}={value:g}" for name, value, low, high
               in zip(robot.joint_names, q, robot.q_lower, robot.q_upper, strict=True) if not low <= value <= high]
    if outside:
        raise ModelError(f"--q: outside the joint limits: {', '.join(outside)} rad")
    return q


def moving_mass_kg(robot: RobotModel) -> float:
    """The mass the driven joints carry: every body but the base's (the links, the locked parts
    merged into them, the payload); what is merged into the base never loads a drive."""
    return float(sum(inertia.mass for inertia in robot.model.inertias[1:]))


def gravity_bound_nm(robot: RobotModel, q: np.ndarray) -> float:
    """The moving mass's weight x the chain length at q (the distances joint 1 -> joint 2 ->
    ... -> tool frame, a bound on the moment arms of the arm's bodies) [N m]."""
    pin.forwardKinematics(robot.model, robot.data, q)
    pin.updateFramePlacements(robot.model, robot.data)
    points = [robot.data.oMi[j].translation for j in range(1, robot.model.njoints)]
    points.append(robot.data.oMf[robot.tool_frame_id].translation)
    length_m = float(sum(np.linalg.norm(b - a) for a, b in pairwise(points)))
    return moving_mass_kg(robot) * float(np.linalg.norm(robot.model.gravity.linear)) * length_m


def _reducer(drive) -> dict | None:
    reducer = drive.reducer
    if reducer is None:
        return None
    rating = reducer.rating
    return {"model": reducer.model, "life_lambda": reducer.life_lambda, "life_exponent": reducer.life_exponent,
            "rating": None if rating is None else {"torque_nm": rating.torque_nm,
                                                   "speed_rpm": rating.speed_rad_s * 60.0 / (2.0 * math.pi),
                                                   "life_h": rating.life_h}}


def check(robot: RobotModel, q_rad=None) -> Check:
    """The loaded robot as a record, with the gravity torque at the home pose (or q_rad) per
    joint and its ratio to the torque limit, and the flags the module docstring lists."""
    q = home_pose(robot, q_rad)
    gravity = robot.gravity_nm(q)
    bound_nm = gravity_bound_nm(robot, q)
    flags, joints = [], []
    for i, drive in enumerate(robot.drives):
        ratio = abs(float(gravity[i])) / drive.torque_max_nm
        limit = drive.torque_max_nm
        if ratio > 1.0:
            flags.append(f"{drive.name}: gravity alone needs {abs(gravity[i]):.4g} N m at the pose checked, "
                         f"{ratio:.3g}x torque_max_nm = {limit:g}: a limit in kN m, or URDF masses in the wrong unit?")
        if limit < SMALL_TORQUE_FRACTION * bound_nm:
            flags.append(f"{drive.name}: torque_max_nm = {limit:g} is below {SMALL_TORQUE_FRACTION:g}x the moving "
                         f"weight x chain length ({bound_nm:.4g} N m): a limit in kN m?")
        if limit > LARGE_TORQUE_FACTOR * bound_nm:
            flags.append(f"{drive.name}: torque_max_nm = {limit:g} is {limit / bound_nm:.3g}x the moving weight x "
                         f"chain length ({bound_nm:.4g} N m), more than any gravity torque: a limit in N mm?")
        joints.append({"name": drive.name, "torque_max_nm": limit, "speed_max_rad_s": drive.speed_max_rad_s,
                       "q_min_rad": float(robot.q_lower[i]), "q_max_rad": float(robot.q_upper[i]),
                       "gear_ratio": drive.gear_ratio, "reflected_inertia_kgm2": drive.reflected_inertia_kgm2,
                       "coulomb_friction_nm": drive.coulomb_friction_nm,
                       "viscous_friction_nm_s_per_rad": drive.viscous_friction_nm_s_per_rad,
                       "accel_max_rad_s2": drive.accel_max_rad_s2, "jerk_max_rad_s3": drive.jerk_max_rad_s3,
                       "torque_rate_max_nm_s": drive.torque_rate_max_nm_s,
                       "reducer": _reducer(drive), "q_home_rad": float(q[i]), "gravity_nm": float(gravity[i]),
                       "gravity_ratio": ratio})
    record = {"robot": robot.name, "source": robot.source, "tool_frame": robot.tool_frame,
              "moving_mass_kg": moving_mass_kg(robot),
              "weight_x_chain_length_nm": bound_nm, "joints": joints,
              "locked": [{"name": name, "position": position, "unit": unit}
                         for name, (position, unit) in robot.locked.items()],
              "flags": flags}
    return Check(record, flags)


def payload_record(toml_path: Path, tool_frame: str) -> dict | None:
    """The TOML's [payload] as the loader reads it (defaults filled in), or None."""
    payload = schema.read(toml_path).get("payload")
    if payload is None:
        return None
    return {"mass_kg": payload["mass_kg"], "com_m": payload.get("com_m", [0.0, 0.0, 0.0]),
            "inertia_kgm2": payload.get("inertia_kgm2", [0.0] * 6), "frame": payload.get("frame", tool_frame)}


def report_text(record: dict) -> str:
    """The record as the terminal shows it."""
    lines = [f"robot: {record['robot']} ({record['source']})", f"tool frame: {record['tool_frame']}",
             f"moving mass: {record['moving_mass_kg']:.4g} kg (what the driven joints carry: links, locked "
             f"parts on them, payload)"]
    payload = record.get("payload")
    lines.append("payload: none" if payload is None else
                 f"payload: {payload['mass_kg']:g} kg, COM {payload['com_m']} m in '{payload['frame']}', "
                 f"inertia {payload['inertia_kgm2']} kg m^2")
    lines.append(f"driven joints ({len(record['joints'])}), gravity at the home pose against the torque limit:")
    lines.append(f"  {'joint':<22} {'torque N m':>10} {'speed rad/s':>11} {'position rad':>18} {'q home':>8} "
                 f"{'gravity N m':>11} {'ratio':>7}")
    for j in record["joints"]:
        lines.append(f"  {j['name']:<22} {j['torque_max_nm']:>10.4g} {j['speed_max_rad_s']:>11.4g} "
                     f"{j['q_min_rad']:>8.4g}..{j['q_max_rad']:<8.4g} {j['q_home_rad']:>8.4g} "
                     f"{j['gravity_nm']:>11.4g} {j['gravity_ratio']:>7.3f}")
    lines.append("reducers (life lambda = rated life x rated speed (rad/s) x rated torque^c):")
    for j in record["joints"]:
        reducer = j["reducer"]
        if reducer is None:
            lines.append(f"  {j['name']:<22} none (no life: not optimised)")
            continue
        rating = reducer["rating"]
        source = ("given as life_lambda" if rating is None else
                  f"from {rating['torque_nm']:g} N m at {rating['speed_rpm']:g} rpm for {rating['life_h']:g} h")
        lines.append(f"  {j['name']:<22} lambda {reducer['life_lambda']:.4g}, c = {reducer['life_exponent']:g}, "
                     f"{source}" + (f" ({reducer['model']})" if reducer["model"] else ""))
    locked = record["locked"]
    lines.append("locked joints: " + (", ".join(f"{j['name']} = {j['position']:g} {j['unit']}" for j in locked)
                                      if locked else "none"))
    lines += [f"FLAG {flag}" for flag in record["flags"]] or ["no flags: the limits and the gravity torques agree "
                                                               "in scale"]
    return "\n".join(lines)
