"""The robot of a scenario: a registered name, a URDF path, or a ``[robot]`` table with a URDF and options.

Paths in a scenario file are relative to the file's folder; :func:`resolve_paths` makes them absolute when
the file is loaded, so the scenario runs the same from any working directory (and in worker processes).
"""

from __future__ import annotations

from pathlib import Path

import robots


def load_robot(robot) -> robots.Robot:
    """Load a scenario's ``robot``: a name or URDF path (``str``), or a :class:`~scenarios.schema.RobotFile`.

    Raises:
        robots.RobotError: the robot cannot be loaded (unknown name; missing or malformed URDF, SRDF or
            Lula file; a bad tool frame or home).

    """
    if isinstance(robot, str):
        return robots.load(robot)
    return robots.load(robot.urdf, **robot.options())


def label(robot) -> str:
    """What messages call a scenario's ``robot``: the name, or the URDF path."""
    return robot if isinstance(robot, str) else robot.urdf


def slug(robot) -> str:
    """A short name of a scenario's ``robot`` for generated names: the name, or the URDF file's stem."""
    if isinstance(robot, str):
        return Path(robot).stem if robots.is_path(robot) else robot
    return Path(robot.urdf).stem


def resolve_paths(robot, folder: Path):
    """Return ``robot`` with its URDF, SRDF, Lula and package folder paths made absolute from ``folder``."""

    def absolute(path: str) -> str:
        return str(path if Path(path).is_absolute() else (folder / path).resolve())

    if isinstance(robot, str):
        return absolute(robot) if robots.is_path(robot) and not Path(robot).is_absolute() else robot
    changes = {"urdf": absolute(robot.urdf)}
    for key in ("srdf", "lula"):
        if getattr(robot, key) is not None:
            changes[key] = absolute(getattr(robot, key))
    changes["package_dirs"] = tuple(absolute(d) for d in robot.package_dirs)
    return robot.model_copy(update=changes)
