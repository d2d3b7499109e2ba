r"""Bounding capsules of coal geometries, and the lower bound they give on the distance of two geometries.

A capsule ``C(a, b, r)`` is every point within ``r`` [m] of the segment ``[a, b]``. It is convex, so a
capsule that holds every vertex of a convex hull holds the whole hull, and for two shapes inside capsules
``C_1, C_2``

    d(G_1, G_2) >= |s_1 - s_2| - r_1 - r_2,

with ``|s_1 - s_2|`` the distance between the two segments (a signed bound: it holds for penetration depths
too, since a penetration inside the capsules is at most their overlap). :func:`bounding_capsule` fits one per
geometry, in the geometry's own frame:

- convex hulls and meshes (``coal.Convex``, ``coal.BVHModel*``): over their vertices, the axis taken from
  the principal directions of the vertices and the frame axes, whichever gives the smallest capsule; the
  radius is the largest distance of a vertex from the axis, the segment as short as the vertices allow;
- boxes: the same over the eight corners; spheres, capsules and cylinders (radius ``R``, half length ``h``:
  the segment ``[-h, h]`` on ``z``, radius ``R``) and cones exactly; ellipsoids by their largest radius;
- any other shape: the corners of its local axis-aligned bounding box.

Every fit is verified on the points it was made from and grown by the shape's swept-sphere radius and by
:data:`MARGIN_M`, so the bound holds up to the round-off of the distance computations.
"""

from __future__ import annotations

import weakref

import coal
import numpy as np

MARGIN_M = 1e-9
"""Extra radius [m] of every bounding capsule (round-off of the fit)."""

#: fitted capsules by the id of their geometry object, with a weak reference to it (the entry goes with it)
_FITTED: dict[int, tuple] = {}


def box_corners(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The eight corners (8, 3) of the axis-aligned box ``[low, high]``."""
    pick = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    return np.where(pick == 0, low, high)


def _points(geometry) -> np.ndarray | None:
    """Points whose convex hull holds ``geometry`` (``None`` for the shapes fitted in closed form)."""
    if isinstance(geometry, coal.Box):
        half = np.asarray(geometry.halfSide, dtype=float)
        return box_corners(-half, half)
    if isinstance(geometry, coal.ConvexBase) or hasattr(geometry, "points"):
        return np.asarray(geometry.points(), dtype=float).reshape(-1, 3)
    if hasattr(geometry, "vertices") and callable(geometry.vertices):
        return np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
    return None


def _closed_form(geometry):
    """``(a, b, r)`` of the shapes whose bounding capsule is known exactly, else ``None``."""
    z = np.array([0.0, 0.0, 1.0])
    if isinstance(geometry, coal.Sphere):
        return np.zeros(3), np.zeros(3), float(geometry.radius)
    if isinstance(geometry, coal.Capsule | coal.Cylinder | coal.Cone):
        h = float(geometry.halfLength)
        return -h * z, h * z, float(geometry.radius)
    if isinstance(geometry, coal.Ellipsoid):
        return np.zeros(3), np.zeros(3), float(np.max(geometry.radii))
    return None


def _fit_on_axis(points: np.ndarray, center: np.ndarray, axis: np.ndarray):
    """The shortest capsule on the line ``center + t axis`` (unit ``axis``) that holds every point."""
    rel = points - center
    t = rel @ axis
    rho = np.linalg.norm(rel - np.outer(t, axis), axis=1)
    r = float(rho.max())
    reach = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
    t0, t1 = float(np.min(t + reach)), float(np.max(t - reach))
    if t0 > t1:  # short shape: any point of [t1, t0] is a centre that holds every point
        t0 = t1 = 0.5 * (t0 + t1)
    return center + t0 * axis, center + t1 * axis, r


def segment_point_distances(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distances [m] of ``points`` (N, 3) to the segment ``[a, b]``."""
    d = b - a
    length2 = float(d @ d)
    s = np.zeros(len(points)) if length2 == 0.0 else np.clip((points - a) @ d / length2, 0.0, 1.0)
    return np.linalg.norm(points - (a + s[:, None] * d), axis=1)


def bounding_capsule(geometry) -> tuple[np.ndarray, np.ndarray, float]:
    """A capsule ``(a (3,), b (3,), r)`` in the geometry's frame that holds the whole geometry [m].

    Fitted once per geometry object (a robot's links are fitted on its first flow); copies are returned.
    """
    key = id(geometry)
    hit = _FITTED.get(key)
    if hit is None or hit[0]() is not geometry:
        try:
            ref = weakref.ref(geometry, lambda _, key=key: _FITTED.pop(key, None))
        except TypeError:  # not weakly referable: fitted every time
            return _fit(geometry)
        hit = (ref, _fit(geometry))
        _FITTED[key] = hit
    a, b, r = hit[1]
    return a.copy(), b.copy(), r


def _fit(geometry) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`bounding_capsule`, computed."""
    swept = float(geometry.getSweptSphereRadius()) if hasattr(geometry, "getSweptSphereRadius") else 0.0
    exact = _closed_form(geometry)
    if exact is not None:
        a, b, r = exact
        return a, b, r + swept + MARGIN_M
    points = _points(geometry)
    if points is None or len(points) == 0:
        geometry.computeLocalAABB()
        box = geometry.aabb_local
        points = box_corners(np.asarray(box.min_, dtype=float), np.asarray(box.max_, dtype=float))
    center = points.mean(axis=0)
    _, directions = np.linalg.eigh(np.cov((points - center).T))  # principal directions, as columns
    best, best_volume = None, np.inf
    for axis in (*directions.T, *np.eye(3)):
        a, b, r = _fit_on_axis(points, center, axis / np.linalg.norm(axis))
        volume = np.pi * r * r * (np.linalg.norm(b - a) + 4.0 * r / 3.0)
        if volume < best_volume:
            best, best_volume = (a, b, r), volume
    a, b, r = best
    r = max(r, float(segment_point_distances(a, b, points).max()))  # the fit, verified
    return a, b, r + swept + MARGIN_M
