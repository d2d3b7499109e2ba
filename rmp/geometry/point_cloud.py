"""Point-cloud obstacles: every point a small sphere of ``radius`` [m], indexed for nearest-point queries.

A :class:`PointCloud` of N points (world frame [m]) builds its voxel index (:mod:`rmp.geometry.cloud_kernels`)
on construction, in O(N + cells): a counting sort of the points by cell and two sweeps that give every cell
a nearby point. The collision leaf then asks only for the points near each control sphere. A new sensor
frame is a new ``PointCloud`` passed to ``leaf.update``; nothing else in the leaf is rebuilt.

The clearance of a centre ``p`` is ``phi(p) = |p - x*| - radius`` with ``x*`` the nearest point, its gradient
``n = (p - x*) / |p - x*|`` and Hessian ``(I - n n^T) / |p - x*|`` (a sphere around ``x*``).

:meth:`PointCloud.from_depth` back-projects a depth image [m] through pinhole intrinsics ``(fx, fy, cx, cy)``
[px] with the camera pose world-from-camera in the optical convention (``x`` right, ``y`` down, ``z`` along
the view): pixel ``(u, v)`` at depth ``d`` is ``((u - cx) d / fx, (v - cy) d / fy, d)`` in the camera frame.
Zero and non-finite pixels are ignored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rmp.errors import GeometryFileError, NonFiniteError, ShapeError
from rmp.geometry import cloud_kernels
from rmp.geometry.field import DistanceField
from rmp.geometry.primitives import _positive

MAX_CELLS = 2_000_000
POINT_EXTENSIONS = (".npy", ".ply")


class PointCloud(DistanceField):
    """A point-cloud obstacle (see the module docstring).

    Args:
        points: (N, 3) world coordinates [m]; N may be 0 (an empty frame: no obstacle).
        radius: radius of the sphere around each point [m].
        cell_m: side of the index cells [m] (enlarged if the grid would exceed 2 million cells).
        margin_m: free space the index covers around the points [m].
        exact_m: queries closer than this to the cloud [m] search around the point first found, which
            makes them exact for surface-like clouds (more than a control sphere's radius plus the
            clearance that matters).

    Raises:
        ShapeError: ``points`` is not (N, 3).
        NonFiniteError: a point is not finite.
        InvalidGain: a non-positive radius or cell size.

    """

    def __init__(
        self,
        points,
        radius: float = 0.01,
        cell_m: float = 0.01,
        margin_m: float = 0.05,
        exact_m: float = 0.15,
    ):
        points = np.ascontiguousarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ShapeError("PointCloud.points", "(N, 3)", points.shape)
        bad, low, high = cloud_kernels.bounds(points)
        if bad:
            raise NonFiniteError(f"PointCloud.points: {bad} point(s) are not finite")
        self.radius = _positive(radius, "PointCloud.radius")
        self.cell_m = _positive(cell_m, "PointCloud.cell_m")
        self.margin_m = _positive(margin_m, "PointCloud.margin_m")
        self.exact_m = _positive(exact_m, "PointCloud.exact_m")
        self.velocity = np.zeros(3)
        self._index(points, low, high)

    def _index(self, points: np.ndarray, low: np.ndarray, high: np.ndarray) -> None:
        if not len(points):
            low = high = np.zeros(3)
        span = high - low + 2.0 * self.margin_m
        h = self.cell_m
        if np.prod(np.ceil(span / h)) > MAX_CELLS:
            h = float(np.cbrt(np.prod(span) / MAX_CELLS)) * 1.01
        self.origin = low - self.margin_m
        self.shape = np.maximum(np.ceil(span / h), 1).astype(np.int64)
        self.h = h
        self.points, self._start, self._candidate = cloud_kernels.build_index(
            points, self.origin, h, self.shape
        )

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        return f"PointCloud(points={len(self)}, radius={self.radius})"

    @property
    def position(self) -> np.ndarray:
        """Reference point [m]: the centroid of the points (the origin if there are none)."""
        return self.points.mean(axis=0) if len(self) else np.zeros(3)

    def field_query(self, centers, phi, normals, curvature, tangents=None):
        """Clearances ``phi`` (S,) [m], unit gradients (S, 3) and Hessian factors ``k`` (S,) at ``centers``.

        ``H = k (I - n n^T)`` (``tangents``, if given, are left zero); without points ``phi = inf``.
        """
        if tangents is not None:
            tangents[:] = 0.0
        cloud_kernels.query(
            centers,
            self.points,
            self._start,
            self._candidate,
            self.origin,
            self.h,
            self.shape,
            self.radius,
            self.exact_m,
            phi,
            normals,
            curvature,
        )

    @classmethod
    def from_depth(
        cls,
        depth,
        intrinsics,
        camera_pose,
        stride: int = 1,
        radius: float = 0.01,
        max_depth_m=np.inf,
        **index,
    ) -> PointCloud:
        """Back-project a depth image (H, W) [m] (module docstring); every ``stride``-th pixel each way.

        Args:
            depth: depth along the optical axis [m]; 0 or non-finite = no return.
            intrinsics: ``(fx, fy, cx, cy)`` [px], or a 3x3 camera matrix.
            camera_pose: world-from-camera (4, 4), optical convention.
            stride: pixel step (>= 1).
            radius: point radius [m].
            max_depth_m: returns at or beyond this depth are ignored (e.g. the far clipping plane).
            **index: ``cell_m``, ``margin_m``, ``exact_m`` of :class:`PointCloud`.

        """
        points = depth_points(depth, intrinsics, camera_pose, stride, max_depth_m)
        return cls(points, radius=radius, **index)

    @classmethod
    def from_file(cls, path, radius: float = 0.01, **index) -> PointCloud:
        """Read an (N, 3) ``.npy`` array or the vertices of a ``.ply`` file (ASCII or binary).

        Raises:
            GeometryFileError: missing, empty, unreadable, not (N, 3), non-finite, or another extension.

        """
        points = read_points_file(path)
        return cls(points, radius=radius, **index)


def depth_points(depth, intrinsics, camera_pose, stride: int = 1, max_depth_m=np.inf) -> np.ndarray:
    """The world points (N, 3) [m] of a depth image; see :meth:`PointCloud.from_depth` for the arguments."""
    depth = np.asarray(depth, dtype=float)
    if depth.ndim != 2:
        raise ShapeError("depth", "(H, W)", depth.shape)
    K = np.asarray(intrinsics, dtype=float)
    fx, fy, cx, cy = (K[0, 0], K[1, 1], K[0, 2], K[1, 2]) if K.shape == (3, 3) else K.reshape(4)
    pose = np.asarray(camera_pose, dtype=float)
    if pose.shape != (4, 4):
        raise ShapeError("camera_pose", (4, 4), pose.shape)
    if not np.isfinite(pose).all() or not np.isfinite([fx, fy, cx, cy]).all():
        raise NonFiniteError("camera_pose and intrinsics must be finite")
    stride = int(stride)
    if stride < 1:
        raise ShapeError("stride (>= 1)", "a positive integer", (stride,))
    v, u = np.mgrid[0 : depth.shape[0] : stride, 0 : depth.shape[1] : stride]
    d = depth[::stride, ::stride]
    keep = np.isfinite(d) & (d > 0.0) & (d < max_depth_m)
    d, u, v = d[keep], u[keep], v[keep]
    camera = np.stack([(u - cx) * d / fx, (v - cy) * d / fy, d], axis=1)
    world = camera @ pose[:3, :3].T + pose[:3, 3]
    return world


def read_points_file(path) -> np.ndarray:
    """The (N, 3) points [m] of a ``.npy`` or ``.ply`` file, N >= 1, all finite.

    Raises:
        GeometryFileError: the file is missing, empty, unreadable, not (N, 3), non-finite, or of another
            extension.

    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in POINT_EXTENSIONS:
        raise GeometryFileError(
            path, f"unknown point-cloud extension {path.suffix!r}; valid: {', '.join(POINT_EXTENSIONS)}"
        )
    if not path.is_file():
        raise GeometryFileError(path, "no such file")
    if path.stat().st_size == 0:
        raise GeometryFileError(path, "the file is empty")
    if suffix == ".npy":
        try:
            points = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as error:
            raise GeometryFileError(path, f"not a numpy array file: {error}") from None
    else:
        points = _ply_vertices(path)
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3 or not np.issubdtype(points.dtype, np.number):
        raise GeometryFileError(path, f"expected an (N, 3) array of numbers, got shape {points.shape}")
    if len(points) == 0:
        raise GeometryFileError(path, "the cloud has no points")
    points = points.astype(float)
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        raise GeometryFileError(
            path, f"{int(bad.sum())} point(s) are not finite (first: row {int(np.argmax(bad))})"
        )
    return points


_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip


def _ply_vertices(path: Path) -> np.ndarray:
    """The ``x y z`` of the vertex element of a PLY file (ASCII, binary little or big endian)."""
    raw = path.read_bytes()
    end = raw.find(b"end_header")
    if not raw.startswith(b"ply") or end < 0:
        raise GeometryFileError(path, "not a PLY file (no 'ply' magic or no 'end_header')")
    header = raw[:end].decode("ascii", "replace").splitlines()
    body = raw[raw.index(b"\n", end) + 1 :]
    fmt, count, props, element = "", 0, [], None
    for line in header:
        words = line.split()
        if not words:
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            element = words[1]
            if element == "vertex":
                count = int(words[2])
            elif count == 0:
                raise GeometryFileError(path, "the vertex element must come first")
        elif words[0] == "property" and element == "vertex":
            if words[1] == "list":
                raise GeometryFileError(path, "list properties in the vertex element are not supported")
            props.append((words[2], _PLY_TYPES.get(words[1], "")))
    names = [name for name, _ in props]
    if not all(axis in names for axis in "xyz") or any(not kind for _, kind in props):
        raise GeometryFileError(path, f"the vertex element needs numeric x, y, z properties (has {names})")
    try:
        if fmt == "ascii":
            rows = body.decode("ascii").split("\n")[:count]
            table = np.array([row.split()[: len(names)] for row in rows], dtype=float)
            columns = {name: table[:, i] for i, name in enumerate(names)}
        elif fmt in ("binary_little_endian", "binary_big_endian"):
            order = "<" if fmt == "binary_little_endian" else ">"
            dtype = np.dtype([(name, order + kind) for name, kind in props])
            table = np.frombuffer(body, dtype=dtype, count=count)
            columns = {name: table[name] for name in names}
        else:
            raise GeometryFileError(path, f"unknown PLY format {fmt!r}")
    except (ValueError, UnicodeDecodeError) as error:
        raise GeometryFileError(path, f"malformed PLY vertex data: {error}") from None
    return np.stack([columns["x"], columns["y"], columns["z"]], axis=1).astype(float)
