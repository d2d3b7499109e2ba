"""Scenario obstacles: from their file spec to :mod:`rmp.geometry` primitives, their motion, point distances.

A moving obstacle's reference point (centre; capsule midpoint; plane point) follows

- constant velocity ``v``: ``p(t) = p0 + v t``;
- waypoints ``w_1..w_k`` at speed ``s``: the polyline ``p0, w_1, ..., w_k`` travelled at ``s`` [m/s], then at
  rest at ``w_k``, or (``loop``) back and forth along it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from rmp.geometry import Box, Capsule, Mesh, Plane, PointCloud, Primitive, Sphere
from rmp.geometry.obstacle_set import ObstacleSet
from scenarios.models import BoxSpec, CapsuleSpec, Motion, PlaneSpec, SphereSpec
from scenarios.schema_world import MeshSpec, PointsSpec


def rpy_matrix(rpy) -> np.ndarray:
    """Rotation matrix of roll-pitch-yaw angles [rad] (``R = Rz(yaw) Ry(pitch) Rx(roll)``)."""
    return np.asarray(pin.rpy.rpyToMatrix(*map(float, rpy)))


def spec_file(spec: MeshSpec | PointsSpec, folder: str | Path) -> Path:
    """The file of a mesh or points obstacle: absolute, or relative to the scenario's ``folder``."""
    path = Path(spec.file)
    return path if path.is_absolute() else Path(folder) / path


@functools.lru_cache(maxsize=16)
def _load(kind: str, path: str, stamp: float, position, rpy, scale: float, radius: float):
    if kind == "mesh":
        return Mesh.from_file(path, position=position, rotation=rpy_matrix(rpy), scale=scale)
    return PointCloud.from_file(path, radius=radius)


def build_obstacle(spec, folder: str | Path = ".") -> Primitive | Mesh | PointCloud:
    """Return the obstacle of ``spec`` at time zero: a primitive, or a mesh or cloud read from its file.

    Meshes and clouds are cached per file (and modification time) and placement, so that building a flow
    twice reads and grids a file once.

    Raises:
        rmp.errors.GeometryFileError: the mesh or points file cannot be used.

    """
    if isinstance(spec, MeshSpec | PointsSpec):
        path = spec_file(spec, folder)
        stamp = path.stat().st_mtime if path.is_file() else 0.0
        if isinstance(spec, MeshSpec):
            return _load("mesh", str(path), stamp, spec.position, spec.rpy, spec.scale, 0.0)
        return _load("points", str(path), stamp, None, None, 1.0, spec.radius)
    return build_primitive(spec)


def build_primitive(spec: SphereSpec | BoxSpec | CapsuleSpec | PlaneSpec) -> Primitive:
    """Return the primitive of obstacle ``spec`` at time zero (with its initial velocity)."""
    motion = ObstacleMotion.of(spec) if spec.motion is not None else None
    velocity = motion.velocity(0.0) if motion is not None else np.zeros(3)
    if isinstance(spec, SphereSpec):
        return Sphere(spec.center, spec.radius, velocity=velocity)
    if isinstance(spec, BoxSpec):
        return Box(spec.center, spec.half_extents, rotation=rpy_matrix(spec.rpy), velocity=velocity)
    if isinstance(spec, CapsuleSpec):
        return Capsule(spec.a, spec.b, spec.radius, velocity=velocity)
    return Plane(spec.normal, spec.offset, velocity=velocity)


@dataclass(frozen=True)
class ObstacleMotion:
    """Position [m] and velocity [m/s] of a moving obstacle's reference point as functions of time [s]."""

    points: np.ndarray  # (k + 1, 3) polyline from the start position, or (1, 3) for constant velocity
    constant_velocity: np.ndarray | None
    speed_mps: float = 0.0
    loop: bool = False

    @classmethod
    def of(cls, spec) -> ObstacleMotion:
        """Build the motion of obstacle ``spec`` (which must have a ``motion``)."""
        start = _reference(spec)
        motion: Motion = spec.motion
        if motion.velocity is not None:
            return cls(start[None, :], np.asarray(motion.velocity, dtype=float))
        points = np.vstack([start, np.asarray(motion.waypoints, dtype=float)])
        return cls(points, None, float(motion.speed_mps), motion.loop)

    def __post_init__(self):
        segments = np.diff(self.points, axis=0)  # the polyline's pieces, measured once
        lengths = np.linalg.norm(segments, axis=1)
        object.__setattr__(self, "_segments", segments)
        object.__setattr__(self, "_lengths", lengths)
        object.__setattr__(self, "_total", float(lengths.sum()))
        pieces = [  # (length, unit direction, start) of each piece with a length
            (float(length), segment / length, origin)
            for segment, length, origin in zip(segments, lengths, self.points[:-1], strict=True)
            if length > 0
        ]
        object.__setattr__(self, "_pieces", pieces)

    def position(self, t: float) -> np.ndarray:
        """Return the reference point at time ``t`` [s]."""
        if self.constant_velocity is not None:
            return self.points[0] + self.constant_velocity * t
        return self._along(t)[0]

    def velocity(self, t: float) -> np.ndarray:
        """Velocity of the reference point at time ``t`` [s]."""
        if self.constant_velocity is not None:
            return self.constant_velocity.copy()
        return self._along(t)[1]

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(position(t), velocity(t))`` in one evaluation."""
        if self.constant_velocity is not None:
            return self.points[0] + self.constant_velocity * t, self.constant_velocity.copy()
        return self._along(t)

    def _along(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        total = self._total
        if total < 1e-12:
            return self.points[0].copy(), np.zeros(3)
        s, sign = self.speed_mps * max(t, 0.0), 1.0
        if self.loop:
            s = s % (2.0 * total)
            if s > total:
                s, sign = 2.0 * total - s, -1.0
        elif s >= total:
            return self.points[-1].copy(), np.zeros(3)
        for length, direction, origin in self._pieces:
            if s <= length:
                return origin + direction * s, sign * self.speed_mps * direction
            s -= length
        return self.points[-1].copy(), np.zeros(3)


def _reference(spec) -> np.ndarray:
    if isinstance(spec, CapsuleSpec):
        return 0.5 * (np.asarray(spec.a, dtype=float) + np.asarray(spec.b, dtype=float))
    if isinstance(spec, PlaneSpec):
        normal = np.asarray(spec.normal, dtype=float)
        normal = normal / np.linalg.norm(normal)
        return spec.offset * normal
    return np.asarray(spec.center, dtype=float)


def point_distance(primitive: Primitive, point) -> float:
    """Signed distance [m] from ``point`` (3,) to ``primitive`` (negative inside).

    Computed by the core's :class:`rmp.geometry.obstacle_set.ObstacleSet` (see :mod:`rmp.geometry.distance`),
    or by the mesh's or cloud's own distances.
    """
    if isinstance(primitive, Mesh | PointCloud):
        return float(primitive.distances(np.asarray(point, dtype=float).reshape(1, 3))[0])
    return float(ObstacleSet([primitive]).distances(np.asarray(point, dtype=float).reshape(1, 3))[0, 0])
