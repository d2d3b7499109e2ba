"""Triangle-mesh obstacles (STL, OBJ, PLY; non-convex included), with a signed distance grid for the leaf.

A :class:`Mesh` holds its triangles in world coordinates [m]. The collision leaf never touches the triangles
at run time: it reads a precomputed signed distance grid (:mod:`rmp.geometry.sdf_kernels`; ``voxel_m``
spacing, ``padding_m`` of free space around the mesh), trilinear in value and gradient, about 50 ns per
control sphere whatever the triangle count. The grid is built on first use (about a second for 10,000
triangles at 1 cm) and kept with the mesh, so ``leaf.update`` with the same mesh rebuilds nothing. Its error
against the exact distance (coal) is about ``voxel_m**2 / phi`` away from the surface and below ``voxel_m``
everywhere (tested). A closed mesh (watertight pieces, which may touch but not overlap) has a signed
grid (negative inside, by the parity of surface crossings); an open one is treated as a thin shell
(unsigned distance).

Files are read by coal's assimp loader (``coal.MeshLoader``); every problem (missing, empty, unknown
extension, no faces, non-finite vertices) raises :class:`~rmp.errors.GeometryFileError` naming the file.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np

from rmp.errors import GeometryFileError, InvalidGain, ShapeError
from rmp.geometry import sdf_kernels
from rmp.geometry.field import DistanceField
from rmp.geometry.primitives import _positive, _rotation, _vector

MESH_EXTENSIONS = (".stl", ".obj", ".ply")
MAX_GRID_NODES = 8_000_000


def read_mesh_file(path) -> tuple[np.ndarray, np.ndarray]:
    """Return the vertices (V, 3) and triangles (F, 3) of an STL, OBJ or PLY file, in the file's units.

    Raises:
        GeometryFileError: the file is missing, empty, of another format, unreadable or has no faces.

    """
    import coal

    path = Path(path)
    if path.suffix.lower() not in MESH_EXTENSIONS:
        raise GeometryFileError(
            path, f"unknown mesh extension {path.suffix!r}; valid: {', '.join(MESH_EXTENSIONS)}"
        )
    if not path.is_file():
        raise GeometryFileError(path, "no such file")
    if path.stat().st_size == 0:
        raise GeometryFileError(path, "the file is empty")
    try:
        bvh = coal.MeshLoader().load(str(path), np.ones(3))
    except (ValueError, RuntimeError) as error:
        found = re.search(r"message: Could not load resource [^\n]*\n(.*?)(\n|$)", str(error))
        reason = found.group(1).strip() if found else str(error).strip().splitlines()[-1]
        if "No meshes" in reason:
            reason = "the mesh has no faces"
        raise GeometryFileError(path, f"cannot read it as a mesh: {reason}") from None
    if bvh.num_tris == 0:
        raise GeometryFileError(path, "the mesh has no faces")
    vertices = np.array(bvh.vertices(), dtype=float).reshape(-1, 3)
    faces = np.empty((bvh.num_tris, 3), dtype=np.int64)
    for i in range(bvh.num_tris):
        tri = bvh.tri_indices(i)
        faces[i] = tri[0], tri[1], tri[2]
    if not np.all(np.isfinite(vertices)):
        raise GeometryFileError(path, "the mesh has non-finite vertex coordinates")
    return vertices, faces


def weld(vertices: np.ndarray, faces: np.ndarray, tolerance: float = 1e-9):
    """Merge vertices closer than ``tolerance`` [m] and drop degenerate triangles."""
    keys = np.round(vertices / tolerance).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    faces = inverse.reshape(-1)[faces]
    good = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return vertices[first], np.ascontiguousarray(faces[good])


def edge_neighbors(faces: np.ndarray) -> np.ndarray:
    """For each triangle and each of its edges ``(0 1, 1 2, 2 0)``, another triangle on that edge, or -1."""
    F = len(faces)
    edges = np.sort(np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1), axis=2)
    keys = edges.reshape(-1, 2)
    _, group = np.unique(keys, axis=0, return_inverse=True)
    group = group.reshape(-1)
    order = np.argsort(group, kind="stable")
    out = np.full(3 * F, -1, dtype=np.int64)
    sorted_groups = group[order]
    same = sorted_groups[1:] == sorted_groups[:-1]
    first, second = order[:-1][same], order[1:][same]
    out[first], out[second] = second // 3, first // 3
    return out.reshape(F, 3)


def is_closed(faces: np.ndarray) -> bool:
    """Whether every edge is shared by an even number of triangles (closed pieces, possibly touching)."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(np.all(counts % 2 == 0))


class Mesh(DistanceField):
    """A triangle mesh obstacle in world coordinates [m] (see the module docstring).

    Args:
        vertices: (V, 3) in the mesh's own frame, before ``scale``.
        faces: (F, 3) vertex indices of the triangles.
        position: world position of the mesh frame [m].
        rotation: world-from-mesh rotation (3, 3); identity if ``None``.
        scale: uniform scale applied to the vertices first.
        voxel_m: spacing of the signed distance grid [m] (enlarged if the grid would exceed 8 million
            nodes).
        padding_m: free space the grid covers around the mesh's bounding box [m].
        exact_band_m: points closer than this to the surface [m] get the exact distance (sphere centres:
            more than the largest control sphere's radius plus the clearance that matters).
        source: file the mesh was read from, if any.

    Raises:
        ShapeError: ``vertices`` or ``faces`` of the wrong shape.
        InvalidGain: no faces, an index out of range, non-finite or non-positive sizes.

    """

    def __init__(
        self,
        vertices,
        faces,
        position=(0.0, 0.0, 0.0),
        rotation=None,
        scale: float = 1.0,
        voxel_m: float = 0.01,
        padding_m: float = 0.15,
        exact_band_m: float = 0.12,
        source: str | None = None,
    ):
        vertices = np.asarray(vertices, dtype=float)
        faces = np.asarray(faces)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise ShapeError("Mesh.vertices", "(V, 3)", vertices.shape)
        if faces.ndim != 2 or faces.shape[1] != 3 or faces.shape[0] == 0:
            raise ShapeError("Mesh.faces (at least one triangle)", "(F, 3)", faces.shape)
        if not np.all(np.isfinite(vertices)):
            raise InvalidGain("Mesh.vertices must be finite")
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise InvalidGain(f"Mesh.faces index vertices 0..{len(vertices) - 1}")
        self.position = _vector(position, "Mesh.position")
        self.rotation = _rotation(rotation)
        self.scale = _positive(scale, "Mesh.scale")
        self.voxel_m = _positive(voxel_m, "Mesh.voxel_m")
        self.padding_m = _positive(padding_m, "Mesh.padding_m")
        self.exact_band_m = _positive(exact_band_m, "Mesh.exact_band_m")
        self.source = source
        world = (scale * vertices) @ self.rotation.T + self.position
        self.vertices, self.faces = weld(world, faces.astype(np.int64))
        if len(self.faces) == 0:
            raise InvalidGain("Mesh.faces: every triangle is degenerate")
        self.closed = is_closed(self.faces)
        self.neighbors = edge_neighbors(self.faces)
        self.velocity = np.zeros(3)

    @classmethod
    def from_file(cls, path, position=(0.0, 0.0, 0.0), rotation=None, scale: float = 1.0, **grid) -> Mesh:
        """Read an STL (ASCII or binary), OBJ or PLY file; ``grid`` takes ``voxel_m`` and ``padding_m``.

        Raises:
            GeometryFileError: the file is missing, empty, unreadable, has no faces or another extension.

        """
        vertices, faces = read_mesh_file(path)
        try:
            return cls(vertices, faces, position, rotation, scale, source=str(path), **grid)
        except InvalidGain as error:
            raise GeometryFileError(path, str(error)) from None

    def __repr__(self) -> str:
        where = f", source={self.source!r}" if self.source else ""
        return f"Mesh(triangles={len(self.faces)}, closed={self.closed}{where})"

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the world bounding box [m]."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    @functools.cached_property
    def grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """The signed distance grid, built once.

        ``(values (nx, ny, nz) [m], closest triangle of each node, origin (3,) [m], spacing [m])``.
        """
        low, high = self.bounds
        span = high - low + 2.0 * self.padding_m
        h = self.voxel_m
        if np.prod(np.ceil(span / h) + 1) > MAX_GRID_NODES:
            h = float(np.cbrt(np.prod(span) / MAX_GRID_NODES)) * 1.01
        # nodes off the round coordinates that meshes tend to have, so that no column grazes an edge
        origin = low - self.padding_m - 0.3713 * h
        shape = (np.ceil((span + 0.3713 * h) / h) + 1).astype(np.int64)
        values, owner = sdf_kernels.build_grid(self.vertices, self.faces, origin, h, shape, self.closed)
        return values, owner, origin, h

    def field_query(self, centers, phi, normals, curvature, tangents=None):
        """Signed distances ``phi`` (S,) [m] and unit gradients ``normals`` (S, 3) at ``centers`` (S, 3).

        The Hessian is ``H = k (I - n n^T - t t^T)`` with ``k = curvature`` (S,) and ``t = tangents``
        (S, 3). Exact within ``exact_band_m`` of the surface, the grid's interpolation farther
        (:func:`rmp.geometry.sdf_kernels.lookup`).
        """
        values, owner, origin, h = self.grid
        if tangents is None:
            tangents = np.empty((len(centers), 3))
        sdf_kernels.lookup(
            centers,
            values,
            owner,
            origin,
            h,
            self.exact_band_m,
            self.vertices,
            self.faces,
            self.neighbors,
            phi,
            normals,
            curvature,
            tangents,
        )

    def components(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The pieces ``(vertices, faces)`` of the mesh (e.g. one per board of a shelf).

        Triangles are in one piece when they share an edge that no other triangle has; pieces that merely
        touch (along an edge or at a corner) stay apart.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        F = len(self.faces)
        edges = np.sort(np.stack([self.faces[:, [0, 1]], self.faces[:, [1, 2]], self.faces[:, [2, 0]]], 1), 2)
        _, group, counts = np.unique(edges.reshape(-1, 2), axis=0, return_inverse=True, return_counts=True)
        group = group.reshape(-1)
        manifold = counts[group] == 2
        order = np.argsort(group, kind="stable")
        g = group[order]
        same = (g[1:] == g[:-1]) & manifold[order[1:]]
        a, b = order[:-1][same] // 3, order[1:][same] // 3
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(F, F))
        _, labels = connected_components(graph, directed=False)
        pieces = []
        for label in np.unique(labels):
            faces = self.faces[labels == label]
            used, local = np.unique(faces, return_inverse=True)
            pieces.append((self.vertices[used], local.reshape(-1, 3)))
        return pieces
