"""Session-wide fixtures: each robot is loaded once per test session."""

from __future__ import annotations

import os
import tempfile
import warnings

import numpy as np
import pytest

# Fitted control spheres go to a fresh folder of this test run, never to the user's cache.
os.environ["RMP_CENTROIDS_CACHE"] = tempfile.mkdtemp(prefix="rmp-centroids-test-cache-")

import robots  # noqa: E402

ROBOT_NAMES = ("panda", "ur5", "xarm7")
ALL_ROBOTS = tuple(robots.names())
"""Every built-in arm (the per-arm checks: task-map derivatives, MuJoCo agreement, suites)."""


@pytest.fixture(scope="session", autouse=True)
def mesh_cache(tmp_path_factory):
    """Converted meshes go to a temporary folder, not the user's cache."""
    from robots.mesh_convert import CACHE_ENV

    folder = tmp_path_factory.mktemp("mesh-cache")
    previous = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = previous


def load_robot(name: str):
    """A fresh ``robots.load(name)``, its warnings (such as missing control spheres) silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robots.load(name)


@pytest.fixture(scope="session", params=ROBOT_NAMES)
def any_robot(request):
    """Each registered robot in turn (loaded once per session)."""
    return load_robot(request.param)


@pytest.fixture(scope="session", params=ALL_ROBOTS)
def every_robot(request):
    """Every built-in arm in turn (loaded once per session)."""
    return load_robot(request.param)


@pytest.fixture(scope="session")
def panda():
    """The Panda, loaded once per session."""
    return load_robot("panda")


def random_state(robot, rng: np.random.Generator, margin: float = 0.1, speed: float = 1.0):
    """A configuration inside the joint limits (``margin`` [rad] from them) and a random velocity."""
    lo = np.maximum(robot.q_min, -np.pi) + margin
    hi = np.minimum(robot.q_max, np.pi) - margin
    q = rng.uniform(lo, hi)
    v = rng.uniform(-speed, speed, size=robot.nv)
    return q, v
