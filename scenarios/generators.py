"""What every suite generator shares: the registry of generators, the arm's geometry at home and its size.

A generator ``(n, seed, robot, **options) -> list[Scenario]`` registers itself under a name with
:func:`generator`; :func:`scenarios.suite.generate` looks it up in :data:`GENERATORS` (importing
:mod:`scenarios.suite` registers every built-in suite). The generators (:mod:`scenarios.suite`'s
``reach-avoid``, :mod:`scenarios.traps`, :mod:`scenarios.clutter`) import from here, never from each other's
runners, so the suite modules form no import cycle.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from scenarios.models import RobotFile, Scenario
from scenarios.robot_source import load_robot

GENERATORS: dict[str, Callable[..., list[Scenario]]] = {}
REFERENCE_REACH_M = 0.75
"""Horizontal reach [m] for which the ``reach-avoid`` lengths are laid out (scale 1 at or above it)."""
REACH_SAMPLES = 2000


def generator(name: str):
    """Register a suite generator under ``name`` (decorator)."""

    def register(function):
        GENERATORS[name] = function
        return function

    return register


@functools.cache
def robot_geometry(name: str | RobotFile):
    """Tool position and sample points along the links at the home configuration, and the FK data."""
    robot = load_robot(name)
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, robot.home)
    ee = model.getFrameId(robot.ee_frame)
    origins = [data.oMi[j].translation.copy() for j in range(1, model.njoints)]
    origins.append(data.oMf[ee].translation.copy())
    samples = [
        a + s * (b - a) for a, b in zip(origins[:-1], origins[1:], strict=True) for s in np.linspace(0, 1, 6)
    ]
    return data.oMf[ee].translation.copy(), np.array(samples), ee


def start_clearance(robot: str | RobotFile, obstacles) -> float:
    """Smallest clearance [m] of ``robot``'s control spheres at its home configuration to ``obstacles``."""
    import rmp

    model = load_robot(robot)
    leaf = rmp.leaves.CollisionAvoidance(list(obstacles))
    rmp.Flow(model, leaves=[leaf, rmp.leaves.Damping()]).step(model.home, np.zeros(model.nv))
    return leaf.last_min_distance


@functools.cache
def horizontal_reach(robot: str | RobotFile) -> float:
    """Return the largest distance [m] of the tool from the base axis over seeded random configurations.

    :data:`REACH_SAMPLES` configurations drawn uniformly within the joint limits (seed 0): a deterministic
    estimate of the arm's size from below (the true reach is at least this).
    """
    model = load_robot(robot)
    data, frame_id = model.model.createData(), model.model.getFrameId(model.ee_frame)
    rng = np.random.default_rng(0)
    low, high = np.maximum(model.q_min, -np.pi), np.minimum(model.q_max, np.pi)  # continuous: one turn
    best = 0.0
    for q in rng.uniform(low, high, (REACH_SAMPLES, model.nq)):
        pin.framesForwardKinematics(model.model, data, q)
        best = max(best, float(np.hypot(*data.oMf[frame_id].translation[:2])))
    return best


def workspace_scale(robot: str | RobotFile) -> float:
    """Return the factor on every length of the ``reach-avoid`` generator: ``min(1, reach / 0.75 m)``."""
    return min(1.0, horizontal_reach(robot) / REFERENCE_REACH_M)
