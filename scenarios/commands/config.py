"""``rmp config dump [--robot R] [--out FILE.yaml]``: this stack's defaults as an RMPflow configuration file.

The file is in the Isaac Sim / Lula layout (:mod:`rmp.config.lula`): ``joint_limit_buffers`` (zeros, one per
joint of the robot), ``rmp_params`` (every leaf's defaults) and ``canonical_resolve``. ``rmp run`` and
``rmp bench suite`` take it back with ``--config``, and :func:`rmp.config.load` reads it unchanged.
"""

from __future__ import annotations

import argparse
import sys

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def register(subparsers) -> None:
    """Add ``config`` (with its ``dump`` action) to ``subparsers``."""
    from scenarios.commands.robot_arg import add_robot_options

    parser = subparsers.add_parser(
        "config",
        help="RMPflow configuration files (Isaac Sim / Lula layout)",
        description="Write the defaults of the leaves and the resolver as an RMPflow configuration file.",
    )
    actions = parser.add_subparsers(dest="config_command", metavar="ACTION")
    dump = actions.add_parser("dump", help="write the defaults in the Lula RMPflow YAML layout")
    add_robot_options(dump, help_robot="robot whose joints the buffers list")
    dump.add_argument("--out", metavar="FILE.yaml", help="write to this file (default: standard output)")
    dump.set_defaults(func=run)
    parser.set_defaults(func=lambda args: _usage(parser))


def _usage(parser) -> int:
    parser.print_help(sys.stderr)
    return EXIT_BAD_INPUT


def run(args: argparse.Namespace) -> int:
    """Write the defaults; 2 for an unknown robot or an unwritable path."""
    from pathlib import Path

    from rmp import config
    from scenarios.commands.robot_arg import suite_robot
    from scenarios.robot_source import label, load_robot

    robot, problem = suite_robot(args)
    if problem:
        print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out is not None and not Path(args.out).parent.is_dir():
        print(f"--out: folder {Path(args.out).parent} does not exist", file=sys.stderr)
        return EXIT_BAD_INPUT
    defaults = config.defaults(load_robot(robot))
    header = f"RMPflow configuration: the defaults of rmp-centroids for {label(robot)}"
    if args.out is None:
        sys.stdout.write(config.dumps(defaults, header))
    else:
        config.dump(defaults, args.out, header)
        print(f"wrote {args.out}")
    return EXIT_OK
