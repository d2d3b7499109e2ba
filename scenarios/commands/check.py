"""``rmp check FILE...``: validate scenario files and print every problem."""

from __future__ import annotations

import argparse
import sys

from scenarios.errors import ScenarioError
from scenarios.robot_source import label
from scenarios.schema import load_scenario


def register(subparsers) -> None:
    """Add ``check`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "check",
        help="validate scenario files",
        description=(
            "Validate scenario files (paths or built-in names): TOML syntax, schema, robot, resolver, "
            "leaf overrides, start within joint limits, targets within reach. Prints each problem as "
            "FILE: FIELD: MESSAGE. Exit status 0 if all are valid, 2 otherwise."
        ),
    )
    parser.add_argument("files", nargs="+", metavar="FILE", help="scenario file or built-in name")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check every file; return 0 if all are valid, 2 otherwise."""
    bad = 0
    for source in args.files:
        try:
            scenario = load_scenario(source)
        except ScenarioError as error:
            bad += 1
            for line in error.lines():
                print(line, file=sys.stderr)
            continue
        print(
            f"{source}: ok ({scenario.name}, {label(scenario.robot)}, {len(scenario.targets)} target(s), "
            f"{len(scenario.obstacles)} obstacle(s))"
        )
    return 2 if bad else 0
