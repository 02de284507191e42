"""The `pathlife` command line. Bad input exits with code 2 and a one-line message."""

from __future__ import annotations

import argparse
import json
import sys

from ..models.errors import PathlifeError
from ..problems import CATALOG, evaluate, load_problem
from .report import evaluation_table


def _cmd_problems(args) -> int:
    for name in sorted(CATALOG):
        print(f"{name:<14} {CATALOG[name].description}")
    return 0


def _cmd_evaluate(args) -> int:
    problem = load_problem(args.problem)
    evaluation = evaluate(problem, problem.original_retiming(), rate_hz=args.rate_hz)
    if args.json:
        print(json.dumps(evaluation.to_dict(), indent=2))
    else:
        print(evaluation_table(evaluation, f"{problem.name}: original trajectory"))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pathlife",
        description="Re-time a robot's fixed path for the longest worst-case reducer life "
                    "at the same cycle time.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("problems", help="list the embedded cases", description="List the embedded cases.")
    p.set_defaults(func=_cmd_problems)

    p = sub.add_parser("evaluate", help="judge the original trajectory of a case",
                       description="Evaluate the original trajectory (s = t/T) with the common "
                                   "evaluator: lives per joint, limit ratios, feasibility.")
    p.add_argument("--problem", required=True, metavar="NAME", help="a case from `pathlife problems`")
    p.add_argument("--rate-hz", type=float, default=1000.0, help="resampling rate (default 1000)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_evaluate)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except PathlifeError as exc:
        print(f"pathlife: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
