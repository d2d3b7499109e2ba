"""Where the installed example-robot-data files live (no loader package, nothing downloads)."""

from __future__ import annotations

import functools
from importlib import metadata, resources
from pathlib import Path

from robots.errors import RobotDataMissing


@functools.cache
def share_dir() -> Path:
    """Return the ``share`` folder that holds ``example-robot-data/robots``.

    Pinocchio resolves ``package://example-robot-data/...`` mesh paths with ``package_dirs=[share_dir()]``.

    Raises:
        RobotDataMissing: if the ``example-robot-data`` distribution is not installed.

    """
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as error:
        raise RobotDataMissing(
            "the package 'example-robot-data' is not installed: pip install example-robot-data"
        ) from error
    for file in dist.files or ():
        parts = Path(str(file)).parts
        if "example-robot-data" in parts and parts[-1].endswith(".urdf"):
            full = Path(str(dist.locate_file(file))).resolve()
            index = len(full.parts) - 1 - full.parts[::-1].index("example-robot-data")
            return Path(*full.parts[:index])
    raise RobotDataMissing("example-robot-data is installed but ships no URDF files")


def robot_file(relative: str) -> Path:
    """Return the absolute path of ``relative`` inside ``example-robot-data/robots``.

    Raises:
        RobotDataMissing: if the file is not installed.

    """
    path = share_dir() / "example-robot-data" / "robots" / relative
    if not path.is_file():
        raise RobotDataMissing(f"missing robot file {path}")
    return path


PACKAGE_PREFIX = "robots/"
"""A spec path starting with this names a file shipped in this package (``robots/data/...``)."""


def spec_file(relative: str) -> Path:
    """Return the file of a spec path.

    A path that starts with :data:`PACKAGE_PREFIX` is inside this package, any other is inside
    ``example-robot-data/robots`` (:func:`robot_file`).

    Raises:
        RobotDataMissing: if the file does not exist.

    """
    if not relative.startswith(PACKAGE_PREFIX):
        return robot_file(relative)
    path = Path(str(resources.files("robots").joinpath(relative[len(PACKAGE_PREFIX) :])))
    if not path.is_file():
        raise RobotDataMissing(f"missing robot file {path}")
    return path
