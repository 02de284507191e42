"""The keys a robot TOML may hold (models/README.md), and the checks that refuse any other.

A misspelled key is not ignored: a `[payloads]` table or a `reducer_max_rmp` field read as
absent would change the answer without a word (a payload that vanishes, a speed limit that is
not imposed). Every table's keys are checked against the schema; an unknown one is an error
naming the file, the table, the key and the nearest known key.
"""

from __future__ import annotations

import difflib

from .errors import ModelError

TOP_KEYS = ("robot", "locked", "payload", "joint")
ROBOT_KEYS = ("name", "urdf", "tool_frame")
PAYLOAD_KEYS = ("mass_kg", "com_m", "inertia_kgm2", "frame")
JOINT_KEYS = ("name", "torque_max_nm", "motor_max_rpm", "gear_ratio", "reducer_max_rpm", "rotor_inertia_kgm2",
              "coulomb_friction_nm", "viscous_friction_nm_s_per_rad", "accel_max_rad_s2", "jerk_max_rad_s3",
              "reducer")
REDUCER_KEYS = ("model", "life_lambda", "life_exponent")


def nearest(name: str, known) -> str:
    """' (did you mean 'x'?)' for the closest of `known` (difflib), else the list of them."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else f"; known: {', '.join(known)}"


def table(value, where: str, what: str) -> dict:
    """`value` if it is a TOML table, else a ModelError: `what` is how the table is written."""
    if not isinstance(value, dict):
        raise ModelError(f"{where}: {what} must be a table, got {value!r}")
    return value


def known_keys(value: dict, known: tuple[str, ...], where: str) -> None:
    """Refuse the first key of `value` that is not in `known`, naming the nearest known one."""
    for key in value:
        if key not in known:
            raise ModelError(f"{where}: unknown key '{key}'{nearest(key, known)}")


def text(value: dict, key: str, where: str, meaning: str, *, required: bool = True) -> str | None:
    """value[key] if it is a string; missing (when required) or another type is a ModelError."""
    if key not in value:
        if required:
            raise ModelError(f"{where}: missing field '{key}' (a string: {meaning})")
        return None
    if not isinstance(value[key], str):
        raise ModelError(f"{where}: field '{key}' must be a string ({meaning}), got {value[key]!r}")
    return value[key]
