r"""Bounding capsules of coal geometries, and the lower bound they give on the distance of two geometries.

A capsule ``C(a, b, r)`` is every point within ``r`` [m] of the segment ``[a, b]``. It is convex, so a
capsule that holds every vertex of a convex hull holds the whole hull, and for two shapes inside capsules
``C_1, C_2``

    d(G_1, G_2) >= |s_1 - s_2| - r_1 - r_2,

with ``|s_1 - s_2|`` the distance between the two segments (a signed bound: it holds for penetration depths
too, since a penetration inside the capsules is at most their overlap). :func:`bounding_capsule` fits one per
geometry, in the geometry's own frame, and :func:`capsule_bounds` gives the bounds of geometry pairs placed by
their joints, compiled:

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

import math
import weakref

import coal
import numpy as np

from rmp.kernels.jit import inline, njit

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


@njit
def capsule_bounds(T, joints, ends, radii, first, second, threshold, world, bounds, candidates):
    """Capsule lower bounds of every pair; write the pairs under ``threshold`` [m] into ``candidates``.

    Args:
        T: joint placements (njoints, 4, 4).
        joints: parent joint of each geometry (G,).
        ends: capsule segment ends in the parent joint's frame (G, 2, 3) [m].
        radii: capsule radii (G,) [m].
        first: geometry index of each pair's first member (P,).
        second: geometry index of each pair's second member (P,).
        threshold: pairs whose bound is below it are candidates [m].
        world: buffer (G, 2, 3) for the segment ends in the world frame.
        bounds: output (P,), the bound of each pair [m].
        candidates: output (P,), the candidate pair indices in increasing order.

    Returns:
        ``(count, smallest bound)``: the number of candidates and the smallest bound over all pairs
        (``inf`` without pairs).

    """
    for g in range(joints.shape[0]):
        Tj = T[joints[g]]
        for e in range(2):
            for i in range(3):
                world[g, e, i] = (
                    Tj[i, 0] * ends[g, e, 0] + Tj[i, 1] * ends[g, e, 1] + Tj[i, 2] * ends[g, e, 2] + Tj[i, 3]
                )
    count, best = 0, np.inf
    for k in range(first.shape[0]):
        a, b = first[k], second[k]
        bound = segment_distance(world[a, 0], world[a, 1], world[b, 0], world[b, 1]) - radii[a] - radii[b]
        bounds[k] = bound
        if bound < best:
            best = bound
        if bound < threshold:
            candidates[count] = k
            count += 1
    return count, best


@inline
def segment_distance(p1, q1, p2, q2):
    """Distance [m] between the segments ``[p1, q1]`` and ``[p2, q2]`` (closest points by clamped lines)."""
    w0, w1, w2 = segment_gap(p1, q1, p2, q2)
    return math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)


@inline
def segment_gap(p1, q1, p2, q2):
    """``c_1 - c_2`` (3 floats) for the closest points ``c_1`` of ``[p1, q1]`` and ``c_2`` of ``[p2, q2]``."""
    d10, d11, d12 = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d20, d21, d22 = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    r0, r1, r2 = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = d10 * d10 + d11 * d11 + d12 * d12
    e = d20 * d20 + d21 * d21 + d22 * d22
    f = d20 * r0 + d21 * r1 + d22 * r2
    if a <= 0.0 and e <= 0.0:
        s = t = 0.0
    elif a <= 0.0:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d10 * r0 + d11 * r1 + d12 * r2
        if e <= 0.0:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d10 * d20 + d11 * d21 + d12 * d22
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    w0 = r0 + d10 * s - d20 * t
    w1 = r1 + d11 * s - d21 * t
    w2 = r2 + d12 * s - d22 * t
    return w0, w1, w2
