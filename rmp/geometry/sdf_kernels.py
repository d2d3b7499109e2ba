r"""Compiled kernels of a triangle mesh's signed distance grid.

Exact point-triangle distance, the grid's construction, and the lookup of distance and gradient.

Construction on a regular grid of nodes ``o + h (i, j, k)``:

1. narrow band: every node within one cell of a triangle's bounding box gets the exact distance to that
   triangle (the smallest wins) and remembers the triangle;
2. closest-triangle propagation: raster sweeps (forward, backward, twice) let each node try the closest
   triangles of its 26 neighbours, exactly; far nodes thus get the distance to (almost always) their true
   closest triangle;
3. sign, for a closed (watertight) mesh: along every grid column in ``z`` the crossings with the mesh are
   counted; a node with an odd number of crossings below it is inside (``phi < 0``).

Lookup at a point ``p`` (:func:`lookup`): near the surface, the exact distance to the closest of the triangles
that own the nearby nodes (walking to closer neighbouring triangles); farther, with ``g = (p - o) / h``
inside the grid, ``phi`` is the trilinear interpolation of the 8 surrounding nodes and ``n`` the normalized
gradient of that interpolant; beyond the grid the nearest grid point ``b`` stands in: with
``s = b - phi(b) n(b)`` the estimated closest surface point, ``phi(p) = |p - s|`` and
``n = (p - s) / |p - s|``.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import inline, njit


@inline
def closest_on_triangle(p, a, b, c):
    """Closest point ``(x, y, z)`` of triangle ``abc`` to ``p`` (Ericson, Real-Time Collision Detection)."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ac0, ac1, ac2 = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    ap0, ap1, ap2 = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2
    d2 = ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    if d1 <= 0.0 and d2 <= 0.0:
        return a[0], a[1], a[2]
    bp0, bp1, bp2 = p[0] - b[0], p[1] - b[1], p[2] - b[2]
    d3 = ab0 * bp0 + ab1 * bp1 + ab2 * bp2
    d4 = ac0 * bp0 + ac1 * bp1 + ac2 * bp2
    if d3 >= 0.0 and d4 <= d3:
        return b[0], b[1], b[2]
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        t = d1 / (d1 - d3)
        return a[0] + t * ab0, a[1] + t * ab1, a[2] + t * ab2
    cp0, cp1, cp2 = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    d5 = ab0 * cp0 + ab1 * cp1 + ab2 * cp2
    d6 = ac0 * cp0 + ac1 * cp1 + ac2 * cp2
    if d6 >= 0.0 and d5 <= d6:
        return c[0], c[1], c[2]
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        t = d2 / (d2 - d6)
        return a[0] + t * ac0, a[1] + t * ac1, a[2] + t * ac2
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return b[0] + t * (c[0] - b[0]), b[1] + t * (c[1] - b[1]), b[2] + t * (c[2] - b[2])
    denom = 1.0 / (va + vb + vc)
    v, w = vb * denom, vc * denom
    return a[0] + ab0 * v + ac0 * w, a[1] + ab1 * v + ac1 * w, a[2] + ab2 * v + ac2 * w


@inline
def _triangle_distance(p, tri, vertices, faces):
    x, y, z = closest_on_triangle(
        p, vertices[faces[tri, 0]], vertices[faces[tri, 1]], vertices[faces[tri, 2]]
    )
    return math.sqrt((p[0] - x) ** 2 + (p[1] - y) ** 2 + (p[2] - z) ** 2)


@njit
def brute_distances(points, vertices, faces):
    """Unsigned distances (P,) [m] of ``points`` (P, 3) to the mesh, by every triangle (a test oracle)."""
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        best = np.inf
        for t in range(faces.shape[0]):
            best = min(best, _triangle_distance(points[i], t, vertices, faces))
        out[i] = best
    return out


@njit
def build_grid(vertices, faces, origin, h, shape, closed):
    """Signed distances (nx, ny, nz) [m] at the grid nodes ``origin + h (i, j, k)`` (module docstring).

    Also returns the closest triangle of each node (nx, ny, nz).
    """
    nx, ny, nz = shape[0], shape[1], shape[2]
    dist = np.full((nx, ny, nz), np.inf)
    owner = np.full((nx, ny, nz), -1, dtype=np.int64)
    p = np.empty(3)
    for t in range(faces.shape[0]):
        lo = np.empty(3, dtype=np.int64)
        hi = np.empty(3, dtype=np.int64)
        for d in range(3):
            mn = min(vertices[faces[t, 0], d], vertices[faces[t, 1], d], vertices[faces[t, 2], d])
            mx = max(vertices[faces[t, 0], d], vertices[faces[t, 1], d], vertices[faces[t, 2], d])
            lo[d] = max(int(math.floor((mn - origin[d]) / h)) - 1, 0)
            hi[d] = min(int(math.ceil((mx - origin[d]) / h)) + 1, shape[d] - 1)
        for i in range(lo[0], hi[0] + 1):
            for j in range(lo[1], hi[1] + 1):
                for k in range(lo[2], hi[2] + 1):
                    p[0], p[1], p[2] = origin[0] + h * i, origin[1] + h * j, origin[2] + h * k
                    d = _triangle_distance(p, t, vertices, faces)
                    if d < dist[i, j, k]:
                        dist[i, j, k], owner[i, j, k] = d, t
    for _ in range(2):
        for direction in (1, -1):
            _sweep(dist, owner, vertices, faces, origin, h, direction)
    if closed:
        _sign_by_parity(dist, vertices, faces, origin, h)
    return dist, owner


@njit
def _sweep(dist, owner, vertices, faces, origin, h, direction):
    nx, ny, nz = dist.shape
    p = np.empty(3)
    for a in range(nx):
        i = a if direction > 0 else nx - 1 - a
        for b in range(ny):
            j = b if direction > 0 else ny - 1 - b
            for c in range(nz):
                k = c if direction > 0 else nz - 1 - c
                p[0], p[1], p[2] = origin[0] + h * i, origin[1] + h * j, origin[2] + h * k
                for di in range(-1, 2):
                    ii = i + di
                    if ii < 0 or ii >= nx:
                        continue
                    for dj in range(-1, 2):
                        jj = j + dj
                        if jj < 0 or jj >= ny:
                            continue
                        for dk in range(-1, 2):
                            kk = k + dk
                            if kk < 0 or kk >= nz:
                                continue
                            t = owner[ii, jj, kk]
                            if t < 0 or t == owner[i, j, k]:
                                continue
                            d = _triangle_distance(p, t, vertices, faces)
                            if d < dist[i, j, k]:
                                dist[i, j, k], owner[i, j, k] = d, t


@njit
def _sign_by_parity(dist, vertices, faces, origin, h):
    """Negate the nodes inside a closed mesh: odd number of crossings below them along ``z``."""
    nx, ny, nz = dist.shape
    count = np.zeros((nx, ny), dtype=np.int64)
    for phase in range(2):
        if phase == 1:
            starts = np.zeros(nx * ny + 1, dtype=np.int64)
            for i in range(nx):
                for j in range(ny):
                    starts[i * ny + j + 1] = starts[i * ny + j] + count[i, j]
            heights = np.empty(starts[-1])
            count[:, :] = 0
        for t in range(faces.shape[0]):
            a, b, c = vertices[faces[t, 0]], vertices[faces[t, 1]], vertices[faces[t, 2]]
            area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
            if abs(area) < 1e-18:
                continue  # vertical in z: no column crosses it
            i0 = max(int(math.ceil((min(a[0], b[0], c[0]) - origin[0]) / h)), 0)
            i1 = min(int(math.floor((max(a[0], b[0], c[0]) - origin[0]) / h)), nx - 1)
            j0 = max(int(math.ceil((min(a[1], b[1], c[1]) - origin[1]) / h)), 0)
            j1 = min(int(math.floor((max(a[1], b[1], c[1]) - origin[1]) / h)), ny - 1)
            for i in range(i0, i1 + 1):
                x = origin[0] + h * i
                for j in range(j0, j1 + 1):
                    y = origin[1] + h * j
                    w0 = ((b[0] - x) * (c[1] - y) - (c[0] - x) * (b[1] - y)) / area
                    w1 = ((c[0] - x) * (a[1] - y) - (a[0] - x) * (c[1] - y)) / area
                    w2 = 1.0 - w0 - w1
                    if w0 < 0.0 or w1 < 0.0 or w2 < 0.0:
                        continue
                    if phase == 1:
                        heights[starts[i * ny + j] + count[i, j]] = w0 * a[2] + w1 * b[2] + w2 * c[2]
                    count[i, j] += 1
    for i in range(nx):
        for j in range(ny):
            column = np.sort(heights[starts[i * ny + j] : starts[i * ny + j + 1]])
            m = 0
            for k in range(nz):
                z = origin[2] + h * k
                while m < column.shape[0] and column[m] < z:
                    m += 1
                if m % 2 == 1:
                    dist[i, j, k] = -dist[i, j, k]


@inline
def _feature(x, y, z, t, vertices, faces, dist, s, curvature, tangents):
    """Classify the closest point ``(x, y, z)`` of triangle ``t``: corner, edge (and its direction), face."""
    scale = 1e-9 * max(dist, 1e-3)
    for i in range(3):
        v = vertices[faces[t, i]]
        if (v[0] - x) ** 2 + (v[1] - y) ** 2 + (v[2] - z) ** 2 < scale * scale:
            curvature[s] = 1.0 / dist
            return
    for i in range(3):
        u, w = vertices[faces[t, i]], vertices[faces[t, (i + 1) % 3]]
        e0, e1, e2 = w[0] - u[0], w[1] - u[1], w[2] - u[2]
        length = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        q0, q1, q2 = x - u[0], y - u[1], z - u[2]
        c0, c1, c2 = q1 * e2 - q2 * e1, q2 * e0 - q0 * e2, q0 * e1 - q1 * e0
        if math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) < scale * length:
            curvature[s] = 1.0 / dist
            tangents[s, 0], tangents[s, 1], tangents[s, 2] = e0 / length, e1 / length, e2 / length
            return


@inline
def _trilinear(grid, g0, g1, g2):
    """``(phi, dphi/dg0, dphi/dg1, dphi/dg2)`` at grid coordinates inside the grid."""
    nx, ny, nz = grid.shape
    i = min(int(g0), nx - 2)
    j = min(int(g1), ny - 2)
    k = min(int(g2), nz - 2)
    u, v, w = g0 - i, g1 - j, g2 - k
    c000, c100 = grid[i, j, k], grid[i + 1, j, k]
    c010, c110 = grid[i, j + 1, k], grid[i + 1, j + 1, k]
    c001, c101 = grid[i, j, k + 1], grid[i + 1, j, k + 1]
    c011, c111 = grid[i, j + 1, k + 1], grid[i + 1, j + 1, k + 1]
    c00 = c000 + u * (c100 - c000)
    c10 = c010 + u * (c110 - c010)
    c01 = c001 + u * (c101 - c001)
    c11 = c011 + u * (c111 - c011)
    c0 = c00 + v * (c10 - c00)
    c1 = c01 + v * (c11 - c01)
    phi = c0 + w * (c1 - c0)
    du = (1 - v) * (1 - w) * (c100 - c000) + v * (1 - w) * (c110 - c010)
    du += (1 - v) * w * (c101 - c001) + v * w * (c111 - c011)
    dv = (1 - w) * (c10 - c00) + w * (c11 - c01)
    dw = c1 - c0
    return phi, du, dv, dw


@njit
def lookup(
    points, grid, owner, origin, h, band, vertices, faces, neighbors, phi, normals, curvature, tangents
):
    """Write ``phi`` (P,) [m], unit gradients ``normals`` (P, 3) and Hessian terms at ``points`` (P, 3).

    Within ``band`` [m] of the surface (inside the grid or beyond it) the distance is exact: the closest of
    the triangles that own the 8 surrounding (nearest, beyond the grid) nodes, improved by walking to
    edge-adjacent triangles (``neighbors`` (F, 3), -1 for none) while they are closer, with
    ``n = +-(p - c) / |p - c|`` (``c`` the closest point) and the Hessian
    ``H = k (I - n n^T - t t^T)``: ``k = 1 / |p - c|`` when ``c`` is on an edge (``t`` its unit direction) or
    a corner (``t = 0``), ``k = 0`` inside a face. Elsewhere the trilinear grid value and gradient, ``k = 0``.
    """
    top0, top1, top2 = grid.shape[0] - 1.0, grid.shape[1] - 1.0, grid.shape[2] - 1.0
    nx, ny, nz = grid.shape
    for s in range(points.shape[0]):
        p = points[s]
        g0 = (p[0] - origin[0]) / h
        g1 = (p[1] - origin[1]) / h
        g2 = (p[2] - origin[2]) / h
        c0, c1, c2 = min(max(g0, 0.0), top0), min(max(g1, 0.0), top1), min(max(g2, 0.0), top2)
        value, d0, d1, d2 = _trilinear(grid, c0, c1, c2)
        norm = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if norm > 0.0:
            d0, d1, d2 = d0 / norm, d1 / norm, d2 / norm
        else:
            d0, d1, d2 = 0.0, 0.0, 1.0
        curvature[s] = 0.0
        tangents[s, 0], tangents[s, 1], tangents[s, 2] = 0.0, 0.0, 0.0
        inside = c0 == g0 and c1 == g1 and c2 == g2
        estimate, e0, e1, e2 = abs(value), 0.0, 0.0, 0.0
        if not inside:  # beyond the grid: from the estimated closest surface point
            e0 = p[0] - (origin[0] + h * c0 - value * d0)
            e1 = p[1] - (origin[1] + h * c1 - value * d1)
            e2 = p[2] - (origin[2] + h * c2 - value * d2)
            estimate = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        if estimate < band:
            i, j, k = min(int(c0), nx - 2), min(int(c1), ny - 2), min(int(c2), nz - 2)
            best, b0, b1, b2, bt = np.inf, 0.0, 0.0, 0.0, -1
            for di in range(2):
                for dj in range(2):
                    for dk in range(2):
                        t = owner[i + di, j + dj, k + dk]
                        if t < 0 or t == bt:
                            continue
                        a, b, c = vertices[faces[t, 0]], vertices[faces[t, 1]], vertices[faces[t, 2]]
                        x, y, z = closest_on_triangle(p, a, b, c)
                        w0, w1, w2 = p[0] - x, p[1] - y, p[2] - z
                        dist = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
                        if dist < best:
                            best, b0, b1, b2, bt = dist, w0, w1, w2, t
            improved = bt >= 0
            while improved:
                improved = False
                for e in range(3):
                    t = neighbors[bt, e]
                    if t < 0:
                        continue
                    a, b, c = vertices[faces[t, 0]], vertices[faces[t, 1]], vertices[faces[t, 2]]
                    x, y, z = closest_on_triangle(p, a, b, c)
                    w0, w1, w2 = p[0] - x, p[1] - y, p[2] - z
                    dist = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
                    if dist < best - 1e-12:
                        best, b0, b1, b2, bt, improved = dist, w0, w1, w2, t, True
                        break
            if bt >= 0 and best > 1e-9:
                sign = -1.0 if (value < 0.0 and inside) else 1.0
                phi[s] = sign * best
                normals[s, 0], normals[s, 1], normals[s, 2] = (
                    sign * b0 / best,
                    sign * b1 / best,
                    sign * b2 / best,
                )
                _feature(p[0] - b0, p[1] - b1, p[2] - b2, bt, vertices, faces, best, s, curvature, tangents)
                continue
        if inside:
            phi[s] = value
            normals[s, 0], normals[s, 1], normals[s, 2] = d0, d1, d2
            continue
        dist = max(estimate, 1e-12)  # far beyond the grid: the estimated closest surface point
        phi[s] = dist
        normals[s, 0], normals[s, 1], normals[s, 2] = e0 / dist, e1 / dist, e2 / dist
