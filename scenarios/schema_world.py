"""Scenario models of sensed and meshed worlds: mesh and point-cloud obstacles, depth cameras.

::

    [[obstacles]]
    type = "mesh"                    # an STL, OBJ or PLY file, relative to the scenario file
    file = "shelf.stl"
    position = [0.55, 0.0, 0.0]      # [m], world position of the mesh frame
    rpy = [0.0, 0.0, 1.5708]         # [rad], world-from-mesh
    scale = 1.0                      # uniform, applied first (e.g. 0.001 for a file in millimetres)

    [[obstacles]]
    type = "points"                  # an (N, 3) .npy array or the vertices of a .ply file [m], world frame
    file = "scan.npy"
    radius = 0.01                    # [m] around each point

    [[cameras]]                      # a simulated depth camera; with one, the flow sees no obstacle geometry,
    name = "front"                   # only the point cloud of the last depth image
    position = [1.2, -0.6, 0.9]      # [m]
    look_at = [0.42, -0.16, 0.25]    # [m], the point at the image centre (the image's up is world +z)
    fovy_deg = 50.0                  # vertical field of view; fx = fy = (height / 2) / tan(fovy / 2)
    width = 160                      # [px]
    height = 120                     # [px]
    rate_hz = 30.0                   # depth images per second of simulated time
    max_range_m = 3.0                # returns beyond this are dropped
    stride = 1                       # keep every stride-th pixel each way
    point_radius_m = 0.01            # radius of the cloud's points

Obstacles seen by a camera are rendered from MuJoCo's depth buffer (obstacle geoms only: neither the robot
nor the floor are in the image).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Vec3 = tuple[float, float, float]
Positive = Annotated[float, Field(gt=0)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class MeshSpec(_Model):
    """A triangle-mesh obstacle read from ``file`` (STL, OBJ or PLY; relative to the scenario file)."""

    type: Literal["mesh"]
    file: str = Field(min_length=1)
    position: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    scale: Positive = 1.0
    name: str = ""

    @property
    def motion(self) -> None:
        """Meshes do not move."""
        return None


class PointsSpec(_Model):
    """A point-cloud obstacle read from ``file`` (``.npy`` (N, 3) or ``.ply``; relative to the scenario)."""

    type: Literal["points"]
    file: str = Field(min_length=1)
    radius: Positive = 0.01
    name: str = ""

    @property
    def motion(self) -> None:
        """Clouds from files do not move."""
        return None


class CameraSpec(_Model):
    """A simulated depth camera (see the module docstring)."""

    name: str = "camera"
    position: Vec3
    look_at: Vec3
    fovy_deg: Annotated[float, Field(gt=1, lt=179)] = 50.0
    width: Annotated[int, Field(ge=8, le=1024)] = 160
    height: Annotated[int, Field(ge=8, le=1024)] = 120
    rate_hz: Annotated[float, Field(gt=0, le=1000)] = 30.0
    max_range_m: Positive = 3.0
    stride: Annotated[int, Field(ge=1, le=16)] = 1
    point_radius_m: Positive = 0.01

    @model_validator(mode="after")
    def _looks_somewhere(self) -> CameraSpec:
        if math.dist(self.position, self.look_at) < 1e-6:
            raise ValueError("'look_at' must differ from 'position'")
        return self
