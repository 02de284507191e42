"""The `pathlife` entry point: `pathlife robot ...` is parsed and run without importing the rest
of the command line (bench/cli.py imports every solver back-end: casadi, numba, cvxpy, toppra),
so `robot init` and `robot check` start in the time pinocchio takes to import."""

from __future__ import annotations

import argparse
import sys

from ..models.errors import PathlifeError
from . import robot_cmd


def run(parser: argparse.ArgumentParser, argv: list[str] | None) -> int:
    """Parse argv and run its command; bad input (a PathlifeError) exits with code 2 and one line."""
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PathlifeError as exc:
        print(f"pathlife: error: {exc}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["robot"]:
        parser = argparse.ArgumentParser(prog="pathlife")
        robot_cmd.add_parser(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
        return run(parser, argv)
    from .cli import build_parser
    return run(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
