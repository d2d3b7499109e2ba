"""Ways around an obstacle, from what a flow is given: the target and the obstacles of the collision leaf.

Shared by :class:`~rmp.leaves.Detour` (the tool) and :class:`~rmp.leaves.BodyDetour` (the arm's body points).
For a point ``x`` with unit goal direction ``g`` (toward the target) and ``up`` axis ``u0``:

- sideways axis ``r = (g x u0) / |g x u0|`` and over axis ``o = r x g`` (perpendicular to ``g``, upward);
- the four ways ``WAYS = (+r, -r, +o, -o)`` (labels ``0..3``: left, right, over, under relative to the goal
  direction; a label names the same way from step to step);
- each way ``c`` is slid along the nearest obstacle's surface (outward normal ``n``):
  ``d = c - min(c . n, 0) n``, ``t = d / |d|``; a way whose slid direction is shorter than ``min_slide``
  would push into the obstacle and cannot be taken; so no way ever points into the nearest obstacle
  (``t . n >= 0``);
- a way is *open* when a probe from ``x`` along ``t`` (length ``probe_length`` [m]) keeps at least
  ``probe_ratio`` times the present clearance to every obstacle and stays above the ``floor`` height [m]
  (the plane the robot stands on): a side wall, a shelf board or the floor closing that way shuts it.
"""

from __future__ import annotations

import numpy as np

from rmp.geometry.obstacle_set import ObstacleSet

#: Names of the four ways, in label order.
WAYS = ("left", "right", "over", "under")

#: Points along each probe.
PROBE_POINTS = 8


def goal_axes(g: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sideways ``r`` and over ``o`` axes (P, 3) for unit goal directions ``g`` (P, 3) (module docstring)."""
    r = np.cross(g, up)
    norm = np.linalg.norm(r, axis=1)
    flat = norm < 1e-6  # going straight up or down: any horizontal axis will do
    if flat.any():
        r[flat] = np.cross(g[flat], [1.0, 0.0, 0.0])
        norm[flat] = np.linalg.norm(r[flat], axis=1)
    r /= norm[:, None]
    return r, np.cross(r, g)


def ways_around(
    x: np.ndarray, g: np.ndarray, obstacles: ObstacleSet, up: np.ndarray, min_slide: float
) -> tuple[np.ndarray, np.ndarray]:
    """The four slid ways around the nearest obstacle of every point.

    Args:
        x: Points (P, 3) [m].
        g: Unit goal directions (P, 3).
        obstacles: The obstacles (at least one).
        up: The up axis (3,).
        min_slide: Shortest slid direction that may be taken (``0 < min_slide <= 1``).

    Returns:
        ``(T, ok)``: unit directions (P, 4, 3) and whether each can be taken (P, 4).

    """
    r, o = goal_axes(g, up)
    C = np.stack([r, -r, o, -o], axis=1)  # (P, 4, 3)
    nearest = np.argmin(obstacles.distances(x), axis=1)
    normal = obstacles.terms(x, nearest, np.zeros_like(x))[0]  # (P, 3), outward unit gradients
    into = np.einsum("pwk,pk->pw", C, normal)
    C = C - np.minimum(into, 0.0)[:, :, None] * normal[:, None, :]
    length = np.linalg.norm(C, axis=2)
    ok = length >= min_slide
    return C / np.maximum(length, 1e-12)[:, :, None], ok


def open_ways(
    x: np.ndarray,
    T: np.ndarray,
    ok: np.ndarray,
    obstacles: ObstacleSet,
    probe_length: float,
    probe_ratio: float,
    floor: float,
) -> np.ndarray:
    """Which ways (P, 4) are open: takeable and probed clear (module docstring)."""
    P = x.shape[0]
    steps = np.linspace(0.0, probe_length, PROBE_POINTS + 1)[1:]
    probes = x[:, None, None, :] + steps[None, None, :, None] * T[:, :, None, :]  # (P, 4, S, 3)
    flat = probes.reshape(-1, 3)
    clearance = obstacles.distances(np.vstack([x, flat])).min(axis=1)
    here = np.maximum(clearance[:P], 0.0)
    along = clearance[P:].reshape(P, 4, PROBE_POINTS).min(axis=2)
    above = probes[..., 2].min(axis=2) >= floor
    return ok & above & (along >= probe_ratio * here[:, None])


def blocked(x: np.ndarray, target: np.ndarray, obstacles: ObstacleSet, reach: float, clearance):
    """Whether the straight way from each point toward the target is blocked, and the goal directions.

    Args:
        x: Points (P, 3) [m].
        target: The target (3,) [m].
        obstacles: The obstacles (at least one).
        reach: Length [m] of the part of the segment that is checked.
        clearance: A point of the segment closer than this [m] to an obstacle blocks it; a scalar or one
            value per point (P,).

    Returns:
        ``(blocked (P,) bool, g (P, 3) unit directions, distance (P,) [m])``.

    """
    d = target[None, :] - x
    dist = np.linalg.norm(d, axis=1)
    g = d / np.maximum(dist, 1e-12)[:, None]
    s = np.linspace(0.0, 1.0, 12)[None, :, None] * np.minimum(dist, reach)[:, None, None]
    ahead = x[:, None, :] + s * g[:, None, :]  # (P, 12, 3)
    near = obstacles.distances(ahead.reshape(-1, 3)).min(axis=1).reshape(len(x), -1).min(axis=1)
    return (near < clearance) & (dist > 1e-6), g, dist
