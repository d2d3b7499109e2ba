"""The collision geometry of each link as a point set that its control spheres must cover.

Which geometry:
    For each collision geometry object of the (reduced) model, the original mesh is read from its file
    with the geometry object's ``meshScale``; boxes, cylinders, spheres and capsules are replaced by points on
    their surface (corners of a box; rings of :data:`RING_POINTS` points for round shapes). The points ``p_g``
    of a geometry object are given in its parent joint's frame by ``placement``; they are brought to the
    coordinates of the link's BODY frame ``f = parentFrame`` by ``p_f = (X_jf)^{-1} X_jg p_g`` with ``X_jf =
    model.frames[f].placement`` (joint-from-frame). A link whose frame hangs on the universe joint (a base
    fixed to the world) gets no spheres: the controller cannot move it. Links that a locked joint welded to
    another (the Panda fingers) keep their own BODY frame and their own spheres.

What is covered:
    The point set ``P`` of a link holds every vertex of its collision geometry and a triangular grid on the
    surface of each object's convex hull, with grid edges no longer than the tolerance ``tau``, so that every
    point of the hull surface lies within ``tau / sqrt(3)`` of ``P``. The spheres ``(c_s, r_s)`` of a link
    cover ``P`` exactly: the coverage error

        e(v) = min_s (|v - c_s| - r_s)

    is ``<= 0`` for ``v`` in ``P`` (after rounding). Since ``e`` is 1-Lipschitz, ``e <= tau / sqrt(3)`` on the
    whole hull surface. The check (and the tests) require ``e(v) <= tau`` on ``P``. Round primitives are
    replaced by the circumscribed polytope of their points (rings of radius ``r / cos(pi / RING_POINTS)``), so
    covering the polytope covers the primitive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import cdist

from robots.errors import RobotError
from robots.robot import Robot, Spheres

TOLERANCE = 0.005
"""Default coverage tolerance ``tau`` [m]."""
RING_POINTS = 64
"""Points per circle when a round primitive is turned into points."""


@dataclass(frozen=True)
class LinkGeometry:
    """The collision geometry of one link, in the coordinates of its BODY frame.

    Attributes:
        frame: Pinocchio frame name of the link.
        vertices: vertices of the link's collision geometry [m], shape ``(V, 3)``.
        points: the point set ``P`` that the spheres must cover (vertices and hull-surface grid) [m],
            shape ``(N, 3)``.
        hulls: half-space form ``A x + b <= 0`` of each object's convex hull, each of shape ``(F, 4)``.

    """

    frame: str
    vertices: np.ndarray
    points: np.ndarray
    hulls: tuple[np.ndarray, ...]

    def depth(self, x: np.ndarray) -> np.ndarray:
        """Return the depth ``d_in(x) = max_h min_f -(A_hf x + b_hf)`` [m] of points ``x`` (shape ``(M, 3)``).

        For ``x`` inside hull ``h``, the ball of radius ``d_in(x)`` around ``x`` lies in the solid, so a
        sphere ``(x, r)`` sticks out of the link by at most ``r - d_in(x)``. Negative outside every hull.
        """
        depth = np.full(len(x), -np.inf)
        for hull in self.hulls:
            depth = np.maximum(depth, np.min(-(x @ hull[:, :3].T + hull[:, 3]), axis=1))
        return depth


# ----------------------------------------------------------------------------------------------------
# Geometry -> points


def _fibonacci_directions(count: int) -> np.ndarray:
    """Return ``count`` nearly uniform unit vectors (Fibonacci lattice), shape ``(count, 3)``."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    rho = np.sqrt(1.0 - z**2)
    return np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])


def _ring(radius: float, z: float) -> np.ndarray:
    """Return the corners of the regular polygon circumscribed about the circle ``radius`` at height ``z``."""
    angle = 2.0 * math.pi * np.arange(RING_POINTS) / RING_POINTS
    outer = radius / math.cos(math.pi / RING_POINTS)
    return np.column_stack([outer * np.cos(angle), outer * np.sin(angle), np.full(RING_POINTS, z)])


def _ball_directions() -> np.ndarray:
    """Return points whose convex hull contains the unit ball, and is as tight as the lattice allows.

    The Fibonacci directions are scaled by ``1 / d`` with ``d`` the distance of the closest hull face to the
    origin, so every face is at least 1 from the origin.
    """
    directions = _fibonacci_directions(4 * RING_POINTS)
    inner = float(np.min(-ConvexHull(directions).equations[:, 3]))
    return directions / inner


def _geometry_vertices(geometry: pin.GeometryObject) -> np.ndarray:
    """Return the vertices of one collision object in its own coordinates [m], shape ``(V, 3)``.

    Meshes are read from their file (scaled by ``meshScale``); primitives become points on their surface.

    Raises:
        RobotError: for a geometry type this module does not know (the message lists the known ones).

    """
    shape = geometry.geometry
    if isinstance(shape, coal.Box):
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        return corners * np.asarray(shape.halfSide)
    if isinstance(shape, coal.Cylinder):
        return np.vstack([_ring(shape.radius, -shape.halfLength), _ring(shape.radius, shape.halfLength)])
    if isinstance(shape, coal.Sphere):
        return shape.radius * _ball_directions()
    if isinstance(shape, coal.Capsule):
        cap = shape.radius * _ball_directions()
        offset = np.where(cap[:, 2:] >= 0.0, shape.halfLength, -shape.halfLength)
        return cap + np.column_stack([np.zeros((len(cap), 2)), offset])
    if isinstance(shape, coal.ConvexBase | coal.BVHModelBase):
        if geometry.meshPath and not geometry.meshPath.isupper():
            mesh = coal.MeshLoader().load(geometry.meshPath, np.asarray(geometry.meshScale, dtype=float))
            return np.array(mesh.vertices(), dtype=float)
        if isinstance(shape, coal.ConvexBase):
            return np.array(shape.points(), dtype=float) * np.asarray(geometry.meshScale)
    known = "Box, Cylinder, Sphere, Capsule, Convex/mesh"
    raise RobotError(
        f"collision object {geometry.name!r} has type {type(shape).__name__}; known types: {known}"
    )


def _triangle_grid(a: np.ndarray, b: np.ndarray, c: np.ndarray, spacing: float) -> np.ndarray:
    """Return points on the triangle ``abc`` (``ab`` its longest edge) in rows parallel to ``ab``.

    Rows are at most ``spacing`` apart and so are the points of a row, so that every point of the triangle
    lies within ``sqrt(5)/2 * spacing`` of one of them.
    """
    length = float(np.linalg.norm(b - a))
    height = 2.0 * _triangle_area(a, b, c) / max(length, 1e-12)
    rows = max(1, math.ceil(height / spacing - 1e-9))
    chunks = []
    for j in range(rows + 1):
        t = j / rows
        p, q = a + t * (c - a), b + t * (c - b)
        count = max(1, math.ceil((1.0 - t) * length / spacing - 1e-9))
        chunks.append(p + np.linspace(0.0, 1.0, count + 1)[:, None] * (q - p))
    return np.vstack(chunks)


def _triangle_area(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return 0.5 * float(np.linalg.norm(np.cross(b - a, c - a)))


def _surface_grid(vertices: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Return a grid on the convex hull surface of ``vertices`` and the hull's planes ``(F, 4)``."""
    try:
        hull = ConvexHull(vertices)
    except QhullError:  # flat or degenerate: the vertices alone
        return vertices, None
    chunks = []
    for triangle in vertices[hull.simplices]:
        edges = np.linalg.norm(triangle - np.roll(triangle, -1, axis=0), axis=1)  # edge i: vertex i -> i + 1
        i = int(np.argmax(edges))
        a, b, c = triangle[i], triangle[(i + 1) % 3], triangle[(i + 2) % 3]
        chunks.append(_triangle_grid(a, b, c, spacing))
    return np.vstack(chunks), hull.equations


def link_geometry(robot: Robot, tolerance: float = TOLERANCE) -> dict[str, LinkGeometry]:
    """Collect the collision geometry of every movable link, in its BODY frame's coordinates.

    Args:
        robot: a loaded robot.
        tolerance: coverage tolerance ``tau`` [m]; the hull-surface grid has edges no longer than it.

    Returns:
        One entry per link frame, in model frame order; links fixed to the world are left out.

    """
    model = robot.model
    grouped: dict[int, list[pin.GeometryObject]] = {}
    for geometry in robot.collision_model.geometryObjects:
        if model.frames[geometry.parentFrame].parentJoint == 0:  # fixed to the world: never moves
            continue
        grouped.setdefault(geometry.parentFrame, []).append(geometry)
    links = {}
    for frame_id in sorted(grouped):
        frame = model.frames[frame_id]
        frame_from_joint = frame.placement.inverse()
        vertices, points, hulls = [], [], []
        for geometry in grouped[frame_id]:
            local = _geometry_vertices(geometry)
            transform = frame_from_joint * geometry.placement
            in_frame = local @ transform.rotation.T + transform.translation
            grid, planes = _surface_grid(in_frame, 0.5 * tolerance)
            vertices.append(in_frame)
            points.extend([in_frame, grid])
            if planes is not None:
                hulls.append(planes)
        all_points = np.unique(np.round(np.vstack(points), 12), axis=0)
        links[frame.name] = LinkGeometry(frame.name, np.vstack(vertices), all_points, tuple(hulls))
    return links


def coverage_errors(links: dict[str, LinkGeometry], spheres: Spheres) -> dict[str, float]:
    """Return the largest coverage error ``max_v min_s (|v - c_s| - r_s)`` [m] of each link's point set.

    A link without spheres has error ``inf``.
    """
    frames = np.array(spheres.frames)
    errors = {}
    for name, link in links.items():
        mask = frames == name
        if not np.any(mask):
            errors[name] = math.inf
            continue
        distance = cdist(link.points, spheres.centers[mask])
        errors[name] = float(np.max(np.min(distance - spheres.radii[mask][None], axis=1)))
    return errors
