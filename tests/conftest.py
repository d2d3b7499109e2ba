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


def load_robot(name: str):
    """A fresh ``robots.load(name)``, its warnings (such as missing control spheres) silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robots.load(name)


@pytest.fixture(scope="session", params=ROBOT_NAMES)
def any_robot(request):
    """Each registered robot in turn (loaded once per session)."""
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
