"""The ``clutter`` suite: tabletops, shelves and bins with 5-12 primitive obstacles, targets between them.

Scenario ``i`` of seed ``s`` for an arm depends only on ``(s, i)`` and the arm's geometry (its home tool
position ``p0``, heading ``h`` and length unit ``ell``, :func:`scenarios.traps.arm_frame`; side axis
``s = z x h``); nothing in it refers to a method. Kinds alternate:

- *tabletop* (``i % 3 == 0``): a table top ``(0.25..0.4) ell`` below ``p0``, ``(0.1..0.25) ell`` ahead of it;
  the target ``(0.05..0.15) ell`` above the table; 4-11 boxes, spheres and upright capsules stand on it
  around the target, each ``0.07..0.25`` m from it;
- *shelf* (``i % 3 == 1``): two side boards, a bottom, a middle and a top board ``(0.15..0.25) ell`` ahead of
  ``p0``; the target inside the lower or upper cell, ``(0.05..0.1) ell`` in from the front; 0-7 objects on
  the boards and in front of the shelf;
- *bin* (``i % 3 == 2``): a bin (floor and four walls, ``(0.1..0.16) ell`` half width) ahead of the arm and
  below ``p0``; the target inside, just below the rim; 0-7 objects around it.

Every obstacle keeps 0.06 m from the target and 2 cm from the arm's control spheres at the start
(:func:`scenarios.suite.start_clearance`), and some posture puts the tool on the target with every control
sphere at least 5 mm clear of the obstacles (the goal clearance of :mod:`scenarios.goal_clearance` is at
least :data:`GOAL_CLEARANCE_M`); a draw that fails any of these is drawn again. A target no posture reaches
without a collision is a scene no method can solve; one the arm reaches with less than 5 mm to spare is a
gap the hand barely fits, which the suite leaves out (the suites page gives what that changed).
"""

from __future__ import annotations

import numpy as np

from rmp.geometry import Box, Capsule, Sphere
from scenarios.generators import generator, start_clearance
from scenarios.obstacles import point_distance
from scenarios.robot_source import label, load_robot, slug
from scenarios.schema import RobotFile, Scenario
from scenarios.traps import arm_frame

KINDS = ("tabletop", "shelf", "bin")

#: Smallest distance [m] of any obstacle to the target.
TARGET_CLEARANCE_M = 0.06
#: Smallest goal clearance [m] (:func:`scenarios.goal_clearance.goal_clearance`) of a scene: 5 mm.
GOAL_CLEARANCE_M = 0.005


def _frame(robot: str | RobotFile):
    p0, h, ell = arm_frame(robot)
    side = np.cross([0.0, 0.0, 1.0], h)
    return p0, h, side, np.array([0.0, 0.0, 1.0]), ell, float(np.arctan2(h[1], h[0]))


def _box(center, half, yaw) -> dict:
    return {
        "type": "box",
        "center": np.round(center, 4).tolist(),
        "half_extents": np.round(half, 4).tolist(),
        "rpy": [0.0, 0.0, round(yaw, 6)],
    }


def _object(rng, base: np.ndarray, yaw: float) -> dict:
    """A random small object standing on the point ``base`` (its bottom)."""
    kind = rng.choice(["box", "sphere", "capsule"])
    if kind == "box":
        half = rng.uniform([0.02, 0.02, 0.03], [0.05, 0.05, 0.08])
        return _box(base + [0.0, 0.0, half[2]], half, yaw + rng.uniform(-0.5, 0.5))
    if kind == "sphere":
        r = float(rng.uniform(0.025, 0.05))
        return {"type": "sphere", "center": np.round(base + [0.0, 0.0, r], 4).tolist(), "radius": round(r, 4)}
    r, height = float(rng.uniform(0.015, 0.03)), float(rng.uniform(0.06, 0.16))
    return {
        "type": "capsule",
        "a": np.round(base + [0.0, 0.0, r], 4).tolist(),
        "b": np.round(base + [0.0, 0.0, r + height], 4).tolist(),
        "radius": round(r, 4),
    }


def _primitive(spec: dict):
    if spec["type"] == "box":
        from scenarios.obstacles import rpy_matrix

        return Box(spec["center"], spec["half_extents"], rotation=rpy_matrix(spec["rpy"]))
    if spec["type"] == "sphere":
        return Sphere(spec["center"], spec["radius"])
    return Capsule(spec["a"], spec["b"], spec["radius"])


def _tabletop(rng, robot):
    p0, h, s, z, ell, yaw = _frame(robot)
    ahead, drop = rng.uniform(0.1, 0.25) * ell, rng.uniform(0.25, 0.4) * ell
    top = p0 + ahead * h - drop * z
    half = np.array([0.2 * ell, 0.35 * ell, 0.02])
    table = top + 0.1 * ell * h - [0.0, 0.0, half[2]]
    target = top + rng.uniform(0.0, 0.15) * ell * h + rng.uniform(-0.15, 0.15) * ell * s
    target = target + rng.uniform(0.05, 0.15) * ell * z
    specs = [_box(table, half, yaw)]
    for _ in range(int(rng.integers(4, 12))):
        angle, radius = rng.uniform(0, 2 * np.pi), rng.uniform(0.07, 0.25)
        base = target + radius * (np.cos(angle) * h + np.sin(angle) * s)
        base[2] = top[2]
        specs.append(_object(rng, base, yaw))
    return specs, target


def _shelf(rng, robot):
    p0, h, s, z, ell, yaw = _frame(robot)
    front = p0 + rng.uniform(0.15, 0.25) * ell * h
    width, depth, height = rng.uniform(0.18, 0.25) * ell, 0.15 * ell, rng.uniform(0.16, 0.2) * ell
    bottom = front[2] - rng.uniform(0.15, 0.3) * ell
    center = front + depth * h
    board = 0.01
    specs = []
    for sign in (-1.0, 1.0):  # side boards
        c = center + sign * (width + board) * s
        c[2] = bottom + height
        specs.append(_box(c, [depth, board, height + board], yaw))
    for level in (0.0, 1.0, 2.0):  # bottom, middle and top boards
        c = center.copy()
        c[2] = bottom + level * height
        specs.append(_box(c, [depth, width, board], yaw))
    cell = int(rng.integers(0, 2))
    target = front + rng.uniform(0.05, 0.1) * ell * h + rng.uniform(-0.5, 0.5) * width * s
    target[2] = bottom + cell * height + rng.uniform(0.35, 0.6) * height
    for _ in range(int(rng.integers(0, 8))):
        base = center + rng.uniform(-0.8, 0.8) * depth * h + rng.uniform(-0.9, 0.9) * width * s
        base[2] = bottom + int(rng.integers(0, 3)) * height + board
        specs.append(_object(rng, base, yaw))
    return specs, target


def _bin(rng, robot):
    p0, h, s, z, ell, yaw = _frame(robot)
    half = rng.uniform(0.1, 0.16) * ell
    depth = rng.uniform(0.08, 0.14) * ell
    center = p0 + rng.uniform(0.15, 0.3) * ell * h + rng.uniform(-0.1, 0.1) * ell * s
    floor_z = p0[2] - rng.uniform(0.25, 0.4) * ell
    wall = 0.01
    specs = [_box([*center[:2], floor_z - wall], [half, half, wall], yaw)]
    for axis in (h, s):
        for sign in (-1.0, 1.0):
            c = center + sign * (half + wall) * axis
            c[2] = floor_z + depth
            along = [wall, half + 2 * wall] if axis is h else [half + 2 * wall, wall]
            specs.append(_box(c, [*along, depth], yaw))
    target = center + rng.uniform(-0.4, 0.4) * half * h + rng.uniform(-0.4, 0.4) * half * s
    target[2] = floor_z + rng.uniform(0.5, 0.9) * 2 * depth
    for _ in range(int(rng.integers(0, 8))):
        angle, radius = rng.uniform(0, 2 * np.pi), rng.uniform(1.3, 2.0) * half
        base = center + radius * (np.cos(angle) * h + np.sin(angle) * s)
        base[2] = floor_z - 2 * wall
        specs.append(_object(rng, base, yaw))
    return specs, target


def _goal_clear(robot: str | RobotFile, primitives, target: np.ndarray, floor_m: float) -> bool:
    """Whether some posture puts the tool on ``target`` with the control spheres ``floor_m`` [m] clear."""
    from scenarios.goal_clearance import goal_clearance

    clearance = goal_clearance(load_robot(robot), primitives, target).clearance_m
    return bool(clearance >= floor_m)  # nan (no posture reaches the target): False


BUILDERS = {"tabletop": _tabletop, "shelf": _shelf, "bin": _bin}


def clutter_scene(
    seed: int, i: int, robot: str | RobotFile = "panda", goal_clearance_m: float | None = GOAL_CLEARANCE_M
) -> tuple[str, list[dict], np.ndarray]:
    """Kind, obstacle specs (5-12) and target of scenario ``i`` (see the module docstring).

    ``goal_clearance_m=None`` skips the goal check (the draw the check starts from).
    """
    rng = np.random.default_rng([seed, i, 7])
    kind = KINDS[i % 3]
    for _ in range(200):
        specs, target = BUILDERS[kind](rng, robot)
        primitives = [_primitive(spec) for spec in specs]
        primitives = [p for p in primitives if point_distance(p, target) >= TARGET_CLEARANCE_M]
        if len(primitives) != len(specs) or not 5 <= len(specs) <= 12:
            continue
        if target[2] < 0.05 or start_clearance(robot, primitives) < 0.02:
            continue
        if goal_clearance_m is not None and not _goal_clear(robot, primitives, target, goal_clearance_m):
            continue
        return kind, specs, target
    raise RuntimeError(f"no clutter scene clear of {robot} for seed {seed}, scenario {i}")


@generator("clutter")
def clutter(n: int, seed: int = 0, robot: str | RobotFile = "panda") -> list[Scenario]:
    """Tabletop, shelf and bin scenes for ``robot`` (see the module docstring)."""
    out = []
    for i in range(n):
        kind, specs, target = clutter_scene(seed, i, robot)
        out.append(
            Scenario.model_validate(
                {
                    "name": f"clutter-{slug(robot)}-{seed}-{i}",
                    "description": (
                        f"{kind} scene {i} of seed {seed} for {label(robot)}, {len(specs)} obstacles"
                    ),
                    "robot": robot,
                    "targets": [{"position": np.round(target, 4).tolist()}],
                    "obstacles": specs,
                    "duration_s": 5.0,
                    "seed": seed + i,
                    "tags": ["suite", "clutter", kind],
                }
            )
        )
    return out
