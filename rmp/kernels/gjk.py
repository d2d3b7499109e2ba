r"""GJK distance between two convex polytopes given by their vertices, compiled.

For convex sets ``A`` and ``B`` the distance is the norm of the point of the Minkowski difference
``D = B - A = {b - a}`` closest to the origin, ``d(A, B) = min_{x in D} |x|``, and the closest point
``v = w_b - w_a`` gives the witness points ``w_a in A``, ``w_b in B`` and the unit normal ``n = v / |v|``
from ``A`` to ``B``. GJK (Gilbert, Johnson and Keerthi, 1988) walks a simplex ``W`` of at most four
points of ``D`` towards the origin, with only the support function of ``D``,

    s_D(u) = argmax_{x in D} u . x = s_B(u) - s_A(-u),

each vertex of ``W`` remembered as its pair ``(a_i, b_i)``. Each iteration takes ``v``, the point of
``conv W`` closest to the origin (barycentric weights ``lambda_i``, ``v = sum_i lambda_i (b_i - a_i)``),
the support point ``w = s_D(-v)`` (``a`` highest along ``v``, ``b`` lowest), and stops when the duality gap

    |v| - (v . w) / |v| <= tol

(``|v|`` bounds the distance from above, ``v . w / |v|`` from below, since ``x . v >= w . v`` for every
``x in D``), or when ``w`` is already a vertex of ``W`` (no progress: on polytopes GJK ends there exactly),
or, when only near pairs matter, as soon as the lower bound exceeds a given distance. Otherwise ``w``
joins ``W`` and ``W`` shrinks to the smallest face of ``conv W`` holding the new closest point: the signed
volume sub-algorithm (Montanari, Petrinic and Barbieri, 2017): the origin's barycentric coordinates in a
tetrahedron are ratios of signed volumes ``V(s_i -> 0) / V``; in a triangle (the origin projected on its
plane, then on the coordinate plane of the largest normal component) ratios of signed areas; on a segment
the clamped line parameter. When every coordinate has the sign of the whole, the closest point is inside;
otherwise it is on the closest of the faces (edges) the origin is beyond.
Witnesses: ``w_a = sum_i lambda_i a_i``, ``w_b = sum_i lambda_i b_i``.

Support functions of a vertex set ``{p_k}`` rigidly placed by ``(R, t)``: ``s(u) = R p_* + t`` with
``p_* = argmax_k (R^T u) . p_k``, by a scan of every vertex or, when the vertex adjacency of the hull is
known, by hill climbing on it (a vertex of a convex polytope no neighbour of which is higher in a direction
is the highest there), started from the higher of the previous support vertex of the same query and the
vertex a cube map of directions (:func:`cube_cell`, filled when the polytopes are packed) holds for the
direction: a step or two from the answer.

When the polytopes touch or overlap the distance is not computed here: with the origin inside a tetrahedron
of ``W`` :func:`gjk_distance` returns :data:`INSIDE` and leaves the tetrahedron in its scratch arrays, the
start of EPA (:func:`rmp.kernels.epa.epa_penetration`); with ``|v| <= contact`` [m] (touching, or an
overlap GJK could not enclose) :data:`CONTACT`, and the caller computes the signed distance otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import inline, njit

#: :func:`gjk_distance`'s outcomes
SEPARATED, CONTACT, NOT_CONVERGED, FAR, INSIDE = 0, 1, 2, 3, 4
#: iterations before :data:`NOT_CONVERGED` (a few to a dozen are usual)
MAX_ITERATIONS = 128


CUBE = 6
"""Cells per side of each face of the direction cube map (:func:`cube_directions`)."""


def cube_directions() -> np.ndarray:
    """The centre directions (6 CUBE^2, 3) of the cells of the cube map :func:`cube_cell` reads (not unit)."""
    out = np.zeros((6 * CUBE * CUBE, 3))
    mid = -1.0 + (np.arange(CUBE) + 0.5) * 2.0 / CUBE
    for face in range(6):
        axis = face // 2
        for i in range(CUBE):
            for j in range(CUBE):
                row = out[(face * CUBE + i) * CUBE + j]
                row[axis] = -1.0 if face % 2 else 1.0
                row[(axis + 1) % 3], row[(axis + 2) % 3] = mid[i], mid[j]
    return out


@inline
def cube_cell(x, y, z):
    """The cube map cell of the direction ``(x, y, z)``.

    Its largest component picks the face (axis and sign), the other two divided by it (in ``[-1, 1]``) the
    cell on the face.
    """
    ax, ay, az = abs(x), abs(y), abs(z)
    if ax >= ay and ax >= az:
        face, m, u, w = (0 if x >= 0.0 else 1), ax, y, z
    elif ay >= az:
        face, m, u, w = (2 if y >= 0.0 else 3), ay, z, x
    else:
        face, m, u, w = (4 if z >= 0.0 else 5), az, x, y
    if m == 0.0:
        return 0
    i = min(int((u / m + 1.0) * (0.5 * CUBE)), CUBE - 1)
    j = min(int((w / m + 1.0) * (0.5 * CUBE)), CUBE - 1)
    return (face * CUBE + i) * CUBE + j


@inline
def support(vertices, neighbours, offsets, hulls, table, g, T, ux, uy, uz, previous):
    """Index (into ``vertices``) of polytope ``g``'s vertex highest along ``u``, the polytope placed by ``T``.

    ``u`` is in the world frame and the vertices in the frame placed by ``T`` (4, 4); it is turned into that
    frame (``R^T u``). Polytope ``g`` has the vertices ``hulls[g, 0] : hulls[g, 0] + hulls[g, 1]``; if
    ``hulls[g, 2]``, hill climbing on the adjacency (``neighbours[offsets[k]:offsets[k+1]]`` are the
    vertices next to vertex ``k``) from the higher of vertex ``previous`` and the cube map's vertex
    ``table[g, cube_cell(R^T u)]`` (the highest vertex along the cell's centre direction); else a scan.
    """
    lx = T[0, 0] * ux + T[1, 0] * uy + T[2, 0] * uz
    ly = T[0, 1] * ux + T[1, 1] * uy + T[2, 1] * uz
    lz = T[0, 2] * ux + T[1, 2] * uy + T[2, 2] * uz
    start = hulls[g, 0]
    if not hulls[g, 2]:
        best, top = start, -np.inf
        for k in range(start, start + hulls[g, 1]):
            h = lx * vertices[k, 0] + ly * vertices[k, 1] + lz * vertices[k, 2]
            if h > top:
                best, top = k, h
        return best
    best = table[g, cube_cell(lx, ly, lz)]
    top = lx * vertices[best, 0] + ly * vertices[best, 1] + lz * vertices[best, 2]
    h = lx * vertices[previous, 0] + ly * vertices[previous, 1] + lz * vertices[previous, 2]
    if h > top:
        best, top = previous, h
    while True:
        here = best
        for e in range(offsets[here], offsets[here + 1]):
            k = neighbours[e]
            h = lx * vertices[k, 0] + ly * vertices[k, 1] + lz * vertices[k, 2]
            if h > top:
                best, top = k, h
        if best == here:
            return best


@inline
def _place(T, vertices, k, out, row):
    """``out[row] = R p_k + t``."""
    for i in range(3):
        out[row, i] = T[i, 0] * vertices[k, 0] + T[i, 1] * vertices[k, 1] + T[i, 2] * vertices[k, 2] + T[i, 3]


@inline
def _segment(W, i, j):
    """Closest point of the segment ``[W_i, W_j]`` to the origin: ``(|v|^2, lambda_i, lambda_j)``."""
    t0, t1, t2 = W[j, 0] - W[i, 0], W[j, 1] - W[i, 1], W[j, 2] - W[i, 2]
    tt = t0 * t0 + t1 * t1 + t2 * t2
    u = -(W[i, 0] * t0 + W[i, 1] * t1 + W[i, 2] * t2) / tt if tt > 0.0 else 0.0
    if u <= 0.0:
        return W[i, 0] ** 2 + W[i, 1] ** 2 + W[i, 2] ** 2, 1.0, 0.0
    if u >= 1.0:
        return W[j, 0] ** 2 + W[j, 1] ** 2 + W[j, 2] ** 2, 0.0, 1.0
    p0, p1, p2 = W[i, 0] + u * t0, W[i, 1] + u * t1, W[i, 2] + u * t2
    return p0 * p0 + p1 * p1 + p2 * p2, 1.0 - u, u


@njit
def _triangle(W, i, j, k):
    """Closest point of the triangle ``W_i W_j W_k`` to the origin: ``(|v|^2, l_i, l_j, l_k)``."""
    e0, e1, e2 = W[j, 0] - W[i, 0], W[j, 1] - W[i, 1], W[j, 2] - W[i, 2]
    f0, f1, f2 = W[k, 0] - W[i, 0], W[k, 1] - W[i, 1], W[k, 2] - W[i, 2]
    n0, n1, n2 = e1 * f2 - e2 * f1, e2 * f0 - e0 * f2, e0 * f1 - e1 * f0
    nn = n0 * n0 + n1 * n1 + n2 * n2
    scale = (e0 * e0 + e1 * e1 + e2 * e2) * (f0 * f0 + f1 * f1 + f2 * f2)
    if nn > 1e-20 * scale:  # not degenerate: the origin projected on the plane, then on a coordinate plane
        s = (W[i, 0] * n0 + W[i, 1] * n1 + W[i, 2] * n2) / nn
        # drop the coordinate of the largest normal component; (x, y) in cyclic order, so the area is n_J
        if abs(n0) >= abs(n1) and abs(n0) >= abs(n2):
            x, y, mu, px, py = 1, 2, n0, s * n1, s * n2
        elif abs(n1) >= abs(n2):
            x, y, mu, px, py = 2, 0, n1, s * n2, s * n0
        else:
            x, y, mu, px, py = 0, 1, n2, s * n0, s * n1
        ax, ay, bx, by, cx, cy = W[i, x], W[i, y], W[j, x], W[j, y], W[k, x], W[k, y]
        c1 = (bx - px) * (cy - py) - (by - py) * (cx - px)
        c2 = (px - ax) * (cy - ay) - (py - ay) * (cx - ax)
        c3 = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
        if c1 * mu > 0.0 and c2 * mu > 0.0 and c3 * mu > 0.0:
            total = c1 + c2 + c3
            return s * s * nn, c1 / total, c2 / total, c3 / total
        # outside: the closest point is on an edge the origin is beyond (unless the signs are round-off)
        flat = abs(mu) <= 1e-10 * (abs(c1) + abs(c2) + abs(c3))
        edge_i, edge_j, edge_k = flat or c1 * mu <= 0.0, flat or c2 * mu <= 0.0, flat or c3 * mu <= 0.0
    else:
        edge_i = edge_j = edge_k = True
    best, li, lj, lk = np.inf, 0.0, 0.0, 0.0
    if edge_k:
        best, li, lj = _segment(W, i, j)
    if edge_i:
        d2, lj2, lk2 = _segment(W, j, k)
        if d2 < best:
            best, li, lj, lk = d2, 0.0, lj2, lk2
    if edge_j:
        d2, li2, lk2 = _segment(W, i, k)
        if d2 < best:
            best, li, lj, lk = d2, li2, 0.0, lk2
    return best, li, lj, lk


@inline
def _volume(W, i, j, k, o0, o1, o2):
    """Signed volume ``(W_j - o) . ((W_k - o) x (W_i - o))`` (6 x the tetrahedron ``o, W_i, W_j, W_k``)."""
    a0, a1, a2 = W[i, 0] - o0, W[i, 1] - o1, W[i, 2] - o2
    b0, b1, b2 = W[j, 0] - o0, W[j, 1] - o1, W[j, 2] - o2
    c0, c1, c2 = W[k, 0] - o0, W[k, 1] - o1, W[k, 2] - o2
    return a0 * (b1 * c2 - b2 * c1) + a1 * (b2 * c0 - b0 * c2) + a2 * (b0 * c1 - b1 * c0)


@njit
def _tetrahedron(W, lam):
    """Closest point of the tetrahedron ``W_0..W_3`` to the origin: its ``|v|^2`` and ``lam`` (4,) written.

    Returns ``-1`` when the origin is inside.
    """
    total = _volume(W, 1, 2, 3, W[0, 0], W[0, 1], W[0, 2])
    c = (
        _volume(W, 1, 2, 3, 0.0, 0.0, 0.0),
        -_volume(W, 0, 2, 3, 0.0, 0.0, 0.0),
        _volume(W, 0, 1, 3, 0.0, 0.0, 0.0),
        -_volume(W, 0, 1, 2, 0.0, 0.0, 0.0),
    )
    if c[0] * total > 0.0 and c[1] * total > 0.0 and c[2] * total > 0.0 and c[3] * total > 0.0:
        return -1.0
    # outside: the closest point is on a face the origin is beyond (every face if the signs are round-off)
    flat = abs(total) <= 1e-10 * (abs(c[0]) + abs(c[1]) + abs(c[2]) + abs(c[3]))
    best = np.inf
    for skip in range(4):
        if not flat and c[skip] * total > 0.0:
            continue
        i, j, k = (skip + 1) % 4, (skip + 2) % 4, (skip + 3) % 4
        d2, li, lj, lk = _triangle(W, i, j, k)
        if d2 < best:
            best = d2
            lam[skip], lam[i], lam[j], lam[k] = 0.0, li, lj, lk
    return best


@njit
def gjk_distance(
    vertices, neighbours, offsets, hulls, table, ga, Ta, gb, Tb, d0, contact, far, tol, out, work, index
):
    """Distance of the polytopes ``A = ga`` (placed by ``Ta``) and ``B = gb`` (``Tb``) (module docstring).

    Args:
        vertices: every polytope's vertices (V, 3), each in the frame its placement maps to the world [m].
        neighbours: vertex adjacency, as indices into ``vertices`` (E,).
        offsets: (V + 1,): ``neighbours[offsets[k]:offsets[k+1]]`` are the neighbours of vertex ``k``.
        hulls: (G, 3) per polytope its first vertex, number of vertices, and 1 if its support climbs the
            adjacency (0: scans every vertex).
        table: (G, 6 CUBE^2) per polytope and cube map cell, the vertex highest along the cell's centre.
        ga: the polytope ``A`` (a row of ``hulls``).
        Ta: its world placement (4, 4) (of the frame of its vertices).
        gb: the polytope ``B``.
        Tb: its world placement.
        d0: (3,) a first guess of the direction from ``A`` to ``B`` (any non-zero vector).
        contact: distance [m] at or below which the pair counts as touching.
        far: distance [m] beyond which the exact distance is not needed (``inf``: always computed).
        tol: duality gap [m] at which the distance is converged.
        out: (3, 3) output: rows ``w_a``, ``w_b`` (world) [m] and the unit normal ``n`` from ``A`` to ``B``.
        work: scratch (4, 10) floats (the simplex).
        index: scratch (2, 4) integers (its vertices' indices).

    Returns:
        ``(status, distance [m], iterations)``: :data:`SEPARATED` with the distance and ``out`` written;
        :data:`FAR` with a lower bound of the distance above ``far`` (``out`` not written); else
        :data:`INSIDE` (overlapping: ``work[:4]`` and ``index`` hold the tetrahedron around the origin,
        columns 0:3 its points, 3:6 and 6:9 their points of ``A`` and ``B``), :data:`CONTACT` (touching)
        or :data:`NOT_CONVERGED`, distance ``nan``.

    """
    W, Wa, Wb, lam = work[:, 0:3], work[:, 3:6], work[:, 6:9], work[:, 9]
    ia, ib = index[0], index[1]
    v0, v1, v2 = d0[0], d0[1], d0[2]
    if v0 == 0.0 and v1 == 0.0 and v2 == 0.0:
        v0 = 1.0
    n, ka, kb = 0, hulls[ga, 0], hulls[gb, 0]
    vv = v0 * v0 + v1 * v1 + v2 * v2
    for iteration in range(MAX_ITERATIONS):  # noqa: B007 (returned)
        ka = support(vertices, neighbours, offsets, hulls, table, ga, Ta, v0, v1, v2, ka)
        kb = support(vertices, neighbours, offsets, hulls, table, gb, Tb, -v0, -v1, -v2, kb)
        repeated = False
        for m in range(n):
            if ia[m] == ka and ib[m] == kb:
                repeated = True
        _place(Ta, vertices, ka, Wa, n)
        _place(Tb, vertices, kb, Wb, n)
        w0, w1, w2 = Wb[n, 0] - Wa[n, 0], Wb[n, 1] - Wa[n, 1], Wb[n, 2] - Wa[n, 2]
        vw = v0 * w0 + v1 * w1 + v2 * w2
        if vw > far * math.sqrt(vv):  # the lower bound v . w / |v| is beyond far
            return FAR, vw / math.sqrt(vv), iteration
        if n > 0 and (repeated or vv - vw <= tol * math.sqrt(vv)):
            break
        W[n, 0], W[n, 1], W[n, 2] = w0, w1, w2
        ia[n], ib[n] = ka, kb
        n += 1
        if n == 1:
            lam[0] = 1.0
            vv = w0 * w0 + w1 * w1 + w2 * w2
        elif n == 2:
            vv, lam[0], lam[1] = _segment(W, 0, 1)
        elif n == 3:
            vv, lam[0], lam[1], lam[2] = _triangle(W, 0, 1, 2)
        else:
            vv = _tetrahedron(W, lam)
            if vv < 0.0:
                return INSIDE, np.nan, iteration
        m = 0  # keep the vertices of positive weight
        for i in range(n):
            if lam[i] > 0.0:
                lam[m] = lam[i]
                for r in range(3):
                    W[m, r], Wa[m, r], Wb[m, r] = W[i, r], Wa[i, r], Wb[i, r]
                ia[m], ib[m] = ia[i], ib[i]
                m += 1
        n = m
        v0 = v1 = v2 = 0.0
        for i in range(n):
            v0 += lam[i] * W[i, 0]
            v1 += lam[i] * W[i, 1]
            v2 += lam[i] * W[i, 2]
        vv = v0 * v0 + v1 * v1 + v2 * v2
        if vv <= contact * contact:
            return CONTACT, np.nan, iteration
    else:
        return NOT_CONVERGED, np.nan, MAX_ITERATIONS
    d = math.sqrt(vv)
    for r in range(3):
        a = b = 0.0
        for i in range(n):
            a += lam[i] * Wa[i, r]
            b += lam[i] * Wb[i, r]
        out[0, r], out[1, r] = a, b
    out[2, 0], out[2, 1], out[2, 2] = v0 / d, v1 / d, v2 / d
    return SEPARATED, d, iteration
