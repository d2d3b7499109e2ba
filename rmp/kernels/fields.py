r"""The compiled collision entry with meshes and point clouds among the obstacles (``FIELD_COLLISION``).

The same arithmetic as :class:`rmp.maps.SphereObstacleDistance` with fields, then
:func:`~rmp.leaves.collision.barrier_policy` and :func:`~rmp.kernels.pullback.accumulate`, so the same
bits as :class:`rmp.leaves.CollisionAvoidance`'s own path:

1. the sphere centres :func:`~rmp.kernels.points.attached_positions`;
2. each field's query at the centres from its packed arrays: a :class:`rmp.geometry.Mesh` through
   :func:`rmp.geometry.sdf_kernels.lookup` on its distance grid, a :class:`rmp.geometry.PointCloud` through
   :func:`rmp.geometry.cloud_kernels.query` on its voxel index;
3. the primitives' rows (:func:`~rmp.maps.sphere_distance.clearances` with the task rows), then the fields'
   rows (:func:`~rmp.maps.field_distance.field_rows`), in that order, with the pairs' obstacle indices
   among all obstacles;
4. the smallest clearance over every pair: the fields' first, a primitive's where it is strictly smaller.

The layout is written by :func:`rmp.fused_layout._field_collision` and read here field by field in the same
order (the floats' head by :func:`rmp.kernels.sphere_head.sphere_head`, as for ``COLLISION``). Each field's
data (:func:`rmp.fused_layout.field_data`) is placed once, after every entry, when the plan lays the
program out; an entry's header gives its kind and offsets.
"""

from __future__ import annotations

import numpy as np

from rmp.geometry import cloud_kernels, sdf_kernels
from rmp.kernels.jit import inline
from rmp.kernels.points import attached_positions
from rmp.kernels.pullback import accumulate
from rmp.kernels.sphere_head import sphere_head
from rmp.leaves.collision import barrier_policy
from rmp.maps.field_distance import field_rows
from rmp.maps.sphere_distance import clearances

#: the field kinds of a header
MESH, CLOUD = 0, 1


@inline
def _mesh_query(F, I, fo, io, centers, phi, normals, curvature, tangents):  # noqa: E741
    """Query a mesh.

    Floats ``(origin 3, h, band, grid, vertices)``, ints ``(grid shape 3, V, NF, owner, faces, neighbors)``.
    """
    nx, ny, nz, V, NF = I[io], I[io + 1], I[io + 2], I[io + 3], I[io + 4]
    C, i = nx * ny * nz, io + 5
    owner = I[i : i + C].reshape(nx, ny, nz)
    faces = I[i + C : i + C + 3 * NF].reshape(NF, 3)
    neighbors = I[i + C + 3 * NF : i + C + 6 * NF].reshape(NF, 3)
    r = fo + 5
    grid = F[r : r + C].reshape(nx, ny, nz)
    vertices = F[r + C : r + C + 3 * V].reshape(V, 3)
    sdf_kernels.lookup(
        centers, grid, owner, F[fo : fo + 3], F[fo + 3], F[fo + 4], vertices, faces, neighbors, phi, normals,
        curvature, tangents,
    )  # fmt: skip


@inline
def _cloud_query(F, I, fo, io, centers, phi, normals, curvature):  # noqa: E741
    """Query a cloud.

    Floats ``(origin 3, h, radius, exact, points)``, ints ``(index shape 3, N, start, candidate)``.
    """
    shape, N = I[io : io + 3], I[io + 3]
    C, i = shape[0] * shape[1] * shape[2], io + 4
    start, candidate = I[i : i + C + 1], I[i + C + 1 : i + 2 * C + 1]
    points = F[fo + 6 : fo + 6 + 3 * N].reshape(N, 3)
    cloud_kernels.query(
        centers, points, start, candidate, F[fo : fo + 3], F[fo + 3], shape, F[fo + 4], F[fo + 5], phi,
        normals, curvature,
    )  # fmt: skip


@inline
def run(T, Jt, dJt, v, supports, F, I, fo, io, oo, f, A, out, pairs):  # noqa: E741
    """Add the entry at ``F[fo:]``, ``I[io:]`` into ``f``, ``A`` (module docstring).

    ``out[oo:oo + 3]`` and the pairs are those of :func:`rmp.kernels.fused.pullback_program`'s ``COLLISION``
    entry, with the flat index and the obstacle indices over all obstacles.
    """
    S, total, start, O, G = I[io], I[io + 1], I[io + 2], I[io + 3], I[io + 4]  # noqa: E741
    i = io + 5
    joints, kinds = I[i : i + S], I[i + S : i + S + O]
    primitive, index = I[i + S + O : i + S + 2 * O], I[i + S + 2 * O : i + S + 2 * O + G]
    headers = I[i + S + 2 * O + G : i + S + 2 * O + 4 * G].reshape(G, 3)
    cutoff, p, radii, offsets, params, velocities = sphere_head(F, fo, S, O)
    mine = pairs[start : start + S * total]
    centers = attached_positions(T, joints, offsets)
    phi, n, k, t = np.empty((G, S)), np.empty((G, S, 3)), np.empty((G, S)), np.zeros((G, S, 3))
    for g in range(G):
        kind, at_float, at_int = headers[g, 0], fo + headers[g, 1], io + headers[g, 2]
        if kind == MESH:
            _mesh_query(F, I, at_float, at_int, centers, phi[g], n[g], k[g], t[g])
        else:
            _cloud_query(F, I, at_float, at_int, centers, phi[g], n[g], k[g])
    x, xd, J, jdv, best, sphere, field = field_rows(
        centers, radii, joints, supports, Jt, dJt, v, phi, n, k, t, cutoff, mine[S * O :], index
    )
    flat = -1 if sphere < 0 else sphere * total + index[field]
    if O > 0:
        px, pxd, pJ, pjdv, closest, at, _, _ = clearances(
            T, joints, offsets, radii, supports, Jt, dJt, v, kinds, params, velocities, cutoff, mine, True
        )
        P, Q = px.shape[0], x.shape[0]
        for a in range(P):
            mine[a, 1] = primitive[mine[a, 1]]
        for a in range(Q):  # the fields' pairs after the primitives' (forward: P <= S O)
            mine[P + a, 0], mine[P + a, 1] = mine[S * O + a, 0], mine[S * O + a, 1]
        if closest < best:
            best, flat = closest, (at // O) * total + primitive[at % O]
        x, xd = np.concatenate((px, x)), np.concatenate((pxd, xd))
        J, jdv = np.concatenate((pJ, J)), np.concatenate((pjdv, jdv))
    out[oo], out[oo + 1], out[oo + 2] = best, flat, x.shape[0]
    if x.shape[0] == 0:
        return
    a, M = barrier_policy(x, xd, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9])
    accumulate(J, jdv, a, M, F[fo], f, A)
