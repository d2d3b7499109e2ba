"""Robots loaded from URDF paths, once per test run: the test arm written here and the UR5 by its file."""

from __future__ import annotations

import warnings

import pytest

import robots
from robots.paths import share_dir
from tests.robots.arm_urdf import write_arm

UR5_HOME = (0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)


def ur5_urdf():
    """The UR5 URDF of example-robot-data, as a file path."""
    return share_dir() / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"


def load_quietly(source, **options):
    """``robots.load`` without its warnings (the default acceleration limits)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robots.load(source, **options)


def ur5_loaded_by_path():
    """A fresh UR5 loaded by its URDF path (tool frame ``tool0``), its warnings silenced."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()])


@pytest.fixture(scope="session")
def arm_path(tmp_path_factory):
    """The test arm's URDF (box, cylinder and sphere geometry, a continuous wrist), written once."""
    return write_arm(tmp_path_factory.mktemp("arm"))


@pytest.fixture(scope="session")
def arm(arm_path):
    """The test arm, loaded by path."""
    return load_quietly(arm_path)


@pytest.fixture(scope="session")
def ur5_path_robot():
    """The UR5 loaded by its URDF path, with the share folder as package folder."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()], home=UR5_HOME)


@pytest.fixture(scope="session", params=["arm", "ur5_path_robot"])
def path_robot(request):
    """Each robot loaded by path in turn."""
    return request.getfixturevalue(request.param)
