"""The contract of obstacles measured by a distance field (meshes, point clouds) rather than in closed form.

A field obstacle implements ``field_query(points, phi, normals, curvature)``, which fills the signed distance
``phi`` (P,) [m], the unit outward normal (P, 3) and the curvature along the normal (P,) of ``points`` (P, 3);
the collision map calls it each step. :meth:`DistanceField.distances` is the plain distance query on top.
"""

from __future__ import annotations

import numpy as np


class DistanceField:
    """Base of the obstacles that answer distance queries through ``field_query``."""

    def field_query(self, points, phi, normals, curvature) -> None:
        """Fill ``phi``, ``normals`` and ``curvature`` for ``points`` (module docstring)."""
        raise NotImplementedError

    def distances(self, points) -> np.ndarray:
        """Signed distances (P,) [m] of ``points`` (P, 3) to the obstacle."""
        points = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
        phi, normals = np.empty(len(points)), np.empty((len(points), 3))
        self.field_query(points, phi, normals, np.empty(len(points)))
        return phi
