"""Obstacle primitives as meshcat objects, and the nearest obstacle to the robot's control spheres.

Each primitive becomes one meshcat geometry in its own frame plus a homogeneous transform world-from-shape:

- sphere: ``Sphere(r)`` at the centre;
- box: ``Box(2 h)`` at the centre with the box rotation;
- capsule ``a, b, r``: a capsule mesh along its local ``z`` axis, rotated so that ``z = (b - a)/|b - a|``,
  at the midpoint;
- plane ``n . p <= d``: a thin square slab (``PLANE_SIZE_M`` wide, ``PLANE_THICKNESS_M`` thick) whose top face
  lies on the plane, ``z = n``;
- mesh: its triangles, world coordinates (identity transform);
- point cloud: its points (at most ``MAX_DRAWN_POINTS``, a seeded subsample beyond), world coordinates.

Signed distances (for :func:`nearest`) come from the core, :mod:`rmp.geometry.distance`.
"""

from __future__ import annotations

import numpy as np

from rmp.geometry import Box, Capsule, Mesh, Plane, PointCloud, Primitive, Sphere
from rmp.geometry.obstacle_set import ObstacleSet

PLANE_SIZE_M = 3.0
PLANE_THICKNESS_M = 0.01
MAX_DRAWN_POINTS = 50_000


def rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """Return a rotation matrix whose third column is the unit vector along ``axis``."""
    z = np.asarray(axis, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Return the 4x4 transform ``[[R, p], [0, 1]]``."""
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = translation
    return transform


def shape_key(primitive: Primitive) -> tuple:
    """Return what fixes the primitive's meshcat geometry (type and sizes, not its pose)."""
    if isinstance(primitive, Sphere):
        return ("sphere", round(primitive.radius, 9))
    if isinstance(primitive, Box):
        return ("box", *np.round(primitive.half_extents, 9))
    if isinstance(primitive, Capsule):
        return (
            "capsule",
            round(float(np.linalg.norm(primitive.b - primitive.a)), 9),
            round(primitive.radius, 9),
        )
    if isinstance(primitive, Plane):
        return ("plane",)
    if isinstance(primitive, Mesh | PointCloud):
        return (type(primitive).__name__, id(primitive))
    raise TypeError(f"unsupported obstacle {type(primitive).__name__}; valid: Sphere, Box, Capsule, Plane")


def geometry(primitive: Primitive):
    """Return the meshcat geometry of ``primitive`` in its own frame (see :func:`transform`)."""
    import meshcat.geometry as mg

    if isinstance(primitive, Sphere):
        return mg.Sphere(primitive.radius)
    if isinstance(primitive, Box):
        return mg.Box(list(2.0 * primitive.half_extents))
    if isinstance(primitive, Capsule):
        from pinocchio.visualize.meshcat_visualizer import createCapsule

        return createCapsule(float(np.linalg.norm(primitive.b - primitive.a)), primitive.radius)
    if isinstance(primitive, Plane):
        return mg.Box([PLANE_SIZE_M, PLANE_SIZE_M, PLANE_THICKNESS_M])
    if isinstance(primitive, Mesh):
        return mg.TriangularMeshGeometry(primitive.vertices, primitive.faces)
    if isinstance(primitive, PointCloud):
        return mg.PointsGeometry(drawn_points(primitive).T.astype(np.float32))
    shape_key(primitive)  # raises the TypeError that lists the valid types
    raise AssertionError("unreachable")


def transform(primitive: Primitive) -> np.ndarray:
    """Return the 4x4 transform world-from-shape of ``primitive``'s meshcat geometry."""
    if isinstance(primitive, Sphere):
        return homogeneous(np.eye(3), primitive.center)
    if isinstance(primitive, Box):
        return homogeneous(primitive.rotation, primitive.center)
    if isinstance(primitive, Capsule):
        axis = primitive.b - primitive.a
        rotation = rotation_z_to(axis) if np.linalg.norm(axis) > 1e-12 else np.eye(3)
        return homogeneous(rotation, primitive.position)
    if isinstance(primitive, Plane):
        return homogeneous(
            rotation_z_to(primitive.normal), primitive.position - 0.5 * PLANE_THICKNESS_M * primitive.normal
        )
    if isinstance(primitive, Mesh | PointCloud):
        return np.eye(4)
    shape_key(primitive)
    raise AssertionError("unreachable")


def drawn_points(cloud: PointCloud) -> np.ndarray:
    """The points of ``cloud`` that are drawn (N, 3): all, or a seeded subsample of ``MAX_DRAWN_POINTS``."""
    points = cloud.points
    if len(points) > MAX_DRAWN_POINTS:
        points = points[np.random.default_rng(0).choice(len(points), MAX_DRAWN_POINTS, replace=False)]
    return points


def nearest(points: np.ndarray, radii: np.ndarray, obstacles) -> int | None:
    """Return the index of the obstacle closest to the spheres ``(points, radii)``, or ``None`` if none.

    The gap of sphere ``k`` to obstacle ``i`` is ``phi_i(p_k) - r_k``, with the signed distances ``phi`` of
    :class:`rmp.geometry.obstacle_set.ObstacleSet`; the nearest has the smallest gap over the spheres.
    """
    if len(obstacles) == 0 or len(points) == 0:
        return None
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    phi = np.empty((len(points), len(obstacles)))
    primitive = [i for i, ob in enumerate(obstacles) if not isinstance(ob, Mesh | PointCloud)]
    if primitive:
        phi[:, primitive] = ObstacleSet([obstacles[i] for i in primitive]).distances(points)
    for i, ob in enumerate(obstacles):
        if isinstance(ob, Mesh | PointCloud):
            phi[:, i] = ob.distances(points)
    gaps = phi - np.asarray(radii, dtype=float).reshape(-1, 1)
    return int(np.argmin(gaps.min(axis=0)))
