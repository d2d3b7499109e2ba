r"""Compiled kernels of a point cloud's voxel index: build it from the points, query nearest points.

The index is a dense grid of cubic cells of side ``h`` over the points' bounding box plus a margin:

- the points sorted by cell (a counting sort): the points of cell ``c`` are ``sorted[start[c]:start[c+1]]``;
- for every cell, a *candidate*: the index of a point near the cell's centre (the exact nearest for an
  occupied cell, propagated into empty cells from their 26 neighbours by raster sweeps, forward then
  backward).

Query at ``p`` (in cell ``c``, clamped to the grid): the exact nearest of the points in the 27 cells around
``c`` (its own cell first, then only the neighbours closer than the best point so far), which is the true
nearest point whenever it is closer than ``h``; if that is not certain, the 27 cells' candidates are
compared too, and if the best so far is closer than ``exact`` [m], the points in the 27 cells around it
(the true nearest point of a surface lies next to it). The answer is exact near the cloud (where it
matters) and farther away the distance to a point of the cloud (never below the true one), typically within
a cell size of it (tested); beyond the grid (more than the margin from every point) the nearest grid cell
stands in.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import inline, njit


@njit
def bounds(points):
    """``(bad, low (3,), high (3,))``: the number of non-finite rows and the bounding box of the others."""
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    bad = 0
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            bad += 1
            continue
        low[0], low[1], low[2] = min(low[0], x), min(low[1], y), min(low[2], z)
        high[0], high[1], high[2] = max(high[0], x), max(high[1], y), max(high[2], z)
    return bad, low, high


@njit
def build_index(points, origin, h, shape):
    """Return ``(sorted points (N, 3), start (C + 1,), candidate (C,))`` for cells ``C = nx ny nz``."""
    nx, ny, nz = shape[0], shape[1], shape[2]
    C, N = nx * ny * nz, points.shape[0]
    cell = np.empty(N, dtype=np.int64)
    start = np.zeros(C + 1, dtype=np.int64)
    for i in range(N):
        a = min(max(int((points[i, 0] - origin[0]) / h), 0), nx - 1)
        b = min(max(int((points[i, 1] - origin[1]) / h), 0), ny - 1)
        c = min(max(int((points[i, 2] - origin[2]) / h), 0), nz - 1)
        cell[i] = (a * ny + b) * nz + c
        start[cell[i] + 1] += 1
    for c in range(C):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    ordered = np.empty((N, 3))
    for i in range(N):
        k = fill[cell[i]]
        ordered[k, 0], ordered[k, 1], ordered[k, 2] = points[i, 0], points[i, 1], points[i, 2]
        fill[cell[i]] = k + 1
    candidate = np.full(C, -1, dtype=np.int64)
    best = np.full(C, np.inf)
    for a in range(nx):
        x = origin[0] + h * (a + 0.5)
        for b in range(ny):
            y = origin[1] + h * (b + 0.5)
            for c in range(nz):
                z = origin[2] + h * (c + 0.5)
                flat = (a * ny + b) * nz + c
                for k in range(start[flat], start[flat + 1]):
                    d = (ordered[k, 0] - x) ** 2 + (ordered[k, 1] - y) ** 2 + (ordered[k, 2] - z) ** 2
                    if d < best[flat]:
                        best[flat], candidate[flat] = d, k
    if N > 0:
        for direction in (1, -1):
            _sweep(ordered, origin, h, nx, ny, nz, candidate, best, direction)
    return ordered, start, candidate


@njit
def _sweep(ordered, origin, h, nx, ny, nz, candidate, best, direction):
    for ra in range(nx):
        a = ra if direction > 0 else nx - 1 - ra
        x = origin[0] + h * (a + 0.5)
        for rb in range(ny):
            b = rb if direction > 0 else ny - 1 - rb
            y = origin[1] + h * (b + 0.5)
            for rc in range(nz):
                c = rc if direction > 0 else nz - 1 - rc
                z = origin[2] + h * (c + 0.5)
                flat = (a * ny + b) * nz + c
                for da in range(-1, 2):
                    aa = a + da
                    if aa < 0 or aa >= nx:
                        continue
                    for db in range(-1, 2):
                        bb = b + db
                        if bb < 0 or bb >= ny:
                            continue
                        for dc in range(-1, 2):
                            cc = c + dc
                            if cc < 0 or cc >= nz:
                                continue
                            k = candidate[(aa * ny + bb) * nz + cc]
                            if k < 0 or k == candidate[flat]:
                                continue
                            d = (ordered[k, 0] - x) ** 2 + (ordered[k, 1] - y) ** 2 + (ordered[k, 2] - z) ** 2
                            if d < best[flat]:
                                best[flat], candidate[flat] = d, k


@inline
def _gap(x, low, h):
    """Squared distance from ``x`` to the interval ``[low, low + h]``."""
    if x < low:
        return (low - x) ** 2
    if x > low + h:
        return (x - low - h) ** 2
    return 0.0


@njit
def query(centers, ordered, start, candidate, origin, h, shape, radius, exact, phi, normals, curvature):
    """Clearances ``phi = |p - x| - radius`` (S,), unit normals (S, 3) and ``k = 1 / |p - x|`` (S,).

    ``x`` is the (module docstring) nearest point of the cloud to each centre ``p``; without points,
    ``phi = inf``.
    """
    nx, ny, nz = shape[0], shape[1], shape[2]
    for s in range(centers.shape[0]):
        p0, p1, p2 = centers[s, 0], centers[s, 1], centers[s, 2]
        a = min(max(int(math.floor((p0 - origin[0]) / h)), 0), nx - 1)
        b = min(max(int(math.floor((p1 - origin[1]) / h)), 0), ny - 1)
        c = min(max(int(math.floor((p2 - origin[2]) / h)), 0), nz - 1)
        best, kbest = np.inf, -1
        own = (a * ny + b) * nz + c
        for k in range(start[own], start[own + 1]):
            d = (ordered[k, 0] - p0) ** 2 + (ordered[k, 1] - p1) ** 2 + (ordered[k, 2] - p2) ** 2
            if d < best:
                best, kbest = d, k
        for aa in range(max(a - 1, 0), min(a + 2, nx)):
            ga = _gap(p0, origin[0] + h * aa, h)
            for bb in range(max(b - 1, 0), min(b + 2, ny)):
                gb = ga + _gap(p1, origin[1] + h * bb, h)
                for cc in range(max(c - 1, 0), min(c + 2, nz)):
                    flat = (aa * ny + bb) * nz + cc
                    if flat == own or gb + _gap(p2, origin[2] + h * cc, h) >= best:
                        continue
                    for k in range(start[flat], start[flat + 1]):
                        d = (ordered[k, 0] - p0) ** 2 + (ordered[k, 1] - p1) ** 2 + (ordered[k, 2] - p2) ** 2
                        if d < best:
                            best, kbest = d, k
        if best > h * h:
            for aa in range(max(a - 1, 0), min(a + 2, nx)):
                for bb in range(max(b - 1, 0), min(b + 2, ny)):
                    for cc in range(max(c - 1, 0), min(c + 2, nz)):
                        k = candidate[(aa * ny + bb) * nz + cc]
                        if k < 0:
                            continue
                        d = (ordered[k, 0] - p0) ** 2 + (ordered[k, 1] - p1) ** 2 + (ordered[k, 2] - p2) ** 2
                        if d < best:
                            best, kbest = d, k
        if h * h < best < exact * exact:  # refine around the point found: the true nearest is close to it
            a = min(max(int(math.floor((ordered[kbest, 0] - origin[0]) / h)), 0), nx - 1)
            b = min(max(int(math.floor((ordered[kbest, 1] - origin[1]) / h)), 0), ny - 1)
            c = min(max(int(math.floor((ordered[kbest, 2] - origin[2]) / h)), 0), nz - 1)
            for aa in range(max(a - 1, 0), min(a + 2, nx)):
                ga = _gap(p0, origin[0] + h * aa, h)
                for bb in range(max(b - 1, 0), min(b + 2, ny)):
                    gb = ga + _gap(p1, origin[1] + h * bb, h)
                    for cc in range(max(c - 1, 0), min(c + 2, nz)):
                        flat = (aa * ny + bb) * nz + cc
                        if gb + _gap(p2, origin[2] + h * cc, h) >= best:
                            continue
                        for k in range(start[flat], start[flat + 1]):
                            d = (
                                (ordered[k, 0] - p0) ** 2
                                + (ordered[k, 1] - p1) ** 2
                                + (ordered[k, 2] - p2) ** 2
                            )
                            if d < best:
                                best, kbest = d, k
        if kbest < 0:
            phi[s], curvature[s] = np.inf, 0.0
            normals[s, 0], normals[s, 1], normals[s, 2] = 0.0, 0.0, 1.0
            continue
        dist = max(math.sqrt(best), 1e-12)
        phi[s] = dist - radius
        normals[s, 0] = (p0 - ordered[kbest, 0]) / dist
        normals[s, 1] = (p1 - ordered[kbest, 1]) / dist
        normals[s, 2] = (p2 - ordered[kbest, 2]) / dist
        curvature[s] = 1.0 / dist
