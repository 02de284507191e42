"""The `pathlife` entry point: the top-level parser names every command, but only the command
on the line gets its arguments (and with them its imports), so `pathlife --help` and a typo
answer in the time argparse takes to load, and `pathlife robot ...` never loads a back-end.

One BLAS thread unless the user asked for more (OPENBLAS_NUM_THREADS, read once when numpy
loads, so it is set here before anything imports numpy): the solves are sparse or small dense
work, where a second BLAS thread spins on a core without making them faster, and on a shared
machine it takes that core from the other processes.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from .commands import COMMANDS

#: The BLAS library's thread variable and the value used when the user has not set it.
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "1")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command's name and help; `command`'s own arguments only when it is
    one of them (COMMANDS: name -> Command)."""
    parser = argparse.ArgumentParser(
        prog="pathlife",
        description="Re-time a robot's fixed path for the longest worst-case reducer life "
                    "at the same cycle time.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, spec in COMMANDS.items():
        p = sub.add_parser(name, help=spec.help, description=spec.description)
        if name == command:
            spec.add_arguments(p)
    return parser


def run(parser: argparse.ArgumentParser, argv: list[str] | None) -> int:
    """Parse argv and run its command; bad input (a PathlifeError) exits with code 2 and one line."""
    args = parser.parse_args(argv)
    from ..models.errors import PathlifeError  # after parsing: `--help` needs no model code
    try:
        return args.func(args)
    except PathlifeError as exc:
        print(f"pathlife: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:    # Ctrl-C outside a batch's own handling (which exits 130 itself)
        print("pathlife: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault(*BLAS_THREADS)
    argv = sys.argv[1:] if argv is None else list(argv)
    return run(build_parser(argv[0] if argv else None), argv)


if __name__ == "__main__":
    sys.exit(main())
