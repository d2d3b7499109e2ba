"""``rmp robot list|show|spheres``: the registered robots, and what a robot (registered or a URDF) is made of.

Exit status: 0 done, 1 the snapshot could not be rendered, 2 bad input (a missing or malformed URDF, SRDF,
Lula file or option; the message names the file; nothing is written).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def register(subparsers) -> None:
    """Add ``robot`` and its subcommands to ``subparsers``."""
    parser = subparsers.add_parser(
        "robot",
        help="list the robots; show a robot or a URDF; export its spheres",
        description="The registered robots, and any robot given by name or by URDF path.",
    )
    sub = parser.add_subparsers(dest="robot_command", metavar="ACTION")
    listing = sub.add_parser("list", help="list the registered robots")
    listing.set_defaults(func=_list)
    show = sub.add_parser(
        "show", help="joints, limits, tool frame, spheres, coverage error and self-collision pairs"
    )
    _source_arguments(show)
    show.add_argument("--json", action="store_true", help="print the facts as one JSON object")
    show.set_defaults(func=_show)
    spheres = sub.add_parser("spheres", help="write the control spheres as Lula YAML and/or a picture")
    _source_arguments(spheres)
    spheres.add_argument("--out", metavar="FILE.yaml", help="write a Lula robot description with the spheres")
    spheres.add_argument("--snapshot", metavar="FILE.png", help="render the arm at home with its spheres")
    spheres.set_defaults(func=_spheres)
    parser.set_defaults(func=lambda args: _usage(parser))


def _source_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot", metavar="NAME|URDF", help="registered robot name or URDF file")
    parser.add_argument("--ee-frame", metavar="FRAME", help="tool frame (URDF only)")
    parser.add_argument("--srdf", metavar="FILE", help="SRDF: disabled collision pairs and home (URDF only)")
    parser.add_argument("--lula", metavar="FILE", help="Lula robot_description.yaml (URDF only)")
    parser.add_argument(
        "--package-dir",
        action="append",
        metavar="DIR",
        help="folder resolving package:// mesh paths (URDF only; repeatable)",
    )
    parser.add_argument(
        "--home", nargs="+", type=float, metavar="Q", help="home configuration [rad] (URDF only)"
    )


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return EXIT_BAD_INPUT


def load_from_args(args: argparse.Namespace):
    """Load the robot the arguments name; ``(robot, None)`` or ``(None, error message)``."""
    import robots

    options = {
        "ee_frame": args.ee_frame,
        "srdf": args.srdf,
        "lula": args.lula,
        "package_dirs": args.package_dir,
        "home": args.home,
    }
    options = {key: value for key, value in options.items() if value is not None}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the default acceleration limits; 'show' lists them
            return robots.load(args.robot, **options), None
    except robots.RobotError as error:
        return None, str(error)


def _list(args: argparse.Namespace) -> int:
    import robots

    width = max(len(name) for name in robots.names())
    for name in robots.names():
        print(f"{name:<{width}}  {robots.spec(name).description}")
    return EXIT_OK


def _show(args: argparse.Namespace) -> int:
    from robots.report import summary, text

    robot, error = load_from_args(args)
    if robot is None:
        print(error, file=sys.stderr)
        return EXIT_BAD_INPUT
    facts = summary(robot)
    print(json.dumps(facts) if args.json else text(facts))
    return EXIT_OK


def _spheres(args: argparse.Namespace) -> int:
    if not args.out and not args.snapshot:
        print("rmp robot spheres: give --out FILE.yaml and/or --snapshot FILE.png", file=sys.stderr)
        return EXIT_BAD_INPUT
    for option, path, suffix in (
        ("--out", args.out, (".yaml", ".yml")),
        ("--snapshot", args.snapshot, (".png",)),
    ):
        if path and not path.endswith(suffix):
            print(f"{option}: {path!r} must end in {' or '.join(suffix)}", file=sys.stderr)
            return EXIT_BAD_INPUT
    robot, error = load_from_args(args)
    if robot is None:
        print(error, file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.out:
        from robots.lula import export_lula

        print(f"wrote {export_lula(robot, Path(args.out))} ({len(robot.spheres)} spheres)")
    if args.snapshot:
        from viz.errors import VizUnavailable
        from viz.snapshot import render_png

        try:
            render_png(robot, robot.home, [], Path(args.snapshot), spheres=True)
        except VizUnavailable as failure:
            print(f"--snapshot: {failure}", file=sys.stderr)
            return EXIT_FAILED
        print(f"wrote {args.snapshot}")
    return EXIT_OK
