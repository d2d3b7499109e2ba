"""Obstacles packed into arrays, so that the distances of all point/obstacle pairs take one compiled call."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rmp.errors import InvalidGain
from rmp.geometry import distance
from rmp.geometry.primitives import Primitive


class ObstacleSet:
    """Obstacles with their parameters packed by :func:`rmp.geometry.distance.pack`.

    ``distances(p)`` gives the signed distance of every point to every obstacle (P, O), in the order given;
    ``terms(p, o, r)`` the gradient, curvature and exact distance for selected (point, obstacle) pairs
    (see :mod:`rmp.geometry.distance`).

    Attributes:
        obstacles: the primitives, in order.
        kinds: type code of each obstacle (O,).
        params: packed parameters (O, ``distance.PARAMS``).
        velocities: linear velocity of each obstacle (O, 3) [m/s].
        moving: whether any obstacle has a non-zero velocity.

    """

    def __init__(self, obstacles: Sequence[Primitive]):
        self.obstacles = list(obstacles)
        for i, ob in enumerate(self.obstacles):
            if type(ob) not in distance.KINDS:
                raise InvalidGain(
                    f"obstacle {i} is a {type(ob).__name__}; valid types: Sphere, Box, Capsule, Plane"
                )
        self.kinds, self.params = distance.pack(self.obstacles)
        self.velocities = np.array([ob.velocity for ob in self.obstacles], dtype=float).reshape(-1, 3)
        self.moving = bool(np.any(self.velocities))

    def __len__(self) -> int:
        return len(self.obstacles)

    def replace(self, index: int, obstacle: Primitive) -> bool:
        """Put ``obstacle`` in place of obstacle ``index`` in the packed arrays, if it is of the same kind.

        The arrays then hold what a new set with ``obstacle`` at ``index`` would hold, bit for bit.

        Returns:
            Whether it was done (``False``, nothing changed: ``index`` is out of range or the kinds differ).

        """
        if not 0 <= index < len(self.obstacles) or distance.KINDS.get(type(obstacle)) != self.kinds[index]:
            return False
        row = self.params[index]
        row[:] = 0.0
        distance.pack_row(obstacle, row)
        self.velocities[index] = obstacle.velocity
        self.obstacles[index] = obstacle
        self.moving = bool(np.count_nonzero(self.velocities))  # velocities.any(), at a quarter of its cost
        return True

    def distances(self, p: np.ndarray) -> np.ndarray:
        """Signed distances (P, O) [m] of points ``p`` (P, 3) to every obstacle."""
        return distance.all_distances(np.ascontiguousarray(p, dtype=float), self.kinds, self.params)

    def terms(self, p: np.ndarray, obstacle: np.ndarray, r: np.ndarray):
        """Unit gradients (A, 3), curvatures ``r^T H r`` (A,) and exact signed distances (A,) for pairs."""
        return distance.pair_terms(
            np.ascontiguousarray(p, dtype=float),
            np.asarray(obstacle, dtype=np.int64),
            self.kinds,
            self.params,
            np.ascontiguousarray(r, dtype=float),
        )
