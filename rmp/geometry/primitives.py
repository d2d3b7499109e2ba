"""Obstacle primitives: sphere, box, capsule, plane.

Each primitive is a small frozen dataclass in world coordinates [m] with an optional linear velocity
[m/s] (used by the collision leaf's damping term when an obstacle moves). ``moved(position)`` returns a
copy at a new position; scenario code moves obstacles every control step that way, so a sphere's, box's
or capsule's ``moved`` validates only the fields it changes (the others were validated when the primitive
was made) and shares the rest with the original, as ``dataclasses.replace`` would.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from rmp.errors import InvalidGain, NonFiniteError, ShapeError
from rmp.kernels.checks import finite


def _vector(value, what: str, size: int = 3) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ShapeError(what, (size,), array.shape)
    if not finite(array):
        raise NonFiniteError(f"{what} must be finite, got {array}")
    array.setflags(write=False)
    return array


def _positive(value: float, what: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise InvalidGain(f"{what} must be a positive finite number [m], got {value}")
    return value


def _with(primitive, base: type, **fields):
    """A copy of ``primitive`` with the already validated ``fields`` replaced.

    The other fields are the original's objects, as ``dataclasses.replace`` (which validates every field
    again) would give them. A subclass of ``base`` goes through ``replace``: its ``__post_init__`` runs.
    """
    if type(primitive) is not base:
        return replace(primitive, **fields)
    copy = object.__new__(base)
    copy.__dict__.update(primitive.__dict__)
    copy.__dict__.update(fields)
    return copy


def _rotation(value) -> np.ndarray:
    if value is None:
        return np.eye(3)
    array = np.asarray(value, dtype=float)
    if array.shape != (3, 3):
        raise ShapeError("rotation", (3, 3), array.shape)
    if not np.allclose(array.T @ array, np.eye(3), atol=1e-6) or np.linalg.det(array) < 0:
        raise InvalidGain("rotation must be a proper rotation matrix (R^T R = I, det R = 1)")
    return array


@dataclass(frozen=True, eq=False)
class Sphere:
    """A sphere of ``radius`` [m] centred at ``center`` [m]."""

    center: np.ndarray
    radius: float
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, "center", _vector(self.center, "Sphere.center"))
        object.__setattr__(self, "radius", _positive(self.radius, "Sphere.radius"))
        object.__setattr__(self, "velocity", _vector(self.velocity, "Sphere.velocity"))

    @property
    def position(self) -> np.ndarray:
        """Reference point of the primitive (its centre) [m]."""
        return self.center

    def moved(self, position, velocity=None) -> Sphere:
        """Return this sphere centred at ``position`` (and with ``velocity`` if given)."""
        center = _vector(position, "Sphere.center")
        velocity = self.velocity if velocity is None else _vector(velocity, "Sphere.velocity")
        return _with(self, Sphere, center=center, velocity=velocity)


@dataclass(frozen=True, eq=False)
class Box:
    """An oriented box: centre [m], half extents along its axes [m], rotation world-from-box."""

    center: np.ndarray
    half_extents: np.ndarray
    rotation: np.ndarray | None = None
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, "center", _vector(self.center, "Box.center"))
        half = _vector(self.half_extents, "Box.half_extents")
        for axis in half:
            _positive(axis, "Box.half_extents")
        object.__setattr__(self, "half_extents", half)
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "velocity", _vector(self.velocity, "Box.velocity"))

    @property
    def position(self) -> np.ndarray:
        """Reference point of the primitive (its centre) [m]."""
        return self.center

    def moved(self, position, velocity=None) -> Box:
        """Return this box centred at ``position`` (and with ``velocity`` if given)."""
        center = _vector(position, "Box.center")
        velocity = self.velocity if velocity is None else _vector(velocity, "Box.velocity")
        return _with(self, Box, center=center, velocity=velocity)


@dataclass(frozen=True, eq=False)
class Capsule:
    """A capsule: the set of points within ``radius`` [m] of the segment from ``a`` to ``b`` [m]."""

    a: np.ndarray
    b: np.ndarray
    radius: float
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, "a", _vector(self.a, "Capsule.a"))
        object.__setattr__(self, "b", _vector(self.b, "Capsule.b"))
        object.__setattr__(self, "radius", _positive(self.radius, "Capsule.radius"))
        object.__setattr__(self, "velocity", _vector(self.velocity, "Capsule.velocity"))

    @property
    def position(self) -> np.ndarray:
        """Reference point of the primitive (the segment's midpoint) [m]."""
        return 0.5 * (self.a + self.b)

    def moved(self, position, velocity=None) -> Capsule:
        """Return this capsule translated so that its midpoint is at ``position``."""
        shift = np.asarray(position, dtype=float) - self.position
        a, b = _vector(self.a + shift, "Capsule.a"), _vector(self.b + shift, "Capsule.b")
        velocity = self.velocity if velocity is None else _vector(velocity, "Capsule.velocity")
        return _with(self, Capsule, a=a, b=b, velocity=velocity)


@dataclass(frozen=True, eq=False)
class Plane:
    """The half-space below a plane: points ``p`` with ``normal . p <= offset`` are inside the obstacle.

    ``normal`` is normalized on construction; the free side is the one the normal points to.
    """

    normal: np.ndarray
    offset: float = 0.0
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        normal = _vector(self.normal, "Plane.normal")
        norm = np.linalg.norm(normal)
        if norm < 1e-12:
            raise InvalidGain("Plane.normal must be non-zero")
        normal = normal / norm
        normal.setflags(write=False)
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "offset", float(self.offset))
        object.__setattr__(self, "velocity", _vector(self.velocity, "Plane.velocity"))

    @property
    def position(self) -> np.ndarray:
        """Reference point of the primitive (the plane point closest to the origin) [m]."""
        return self.offset * self.normal

    def moved(self, position, velocity=None) -> Plane:
        """Return this plane passing through ``position``."""
        offset = float(np.dot(self.normal, np.asarray(position, dtype=float)))
        return replace(self, offset=offset, velocity=self.velocity if velocity is None else velocity)


Primitive = Sphere | Box | Capsule | Plane
PRIMITIVE_TYPES = {"sphere": Sphere, "box": Box, "capsule": Capsule, "plane": Plane}
