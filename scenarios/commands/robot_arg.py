"""The ``--robot`` option of the commands that run suites: a registered name, or a URDF file and its options.

``add_robot_options(parser)`` adds ``--robot`` (a name of :func:`robots.names` or a URDF path) with
``--ee-frame``, ``--srdf``, ``--lula`` and ``--package-dir`` for a URDF; :func:`suite_robot` turns them into
what a suite generator takes (the name, or a :class:`~scenarios.schema.RobotFile` with absolute paths, so
worker processes load the same robot from any folder).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_robot_options(parser: argparse.ArgumentParser, *, help_robot: str = "robot") -> None:
    """Add ``--robot`` and the options of a ``--robot`` URDF to ``parser``."""
    parser.add_argument(
        "--robot", default="panda", help=f"{help_robot}: a name or a URDF file (default panda)"
    )
    parser.add_argument("--ee-frame", metavar="FRAME", help="tool frame of a --robot URDF")
    parser.add_argument("--srdf", metavar="FILE", help="SRDF of a --robot URDF")
    parser.add_argument("--lula", metavar="FILE", help="Lula robot description of a --robot URDF")
    parser.add_argument(
        "--package-dir", action="append", default=[], metavar="DIR", help="package folder of a --robot URDF"
    )


def suite_robot(args: argparse.Namespace):
    """The robot of ``--robot`` and its options (a name, or a URDF table); ``(robot, problem or None)``."""
    import warnings

    import robots
    from scenarios.robot_source import load_robot
    from scenarios.schema import RobotFile

    given = {"ee_frame": args.ee_frame, "srdf": args.srdf, "lula": args.lula}
    given = {
        key: str(Path(value).resolve()) if key != "ee_frame" else value
        for key, value in given.items()
        if value
    }
    if not robots.is_path(args.robot) and not given and not args.package_dir:
        if args.robot not in robots.names():
            return (
                None,
                f"--robot: unknown robot {args.robot!r}; valid: {', '.join(robots.names())} or a URDF file",
            )
        return args.robot, None
    robot = RobotFile(
        urdf=str(Path(args.robot).resolve()),
        package_dirs=tuple(str(Path(d).resolve()) for d in args.package_dir),
        **given,
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            load_robot(robot)
    except robots.RobotError as error:
        return None, f"--robot: {error}"
    return robot, None
