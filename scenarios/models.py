"""The pydantic models of a scenario file: robot, start, targets, obstacles, timing, resolver, tolerances.

The keys, their units and an example of every table are in :mod:`scenarios.schema` (which re-exports every
model here, and reads files); the mesh, point-cloud and camera models are in :mod:`scenarios.schema_world`.
Models are frozen, reject unknown keys, NaN and infinity; cross-field rules are model validators.
This module imports nothing of the project but the error type, the fault model and the world models, so
every module that builds or checks scenarios can take the models from here without loading the robot.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from scenarios.faults import Faults
from scenarios.schema_world import CameraSpec, MeshSpec, PointsSpec

Vec3 = tuple[float, float, float]


def _start(value: Any) -> str | tuple[float, ...]:
    """Accept ``"home"`` or a list of finite joint values [rad]."""
    if value == "home":
        return "home"
    if isinstance(value, list | tuple) and value and all(_is_number(x) for x in value):
        if all(math.isfinite(x) for x in value):
            return tuple(float(x) for x in value)
        raise ValueError(f"joint values must be finite (got {list(value)})")
    raise ValueError(f'must be "home" or a list of joint values [rad] (got {value!r})')


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


Start = Annotated[Any, BeforeValidator(_start)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class Motion(_Model):
    """How an obstacle moves: a constant ``velocity`` [m/s], or ``waypoints`` [m] at ``speed_mps``.

    Along waypoints the obstacle starts at its own position, visits each waypoint in order at constant
    speed and stops at the last one; with ``loop = true`` it then goes back along the same path, and so on.
    """

    velocity: Vec3 | None = None
    waypoints: list[Vec3] | None = Field(default=None, min_length=1)
    speed_mps: Positive | None = None
    loop: bool = False

    @model_validator(mode="after")
    def _one_kind(self) -> Motion:
        if (self.velocity is None) == (self.waypoints is None):
            raise ValueError("give exactly one of 'velocity' or 'waypoints'")
        if self.waypoints is not None and self.speed_mps is None:
            raise ValueError("'waypoints' needs 'speed_mps' (> 0)")
        if self.velocity is not None and (self.speed_mps is not None or self.loop):
            raise ValueError("'speed_mps' and 'loop' only apply to 'waypoints'")
        return self


class SphereSpec(_Model):
    """A sphere obstacle."""

    type: Literal["sphere"]
    center: Vec3
    radius: Positive
    motion: Motion | None = None
    name: str = ""


class BoxSpec(_Model):
    """An oriented box obstacle; ``rpy`` [rad] rotates it about its centre (world-from-box)."""

    type: Literal["box"]
    center: Vec3
    half_extents: tuple[Positive, Positive, Positive]
    rpy: Vec3 = (0.0, 0.0, 0.0)
    motion: Motion | None = None
    name: str = ""


class CapsuleSpec(_Model):
    """A capsule obstacle: points within ``radius`` of the segment ``a``-``b``."""

    type: Literal["capsule"]
    a: Vec3
    b: Vec3
    radius: Positive
    motion: Motion | None = None
    name: str = ""

    @model_validator(mode="after")
    def _distinct(self) -> CapsuleSpec:
        if self.a == self.b:
            raise ValueError("'a' and 'b' must differ (use a sphere for a point)")
        return self


class PlaneSpec(_Model):
    """A half-space obstacle ``normal . p <= offset``; the free side is the one ``normal`` points to."""

    type: Literal["plane"]
    normal: Vec3 = (0.0, 0.0, 1.0)
    offset: float = 0.0
    motion: Motion | None = None
    name: str = ""

    @model_validator(mode="after")
    def _nonzero(self) -> PlaneSpec:
        if math.hypot(*self.normal) < 1e-9:
            raise ValueError("'normal' must be non-zero")
        return self


ObstacleSpec = Annotated[
    SphereSpec | BoxSpec | CapsuleSpec | PlaneSpec | MeshSpec | PointsSpec, Field(discriminator="type")
]
OBSTACLE_SPECS: dict[str, type[BaseModel]] = {
    "sphere": SphereSpec,
    "box": BoxSpec,
    "capsule": CapsuleSpec,
    "plane": PlaneSpec,
    "mesh": MeshSpec,
    "points": PointsSpec,
}


class TargetSpec(_Model):
    """One tool target: a position [m], optionally an orientation, and a hold time [s].

    Orientation is either ``axis`` (the world direction the tool's ``frame_axis`` should point along, e.g.
    tool-down ``[0, 0, -1]``) or ``rpy`` (a full rotation, roll-pitch-yaw [rad], world-from-tool).
    """

    position: Vec3
    axis: Vec3 | None = None
    frame_axis: Literal["x", "y", "z"] = "z"
    rpy: Vec3 | None = None
    hold_s: NonNegative = 0.0

    @model_validator(mode="after")
    def _orientation(self) -> TargetSpec:
        if self.axis is not None and self.rpy is not None:
            raise ValueError("give at most one of 'axis' or 'rpy'")
        if self.axis is not None and math.hypot(*self.axis) < 1e-9:
            raise ValueError("'axis' must be non-zero")
        return self

    @property
    def has_orientation(self) -> bool:
        """Whether this target asks for an orientation."""
        return self.axis is not None or self.rpy is not None


class Tolerance(_Model):
    """Success tolerances: tool position error [m] and orientation error [rad]."""

    position_m: Positive = 0.01
    orientation_rad: Positive = 0.05


class RobotFile(_Model):
    """A robot given by its URDF file and the options of ``robots.load`` (paths relative to the scenario)."""

    urdf: str = Field(min_length=1)
    ee_frame: str | None = None
    srdf: str | None = None
    lula: str | None = None
    home: tuple[float, ...] | None = None
    package_dirs: tuple[str, ...] = ()

    def options(self) -> dict:
        """The keyword arguments of ``robots.load(self.urdf, ...)``."""
        options = {"ee_frame": self.ee_frame, "srdf": self.srdf, "lula": self.lula, "home": self.home}
        options = {key: value for key, value in options.items() if value is not None}
        if self.package_dirs:
            options["package_dirs"] = self.package_dirs
        return options


class Scenario(_Model):
    """A reach/avoid task: robot, start, targets, obstacles, timing, resolver and tolerances."""

    name: str = Field(min_length=1)
    description: str = ""
    robot: str | RobotFile = "panda"
    start: Start = "home"
    targets: list[TargetSpec] = Field(min_length=1)
    obstacles: list[ObstacleSpec] = Field(default_factory=list)
    cameras: list[CameraSpec] = Field(default_factory=list)
    duration_s: Annotated[float, Field(gt=0, le=3600)] = 5.0
    control_dt_s: Annotated[float, Field(gt=0, le=0.1)] = 0.001
    physics_dt_s: Annotated[float, Field(gt=0, le=0.1)] = 0.001
    resolver: str = "deterministic"
    resolver_params: dict[str, float | int | bool | str] = Field(default_factory=dict)
    leaves: dict[str, dict[str, float]] = Field(default_factory=dict)
    joint_limit_buffers: list[NonNegative] | None = None
    tolerance: Tolerance = Field(default_factory=Tolerance)
    seed: Annotated[int, Field(ge=0)] = 0
    expect: Literal["success", "stall"] = "success"
    tags: list[str] = Field(default_factory=list)
    actuation: Literal["torque", "position"] = "torque"
    hold_s: NonNegative = 0.2
    faults: Faults = Field(default_factory=Faults)
    #: folder that mesh and point-cloud files are relative to (the scenario file's; set on loading)
    source_dir: str = ""

    @model_validator(mode="after")
    def _periods(self) -> Scenario:
        ratio = self.control_dt_s / self.physics_dt_s
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(
                f"control_dt_s ({self.control_dt_s}) must be a whole multiple of "
                f"physics_dt_s ({self.physics_dt_s})"
            )
        return self

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control period."""
        return round(self.control_dt_s / self.physics_dt_s)
