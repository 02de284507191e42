"""`pathlife robot init` and `pathlife robot check`: a robot TOML from a URDF, and what the loader
makes of one. Imports no solver back-end (models/ only): neither waits for a solver library."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _cmd_init(args) -> int:
    from ..models import robot_file
    from ..models.errors import ModelError
    if (args.urdf is None) == (args.from_name is None):
        raise ModelError("robot init: give a URDF file or --from NAME (a robot of example-robot-data), one of them")
    toml_folder = Path(args.output).parent if args.output else Path.cwd()
    if args.from_name is not None:
        urdf_path, reference, header = robot_file.from_robot_data(args.from_name)
    else:
        urdf_path, reference, header = robot_file.from_urdf_file(Path(args.urdf), toml_folder)
    text = robot_file.robot_toml(urdf_path, reference, args.tool, args.payload_kg, header)
    if args.output:
        Path(args.output).write_text(text)
        print(f"wrote {args.output}: fill every \"FILL: ...\" value, then `pathlife robot check {args.output}`",
              file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def _q(text: str) -> list[float]:
    """--q Q1,Q2,...: angles in rad (argparse type; its errors exit with code 2)."""
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give angles in rad separated by commas, e.g. 0,-1.57,0") from None


def _cmd_check(args) -> int:
    from ..models import RobotModel, robot_check
    unfilled = robot_check.unfilled(Path(args.toml))
    if unfilled:
        if args.json:
            print(json.dumps({"source": args.toml, "unfilled": unfilled}, indent=2))
        else:
            print(f"{args.toml}: {len(unfilled)} value(s) still to fill in:")
            for item in unfilled:
                print(f"  {item['table']} {item['field']}: {item['note']}")
        return 2
    robot = RobotModel.from_toml(args.toml)
    result = robot_check.check(robot, args.q)
    record = {**result.record, "payload": robot_check.payload_record(Path(args.toml), robot.tool_frame)}
    print(json.dumps(record, indent=2) if args.json else robot_check.report_text(record))
    return 1 if result.flags else 0


HELP = "write a robot TOML from a URDF; check one"
DESCRIPTION = "Robot files (schema: models/README.md)."


def add_arguments(robot: argparse.ArgumentParser) -> None:
    """The `robot` command's `init` and `check` subcommands, on its parser."""
    commands = robot.add_subparsers(dest="robot_command", required=True, metavar="COMMAND")
    p = commands.add_parser("init", help="a commented robot TOML from a URDF, datasheet values as placeholders",
                            description="Write a robot TOML from a URDF: driven joints (revolute joints on the "
                                        "chain to the tool frame), their effort and velocity limits, the other "
                                        "joints locked; every value a URDF cannot give is a \"FILL: ...\" "
                                        "placeholder saying where to find it, refused by the loader until filled.")
    p.add_argument("urdf", nargs="?", metavar="ROBOT.urdf", help="the URDF (or --from NAME)")
    p.add_argument("--from", dest="from_name", metavar="NAME", help="a robot of the installed example-robot-data "
                                                                     "package (pip install \"pathlife[robots]\"), "
                                                                     "e.g. ur10, panda")
    p.add_argument("--tool", required=True, metavar="FRAME", help="the tool frame (TCP), a frame of the URDF")
    p.add_argument("--payload-kg", type=float, metavar="M", help="a payload of M kg at the tool frame")
    p.add_argument("-o", "--output", metavar="TOML", help="write here (default: standard output; the URDF path "
                                                          "is then relative to the current folder)")
    p.set_defaults(func=_cmd_init)
    p = commands.add_parser("check", help="what the loader makes of a robot TOML; flags likely unit errors",
                            description="Load a robot TOML and print its driven joints and limits, locked joints, "
                                        "reducers and their lambda, payload, tool frame, and the gravity torque at "
                                        "the home pose against each torque limit. Exit code 2 while placeholders "
                                        "are unfilled (listed), 1 if something is flagged, else 0.")
    p.add_argument("toml", metavar="TOML")
    p.add_argument("--q", type=_q, metavar="Q1,Q2,...", help="the pose for the gravity torques, rad per driven "
                                                             "joint (default: 0 clamped into the limits)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_check)
