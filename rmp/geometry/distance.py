r"""Closed-form signed distances from points to primitives, compiled, in two phases for speed.

Every primitive is packed into one row of ``PARAMS`` floats with a type code (:func:`pack`), so that one
compiled loop handles any mix of obstacles. Phase 1, :func:`all_distances`: the signed distance ``phi`` [m]
(negative inside) of every point to every primitive, shape (P, O). Phase 2, :func:`pair_terms`: for A
selected (point, primitive) pairs, the unit gradient ``n = d phi / d p`` (A, 3), the curvature ``r^T H r``
(A,) of the Hessian ``H = d^2 phi / d p^2`` along the relative velocity ``r`` (A, 3), and ``phi`` (A,),
computed exactly. That is all the exact second derivative needs:
``d^2/dt^2 phi(p - s) = n . p_ddot + (p_dot - s_dot)^T H (p_dot - s_dot)`` for an obstacle translating at
constant velocity ``s_dot``.

- Sphere (centre ``c``, radius ``R``): ``w = p - c``, ``phi = |w| - R``, ``n = w/|w|``,
  ``H = (I - n n^T)/|w|``.
- Capsule (segment ``a b``, axis ``e = b - a``, radius ``R``): ``w = p - closest point``, ``phi = |w| - R``,
  ``n = w/|w|``, ``H = (I - n n^T - [0 < t < 1] e e^T / |e|^2)/|w|`` (``t`` the segment parameter).
- Box (centre, half extents ``h``, rotation ``R``): in box coordinates ``l``, ``d = |l| - h``; outside,
  ``phi = |max(d, 0)|``, ``n = R sign(l) max(d, 0)/phi``, ``H = R (D - n_l n_l^T) R^T / phi`` with ``D`` the
  diagonal of the axes where ``d > 0`` (zero on faces, an edge term on edges, a point term at corners);
  inside, ``phi = max_i d_i``, ``n = R sign(l_i) e_i`` on that axis, ``H = 0``.
- Plane (unit normal ``u``, offset ``o``): ``phi = u . p - o``, ``n = u``, ``H = 0``.

Row layout: sphere ``[c, R]``; capsule ``[a, b, R]``; box ``[c, h, R (row-major)]``; plane ``[u, o]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rmp.geometry.primitives import Box, Capsule, Plane, Primitive, Sphere
from rmp.kernels.jit import inline, njit

EPS = 1e-9
PARAMS = 15
SPHERE, CAPSULE, BOX, PLANE = 0, 1, 2, 3
KINDS = {Sphere: SPHERE, Capsule: CAPSULE, Box: BOX, Plane: PLANE}


def pack(obstacles: Sequence[Primitive]) -> tuple[np.ndarray, np.ndarray]:
    """Type codes (O,) and parameter rows (O, ``PARAMS``) of ``obstacles`` (see the module docstring)."""
    kinds = np.array([KINDS[type(ob)] for ob in obstacles], dtype=np.int64)
    params = np.zeros((len(obstacles), PARAMS))
    for row, ob in zip(params, obstacles, strict=True):
        pack_row(ob, row)
    return kinds, params


def pack_row(ob: Primitive, row: np.ndarray) -> None:
    """Write one primitive's parameter row into ``row`` (``PARAMS``,); unused entries are left as they are."""
    if isinstance(ob, Sphere):  # slices from arrays: a quarter of the cost of one tuple of their items
        row[:3], row[3] = ob.center, ob.radius
    elif isinstance(ob, Capsule):
        row[:3], row[3:6], row[6] = ob.a, ob.b, ob.radius
    elif isinstance(ob, Box):
        row[:3], row[3:6], row[6:] = ob.center, ob.half_extents, ob.rotation.reshape(9)
    else:
        row[:3], row[3] = ob.normal, ob.offset


@inline
def _capsule_point(prm, p0, p1, p2):
    """Closest point's offset ``w = p - closest``, segment parameter ``t`` (unclipped), ``|e|^2``."""
    e0, e1, e2 = prm[3] - prm[0], prm[4] - prm[1], prm[5] - prm[2]
    length2 = max(e0 * e0 + e1 * e1 + e2 * e2, EPS)
    t = ((p0 - prm[0]) * e0 + (p1 - prm[1]) * e1 + (p2 - prm[2]) * e2) / length2
    tc = min(max(t, 0.0), 1.0)
    return p0 - (prm[0] + tc * e0), p1 - (prm[1] + tc * e1), p2 - (prm[2] + tc * e2), t, length2


@inline
def _rotate_t(prm, w0, w1, w2):
    """``R^T w`` for the box rotation stored row-major in ``prm[6:15]``."""
    return (
        prm[6] * w0 + prm[9] * w1 + prm[12] * w2,
        prm[7] * w0 + prm[10] * w1 + prm[13] * w2,
        prm[8] * w0 + prm[11] * w1 + prm[14] * w2,
    )


@inline
def signed_distance(kind, prm, p0, p1, p2):
    """Signed distance [m] of the point ``(p0, p1, p2)`` to the primitive ``(kind, prm)``."""
    if kind == SPHERE:
        w0, w1, w2 = p0 - prm[0], p1 - prm[1], p2 - prm[2]
        return math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) - prm[3]
    if kind == CAPSULE:
        w0, w1, w2, _, _ = _capsule_point(prm, p0, p1, p2)
        return math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) - prm[6]
    if kind == BOX:
        l0, l1, l2 = _rotate_t(prm, p0 - prm[0], p1 - prm[1], p2 - prm[2])
        d0, d1, d2 = abs(l0) - prm[3], abs(l1) - prm[4], abs(l2) - prm[5]
        inside = max(d0, d1, d2)
        if inside > 0.0:
            o0, o1, o2 = max(d0, 0.0), max(d1, 0.0), max(d2, 0.0)
            return math.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
        return inside
    return prm[0] * p0 + prm[1] * p1 + prm[2] * p2 - prm[3]


@inline
def _point_terms(w0, w1, w2, r0, r1, r2):
    """``(r^T H r, |w|, n)`` of the distance ``|w|`` to a point, ``n = w / |w|``."""
    norm = max(math.sqrt(w0 * w0 + w1 * w1 + w2 * w2), EPS)
    n0, n1, n2 = w0 / norm, w1 / norm, w2 / norm
    nr = n0 * r0 + n1 * r1 + n2 * r2
    return (r0 * r0 + r1 * r1 + r2 * r2 - nr * nr) / norm, norm, n0, n1, n2


@inline
def _box_terms(prm, p0, p1, p2, r0, r1, r2):
    """:func:`distance_terms` of a box (see the module docstring)."""
    l0, l1, l2 = _rotate_t(prm, p0 - prm[0], p1 - prm[1], p2 - prm[2])
    v0, v1, v2 = _rotate_t(prm, r0, r1, r2)
    d0, d1, d2 = abs(l0) - prm[3], abs(l1) - prm[4], abs(l2) - prm[5]
    s0, s1, s2 = (1.0 if l0 >= 0.0 else -1.0), (1.0 if l1 >= 0.0 else -1.0), (1.0 if l2 >= 0.0 else -1.0)
    dmax = max(d0, d1, d2)
    if dmax > 0.0:
        o0, o1, o2 = max(d0, 0.0), max(d1, 0.0), max(d2, 0.0)
        phi = max(math.sqrt(o0 * o0 + o1 * o1 + o2 * o2), EPS)
        n0, n1, n2 = s0 * o0 / phi, s1 * o1 / phi, s2 * o2 / phi
        free2 = (
            (v0 * v0 if d0 > 0.0 else 0.0) + (v1 * v1 if d1 > 0.0 else 0.0) + (v2 * v2 if d2 > 0.0 else 0.0)
        )
        nr = n0 * v0 + n1 * v1 + n2 * v2
        quad = (free2 - nr * nr) / phi
    else:
        phi, quad = dmax, 0.0
        n0 = n1 = n2 = 0.0
        if d0 == dmax:
            n0 = s0
        elif d1 == dmax:
            n1 = s1
        else:
            n2 = s2
    return (
        quad,
        phi,
        prm[6] * n0 + prm[7] * n1 + prm[8] * n2,
        prm[9] * n0 + prm[10] * n1 + prm[11] * n2,
        prm[12] * n0 + prm[13] * n1 + prm[14] * n2,
    )


@inline
def distance_terms(kind, prm, p0, p1, p2, r0, r1, r2):
    """``(r^T H r, phi, n_x, n_y, n_z)`` at the point ``p`` moving at ``r`` relative to the primitive.

    ``phi`` is the signed distance, ``n`` its unit gradient and ``H`` its Hessian.
    """
    if kind == SPHERE:
        quad, norm, n0, n1, n2 = _point_terms(p0 - prm[0], p1 - prm[1], p2 - prm[2], r0, r1, r2)
        return quad, norm - prm[3], n0, n1, n2
    if kind == CAPSULE:
        w0, w1, w2, t, length2 = _capsule_point(prm, p0, p1, p2)
        quad, norm, n0, n1, n2 = _point_terms(w0, w1, w2, r0, r1, r2)
        if 0.0 < t < 1.0:
            er = (prm[3] - prm[0]) * r0 + (prm[4] - prm[1]) * r1 + (prm[5] - prm[2]) * r2
            quad -= er * er / length2 / norm
        return quad, norm - prm[6], n0, n1, n2
    if kind == BOX:
        return _box_terms(prm, p0, p1, p2, r0, r1, r2)
    return 0.0, prm[0] * p0 + prm[1] * p1 + prm[2] * p2 - prm[3], prm[0], prm[1], prm[2]


@njit
def all_distances(points, kinds, params):
    """Signed distances (P, O) [m] of points (P, 3) to the packed primitives ``kinds`` (O,), ``params``."""
    P, O = points.shape[0], kinds.shape[0]  # noqa: E741
    out = np.empty((P, O))
    for i in range(P):
        for o in range(O):
            out[i, o] = signed_distance(kinds[o], params[o], points[i, 0], points[i, 1], points[i, 2])
    return out


@njit
def pair_terms(points, obstacle, kinds, params, r):
    """Gradients (A, 3), curvatures (A,) and signed distances (A,) of pairs ``(points[a], obstacle[a])``.

    ``r`` (A, 3) holds the relative velocities.
    """
    A = points.shape[0]
    n, quad, phi = np.empty((A, 3)), np.empty(A), np.empty(A)
    for a in range(A):
        o = obstacle[a]
        quad[a], phi[a], n[a, 0], n[a, 1], n[a, 2] = distance_terms(
            kinds[o], params[o], points[a, 0], points[a, 1], points[a, 2], r[a, 0], r[a, 1], r[a, 2]
        )
    return n, quad, phi
