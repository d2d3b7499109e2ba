r"""EPA penetration of two overlapping convex polytopes, compiled (after :mod:`rmp.kernels.gjk`).

When two polytopes ``A`` and ``B`` overlap, the origin is inside their Minkowski difference ``D = B - A``
and GJK ends with a tetrahedron of points of ``D`` around it (:data:`rmp.kernels.gjk.INSIDE`). The
penetration depth is the distance from the origin to the boundary of ``D``,

    depth = min_{faces f of D} d_f,     d_f = n_f . x   (x on f, ``n_f`` its outward unit normal),

and the Expanding Polytope Algorithm (van den Bergen, 2001) finds it with the support function of ``D``
only: start from GJK's tetrahedron; take the face ``f`` nearest to the origin and the support point ``w``
of ``D`` along ``n_f``; if ``n_f . w - d_f <= tol`` the face is on the boundary of ``D`` (to ``tol``) and
``depth = d_f``; otherwise ``w`` joins the polytope: every face that sees ``w`` is removed, and the edges
of their *horizon* (an edge of a removed face whose other face stays) are joined to ``w`` by new faces of the
same orientation. Every point remembers its pair ``(a_i, b_i)``, so the point ``p = d_f n_f`` of the nearest
face, with barycentric weights ``lambda_i``, gives the witnesses ``w_a = sum lambda_i a_i``,
``w_b = sum lambda_i b_i`` (``w_b - w_a = p``). Translating ``B`` by ``-p`` separates the pair: the unit
normal from ``A`` to ``B`` (the direction in which ``B`` moving away raises the signed distance
``-depth``) is ``-n_f``.

Degenerate cases (a flat start, a face of zero area, a face whose plane passes the wrong side of the
origin, the point or face capacity reached, no convergence) return :data:`FAILED`: the caller measures the
pair otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.gjk import _place, support
from rmp.kernels.jit import njit

#: :func:`epa_penetration`'s outcomes
CONVERGED, FAILED = 0, 1
#: capacities of the expanding polytope
MAX_POINTS, MAX_FACES = 64, 256


@njit
def _face(P, faces, normals, dist, f, i, j, k) -> bool:
    """Face ``f`` := ``(i, j, k)``, unit normal along ``(P_j - P_i) x (P_k - P_i)``; ``False`` if flat."""
    e0, e1, e2 = P[j, 0] - P[i, 0], P[j, 1] - P[i, 1], P[j, 2] - P[i, 2]
    g0, g1, g2 = P[k, 0] - P[i, 0], P[k, 1] - P[i, 1], P[k, 2] - P[i, 2]
    n0, n1, n2 = e1 * g2 - e2 * g1, e2 * g0 - e0 * g2, e0 * g1 - e1 * g0
    norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    if not norm > 1e-14 * (e0 * e0 + e1 * e1 + e2 * e2 + g0 * g0 + g1 * g1 + g2 * g2):
        return False
    n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
    faces[f, 0], faces[f, 1], faces[f, 2] = i, j, k
    normals[f, 0], normals[f, 1], normals[f, 2] = n0, n1, n2
    dist[f] = n0 * P[i, 0] + n1 * P[i, 1] + n2 * P[i, 2]
    return True


@njit
def epa_penetration(vertices, neighbours, offsets, hulls, table, ga, Ta, gb, Tb, work, index, tol, out):
    """Penetration depth [m] of the overlapping polytopes ``ga`` (placed by ``Ta``) and ``gb`` (``Tb``).

    Args:
        vertices: every polytope's vertices (V, 3) (as :func:`~rmp.kernels.gjk.gjk_distance`).
        neighbours: vertex adjacency (E,).
        offsets: (V + 1,) where each vertex's neighbours start.
        hulls: (G, 3) first vertex, vertex count and climbing flag of each polytope.
        table: (G, 6 CUBE^2) the cube map's start vertices.
        ga: the polytope ``A``.
        Ta: its world placement (4, 4).
        gb: the polytope ``B``.
        Tb: its world placement.
        work: GJK's scratch as it returned :data:`~rmp.kernels.gjk.INSIDE`: rows 0-3 hold the tetrahedron
            (columns 0:3 the points of ``D``, 3:6 their ``a``, 6:9 their ``b``).
        index: GJK's (2, 4) vertex indices of the tetrahedron (the support searches start there).
        tol: gap [m] between a face and the support point along its normal at which the depth is final.
        out: (3, 3) output: rows ``w_a``, ``w_b`` (world) [m] and the unit normal from ``A`` to ``B``.

    Returns:
        ``(status, signed distance = -depth [m], iterations)``; ``out`` is written when :data:`CONVERGED`.

    """
    P, PA, PB = np.empty((MAX_POINTS, 3)), np.empty((MAX_POINTS, 3)), np.empty((MAX_POINTS, 3))
    faces = np.empty((MAX_FACES, 3), dtype=np.int64)
    normals, dist = np.empty((MAX_FACES, 3)), np.empty(MAX_FACES)
    alive = np.empty(MAX_FACES, dtype=np.bool_)  # set as each face is made; read below n_faces only
    edges = np.empty((3 * MAX_FACES, 2), dtype=np.int64)
    for i in range(4):
        for r in range(3):
            P[i, r], PA[i, r], PB[i, r] = work[i, r], work[i, 3 + r], work[i, 6 + r]
    ka, kb = index[0, 0], index[1, 0]
    a0, a1, a2 = P[1, 0] - P[0, 0], P[1, 1] - P[0, 1], P[1, 2] - P[0, 2]
    b0, b1, b2 = P[2, 0] - P[0, 0], P[2, 1] - P[0, 1], P[2, 2] - P[0, 2]
    c0, c1, c2 = P[3, 0] - P[0, 0], P[3, 1] - P[0, 1], P[3, 2] - P[0, 2]
    volume = a0 * (b1 * c2 - b2 * c1) + a1 * (b2 * c0 - b0 * c2) + a2 * (b0 * c1 - b1 * c0)
    size = math.sqrt(
        (a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2) * (c0 * c0 + c1 * c1 + c2 * c2)
    )
    if not abs(volume) > 1e-12 * size:  # a flat start encloses nothing
        return FAILED, np.nan, 0
    for f in range(4):  # the tetrahedron's faces, each turned away from the vertex it leaves out
        i, j, k = (f + 1) % 4, (f + 2) % 4, (f + 3) % 4
        if not _face(P, faces, normals, dist, f, i, j, k):
            return FAILED, np.nan, 0
        if (
            normals[f, 0] * (P[f, 0] - P[i, 0])
            + normals[f, 1] * (P[f, 1] - P[i, 1])
            + normals[f, 2] * (P[f, 2] - P[i, 2])
            > 0.0
        ):
            _face(P, faces, normals, dist, f, i, k, j)
        if dist[f] < -tol:
            return FAILED, np.nan, 0
        alive[f] = True
    n_points, n_faces = 4, 4
    for iteration in range(MAX_POINTS):
        best, near = -1, np.inf
        for f in range(n_faces):
            if alive[f] and dist[f] < near:
                best, near = f, dist[f]
        if best < 0:
            return FAILED, np.nan, iteration
        u0, u1, u2 = normals[best, 0], normals[best, 1], normals[best, 2]
        kb = support(vertices, neighbours, offsets, hulls, table, gb, Tb, u0, u1, u2, kb)
        ka = support(vertices, neighbours, offsets, hulls, table, ga, Ta, -u0, -u1, -u2, ka)
        p = n_points
        _place(Ta, vertices, ka, PA, p)
        _place(Tb, vertices, kb, PB, p)
        for r in range(3):
            P[p, r] = PB[p, r] - PA[p, r]
        if u0 * P[p, 0] + u1 * P[p, 1] + u2 * P[p, 2] - near <= tol:
            _witnesses(P, PA, PB, faces[best], u0, u1, u2, near, out)
            return CONVERGED, -near, iteration
        if n_points + 1 >= MAX_POINTS:
            return FAILED, np.nan, iteration
        count = 0  # the faces that see the new point go; their edges, for the horizon
        for f in range(n_faces):
            if not alive[f]:
                continue
            i = faces[f, 0]
            if (
                normals[f, 0] * (P[p, 0] - P[i, 0])
                + normals[f, 1] * (P[p, 1] - P[i, 1])
                + normals[f, 2] * (P[p, 2] - P[i, 2])
                > 0.0
            ):
                alive[f] = False
                for e in range(3):
                    edges[count, 0], edges[count, 1] = faces[f, e], faces[f, (e + 1) % 3]
                    count += 1
        n_points += 1
        for e in range(count):  # a horizon edge: its reverse belongs to no removed face
            a, b = edges[e, 0], edges[e, 1]
            shared = False
            for g in range(count):
                if edges[g, 0] == b and edges[g, 1] == a:
                    shared = True
                    break
            if shared:
                continue
            if n_faces == MAX_FACES or not _face(P, faces, normals, dist, n_faces, a, b, p):
                return FAILED, np.nan, iteration
            if dist[n_faces] < -tol:
                return FAILED, np.nan, iteration
            alive[n_faces] = True
            n_faces += 1
    return FAILED, np.nan, MAX_POINTS


@njit
def _witnesses(P, PA, PB, face, u0, u1, u2, d, out):
    """``out`` rows ``w_a, w_b`` from the weights of ``p = d n`` on ``face``, and the normal ``-n``."""
    i, j, k = face[0], face[1], face[2]
    p0, p1, p2 = d * u0, d * u1, d * u2
    v0 = (P[j, 0] - P[i, 0], P[j, 1] - P[i, 1], P[j, 2] - P[i, 2])
    v1 = (P[k, 0] - P[i, 0], P[k, 1] - P[i, 1], P[k, 2] - P[i, 2])
    v2 = (p0 - P[i, 0], p1 - P[i, 1], p2 - P[i, 2])
    d00 = v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2]
    d01 = v0[0] * v1[0] + v0[1] * v1[1] + v0[2] * v1[2]
    d11 = v1[0] * v1[0] + v1[1] * v1[1] + v1[2] * v1[2]
    d20 = v2[0] * v0[0] + v2[1] * v0[1] + v2[2] * v0[2]
    d21 = v2[0] * v1[0] + v2[1] * v1[1] + v2[2] * v1[2]
    denom = d00 * d11 - d01 * d01
    lj = (d11 * d20 - d01 * d21) / denom
    lk = (d00 * d21 - d01 * d20) / denom
    li = 1.0 - lj - lk
    for r in range(3):
        out[0, r] = li * PA[i, r] + lj * PA[j, r] + lk * PA[k, r]
        out[1, r] = li * PB[i, r] + lj * PB[j, r] + lk * PB[k, r]
    out[2, 0], out[2, 1], out[2, 2] = -u0, -u1, -u2
