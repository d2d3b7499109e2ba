"""Moving obstacles for generated suites: each obstacle sweeps back and forth across the path.

An obstacle centred at ``c`` gets the waypoints ``c + A d`` and ``c - A d`` (looped), with ``A`` =
:data:`AMPLITUDE_M` and ``d`` a random unit direction perpendicular to the start-to-target segment, at a speed
drawn uniformly in ``[0.5, 1] * max_speed_mps``. A direction is kept only if the whole sweep (the obstacle
at :data:`SWEEP_SAMPLES` evenly spaced points from one end to the other, ends included) stays clear of the
target (:data:`TARGET_CLEARANCE_M`) and of the robot's control spheres at its start configuration
(:data:`START_CLEARANCE_M`), and above the floor; after 20 rejected directions the obstacle stays static.
Like every length of the generator, the amplitude and both clearances are multiplied by
:func:`scenarios.generators.workspace_scale` (1 for arms of 0.75 m reach or more); the speed is not. The draws
come from their own generator (seeded by the scenario's key), so the static part of a suite is the same
with and without motion.
"""

from __future__ import annotations

import numpy as np

from rmp.geometry import Box, Sphere
from scenarios.obstacles import point_distance

AMPLITUDE_M = 0.10
TARGET_CLEARANCE_M = 0.08
START_CLEARANCE_M = 0.03
SWEEP_SAMPLES = 9


def _primitive(spec: dict, center: np.ndarray):
    if spec["type"] == "sphere":
        return Sphere(center, spec["radius"])
    return Box(center, np.asarray(spec["half_extents"], dtype=float))


def add_motion(obstacles: list[dict], target, robot: str, max_speed_mps: float, key) -> list[dict]:
    """Return copies of the sphere/box ``obstacles`` specs with a sweeping ``motion`` (module docstring)."""
    from scenarios.generators import robot_geometry as _robot_geometry
    from scenarios.generators import start_clearance, workspace_scale

    rng = np.random.default_rng([*key, 0x4D0])
    start = _robot_geometry(robot)[0]
    target = np.asarray(target, dtype=float)
    segment = target - start
    scale = workspace_scale(robot)
    amplitude = scale * AMPLITUDE_M
    along = np.linspace(-1.0, 1.0, SWEEP_SAMPLES)
    out = []
    for spec in obstacles:
        center = np.asarray(spec["center"], dtype=float)
        speed = float(rng.uniform(0.5, 1.0) * max_speed_mps)
        moved = dict(spec)
        for _ in range(20):
            direction = rng.normal(size=3)
            direction -= direction.dot(segment) / segment.dot(segment) * segment
            direction /= np.linalg.norm(direction)
            ends = [center + amplitude * direction, center - amplitude * direction]
            if min(end[2] for end in ends) < 0.1 * scale:
                continue
            prims = [_primitive(spec, center + s * amplitude * direction) for s in along]
            if min(point_distance(p, target) for p in prims) < scale * TARGET_CLEARANCE_M:
                continue
            if start_clearance(robot, prims) < scale * START_CLEARANCE_M:
                continue
            waypoints = [end.round(4).tolist() for end in ends]
            moved["motion"] = {"waypoints": waypoints, "speed_mps": round(speed, 4), "loop": True}
            break
        out.append(moved)
    return out
