r"""The vertices of a geometry model's convex shapes, packed for the compiled GJK (:mod:`rmp.kernels.gjk`).

Convex hulls (``coal.ConvexBase``, e.g. ``coal.Convex``: their ``points``) and boxes (their eight corners)
without a swept-sphere radius are polytopes given by their vertices; every other shape (meshes, spheres,
cylinders, capsules, ...) is left to coal. Each polytope's vertices are stored in its parent joint's frame
(the geometry placement folded in), so a joint placement ``T_j`` maps them to the world, with:

- the vertex adjacency of hulls of more than :data:`SCAN_VERTICES` vertices (coal's ``neighbors``), for the
  support function's hill climbing; kept only when it is symmetric, every vertex has at least three
  neighbours and the graph is connected (else the support scans every vertex);
- a cube map of directions (:func:`rmp.kernels.gjk.cube_directions`): per cell the vertex highest along
  its centre direction, where the hill climbing starts;
- the mean of the vertices (a point inside the polytope: two of them give GJK's first direction).
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from rmp.kernels.gjk import cube_directions
from rmp.maps.capsule_bounds import box_corners

SCAN_VERTICES = 16
"""Polytopes with at most this many vertices are scanned whole by the support function."""


@dataclass(frozen=True)
class PackedHulls:
    """Every polytope of a geometry model, in arrays (the arguments of :func:`rmp.kernels.gjk.gjk_distance`).

    Attributes:
        vertices: (V, 3) vertices in their parent joint's frame [m].
        neighbours: (E,) adjacency as indices into ``vertices``.
        offsets: (V + 1,) ``neighbours[offsets[k]:offsets[k+1]]`` are vertex ``k``'s neighbours.
        hulls: (G, 3) per geometry its first vertex, its number of vertices (0 for a shape left to coal)
            and 1 if its support climbs the adjacency (0: a scan).
        table: (G, 6 CUBE^2) per geometry and cube map cell, the vertex highest along the cell's centre.
        centres: (G, 3) mean vertex in the parent joint's frame [m].

    """

    vertices: np.ndarray
    neighbours: np.ndarray
    offsets: np.ndarray
    hulls: np.ndarray
    table: np.ndarray
    centres: np.ndarray

    @property
    def count(self) -> np.ndarray:
        """(G,) number of vertices of each geometry (0: left to coal)."""
        return self.hulls[:, 1]


def polytope(geometry) -> tuple[np.ndarray, list[list[int]] | None] | None:
    """``(vertices (N, 3), adjacency or None)`` of a convex polytope shape in its own frame, else ``None``."""
    swept = float(geometry.getSweptSphereRadius()) if hasattr(geometry, "getSweptSphereRadius") else 0.0
    if swept != 0.0:
        return None
    if isinstance(geometry, coal.Box):
        half = np.asarray(geometry.halfSide, dtype=float)
        return box_corners(-half, half), None
    if isinstance(geometry, coal.ConvexBase):
        points = np.asarray(geometry.points(), dtype=float).reshape(-1, 3)
        if len(points) == 0:
            return None
        adjacency = None
        if len(points) > SCAN_VERTICES:
            adjacency = [[int(k) for k in geometry.neighbors(i)] for i in range(len(points))]
            if not _usable(adjacency):
                adjacency = None
        return points, adjacency
    return None


def _usable(adjacency: list[list[int]]) -> bool:
    """Whether a vertex graph is symmetric, connected and has at least three neighbours per vertex."""
    n = len(adjacency)
    edges = {(i, j) for i, row in enumerate(adjacency) for j in row}
    if any(len(row) < 3 or not all(0 <= j < n for j in row) for row in adjacency):
        return False
    if any((j, i) not in edges for i, j in edges):
        return False
    seen, todo = {0}, [0]
    while todo:
        for j in adjacency[todo.pop()]:
            if j not in seen:
                seen.add(j)
                todo.append(j)
    return len(seen) == n


def pack(geometry_model: pin.GeometryModel) -> PackedHulls:
    """The polytopes of ``geometry_model``'s objects, placed in their parent joints' frames."""
    objects = geometry_model.geometryObjects
    G = len(objects)
    directions = cube_directions()
    hulls, centres = np.zeros((G, 3), dtype=np.int64), np.zeros((G, 3))
    table = np.zeros((G, len(directions)), dtype=np.int64)
    vertices, neighbours, offsets, total = [], [], [], 0
    for g, obj in enumerate(objects):
        shape = polytope(obj.geometry)
        if shape is None:
            continue
        points, adjacency = shape
        R, p = obj.placement.rotation, obj.placement.translation
        placed = points @ R.T + p
        hulls[g] = total, len(placed), adjacency is not None
        table[g] = total + np.argmax(placed @ directions.T, axis=0)
        centres[g] = placed.mean(axis=0)
        vertices.append(placed)
        for row in adjacency or [[]] * len(placed):
            offsets.append(len(neighbours))
            neighbours += [total + j for j in row]
        total += len(placed)
    offsets.append(len(neighbours))
    return PackedHulls(
        vertices=np.concatenate(vertices) if vertices else np.zeros((0, 3)),
        neighbours=np.asarray(neighbours, dtype=np.int64),
        offsets=np.asarray(offsets, dtype=np.int64),
        hulls=hulls,
        table=table,
        centres=centres,
    )
