"""Meshes that MuJoCo cannot read, converted once to binary STL in a user cache folder.

MuJoCo decodes STL, OBJ and MSH meshes only; example-robot-data ships some collision meshes as COLLADA
(``.dae``, the Kinova arm). Pinocchio and coal read those through assimp, so the same loader
(:class:`coal.MeshLoader`, unit scale) reads the file here and its triangles are written as a binary STL:
MuJoCo then sees exactly the vertices that the Pinocchio collision model holds (the URDF's ``scale`` is
applied by both afterwards). Nothing is downloaded.

The converted file is ``{cache}/{stem}-{digest}.stl``, where ``digest`` is the SHA-256 of the source bytes (an
edited mesh gets a new file) and ``cache`` is :data:`CACHE_ENV` if set, else
``meshes`` in the cache folder of the fitted spheres (``$RMP_CENTROIDS_CACHE``, else
``$XDG_CACHE_HOME/rmp-centroids``, else ``~/.cache/rmp-centroids``). The installed package is never
written to. Files are written atomically (a temporary file renamed into place), so concurrent loads are safe.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import coal
import numpy as np

from robots.errors import RobotError

CACHE_ENV = "RMP_MESH_CACHE"
"""Environment variable that overrides the cache folder of converted meshes."""
MUJOCO_SUFFIXES = frozenset({".stl", ".obj", ".msh"})
"""Mesh file suffixes that MuJoCo decodes itself (compared case-insensitively)."""


class MeshError(RobotError, ValueError):
    """A mesh file that is missing or that holds no triangles."""


def cache_dir() -> Path:
    """Return the folder of converted meshes (:data:`CACHE_ENV`, else ``meshes/`` in the user cache folder).

    The user cache folder is :func:`robots.sphere_cache.cache_dir` (``$RMP_CENTROIDS_CACHE``, else
    ``$XDG_CACHE_HOME/rmp-centroids``, else ``~/.cache/rmp-centroids``).
    """
    from robots.sphere_cache import cache_dir as user_cache_dir

    override = os.environ.get(CACHE_ENV)
    return Path(override) if override else user_cache_dir() / "meshes"


def mujoco_readable(path: str | Path) -> bool:
    """Whether MuJoCo decodes the mesh file ``path`` itself (by its suffix)."""
    return Path(path).suffix.lower() in MUJOCO_SUFFIXES


def mujoco_mesh(path: str | Path) -> Path:
    """Return a mesh file MuJoCo can read with the geometry of ``path``: ``path`` itself or a cached STL.

    Raises:
        MeshError: if ``path`` does not exist or its mesh holds no triangles.

    """
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"mesh file {path} does not exist")
    if mujoco_readable(path):
        return path
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    target = cache_dir() / f"{path.stem}-{digest}.stl"
    if target.is_file():
        return target
    vertices, triangles = read_triangles(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=target.parent, suffix=".stl.tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(stl_bytes(vertices, triangles, path.name))
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target


def read_triangles(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a mesh with coal's loader at unit scale: vertices ``(V, 3)`` [file units], triangles ``(T, 3)``.

    Raises:
        MeshError: if the file holds no triangles (or the loader cannot read it).

    """
    try:
        mesh = coal.MeshLoader().load(str(path), np.ones(3))
    except Exception as error:  # coal raises plain exceptions with the assimp message
        raise MeshError(f"cannot read mesh file {path}: {error}") from None
    if mesh.num_tris == 0:
        raise MeshError(f"mesh file {path} holds no triangles")
    vertices = np.asarray(mesh.vertices(), dtype=float).reshape(-1, 3)
    triangles = np.array([[t[0], t[1], t[2]] for t in map(mesh.tri_indices, range(mesh.num_tris))], dtype=int)
    return vertices, triangles


def stl_bytes(vertices: np.ndarray, triangles: np.ndarray, name: str = "") -> bytes:
    """Return a binary STL of the triangle mesh (80-byte header, count, 50 bytes per facet)."""
    corners = vertices[triangles].astype(np.float32)  # (T, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(lengths > 0.0, normals / np.maximum(lengths, 1e-30), 0.0).astype(np.float32)
    facet = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    records = np.zeros(len(triangles), dtype=facet)
    records["normal"], records["corners"] = normals, corners
    header = f"converted from {name}".encode()[:80].ljust(80, b" ")
    return header + np.uint32(len(triangles)).tobytes() + records.tobytes()
