"""The keys a robot TOML may hold (models/README.md), and the checks that refuse any other.

A misspelled key is not ignored: a `[payloads]` table or a `reducer_max_rmp` field read as
absent would change the answer without a word (a payload that vanishes, a speed limit that is
not imposed). Every table's keys are checked against the schema; an unknown one is an error
naming the file, the table, the key and the nearest known key.

A value the user still has to supply (`pathlife robot init` writes them for everything a URDF
cannot give) is a placeholder: a string starting with PLACEHOLDER, e.g.
    gear_ratio = "FILL: the reduction ratio (motor turns per joint turn), from the reducer datasheet"
The loader refuses a file that still holds one, naming the table and the field and quoting the
text (which says where the value is found), instead of a generic "must be a number" error.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path

from .errors import ModelError
from .sizes import read_capped_text

TOP_KEYS = ("robot", "locked", "payload", "joint")
ROBOT_KEYS = ("name", "urdf", "tool_frame")
PAYLOAD_KEYS = ("mass_kg", "com_m", "inertia_kgm2", "frame")
JOINT_KEYS = ("name", "torque_max_nm", "motor_max_rpm", "gear_ratio", "reducer_max_rpm", "rotor_inertia_kgm2",
              "coulomb_friction_nm", "viscous_friction_nm_s_per_rad", "accel_max_rad_s2", "jerk_max_rad_s3",
              "torque_rate_max_nm_s", "reducer")
REDUCER_KEYS = ("model", "life_lambda", "life_exponent", "rated_torque_nm", "rated_speed_rpm", "rated_life_h")
#: The start of a value still to fill in (a string, so no number check can take it for one).
PLACEHOLDER = "FILL:"


def read(toml_path: Path) -> dict:
    """A robot TOML parsed; a missing or malformed file is a ModelError naming it."""
    try:
        return tomllib.loads(read_capped_text(toml_path, "robot file", "robot TOML"))
    except FileNotFoundError:
        raise ModelError(f"{toml_path}: robot file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{toml_path}: not valid TOML ({exc})") from None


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


def placeholders(spec: dict) -> list[tuple[str, str, str]]:
    """(table, key, text) of every placeholder value in a parsed robot TOML, in file order;
    the table as written in the file: "[robot]", "[[joint]] #2 ('elbow_joint')",
    "[[joint]] #2 ('elbow_joint') [joint.reducer]"."""
    found = []

    def walk(value, table: str, dotted: str) -> None:
        for key, item in value.items():
            if isinstance(item, str) and item.startswith(PLACEHOLDER):
                found.append((table, key, item))
            elif isinstance(item, dict):
                inner = f"{dotted}.{key}" if dotted else key
                walk(item, f"{table} [{inner}]".strip(), inner)
            elif isinstance(item, list):
                for i, element in enumerate(item):
                    if isinstance(element, dict):
                        name = element.get("name")
                        label = f"[[{key}]] #{i + 1}" + (f" ('{name}')" if isinstance(name, str) else "")
                        walk(element, label, key)

    walk(spec, "", "")
    return found


def refuse_placeholders(spec: dict, where: str) -> None:
    """A ModelError naming the first placeholder still in `spec` (and how many there are)."""
    unfilled = placeholders(spec)
    if unfilled:
        table, key, note = unfilled[0]
        more = (f" ({len(unfilled) - 1} more to fill; `pathlife robot check` lists them)"
                if len(unfilled) > 1 else "")
        raise ModelError(f"{where} {table}: field '{key}' is not filled in yet: {note}{more}")
