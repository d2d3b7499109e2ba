"""The true clearance of a run: the robot's collision meshes against the world's obstacles, by coal.

``min_clearance_m`` measures the controller's picture (its control spheres against the obstacles it is
given); the *true* clearance measures the robot itself: every link's collision geometry
(``Robot.collision_model``, convex hulls of the link meshes) against every obstacle of the world as the
simulator has it, by ``coal.distance``, every ``every`` control ticks. Obstacles become coal objects:

- sphere, box, capsule, plane: ``coal.Sphere``, ``coal.Box``, ``coal.Capsule``, ``coal.Halfspace``;
- mesh: its triangles as a ``coal.BVHModelOBBRSS`` (the exact, non-convex surface);
- point cloud: the convex hull of its points, grown by nothing (what MuJoCo collides too).

With a depth camera the world keeps its true obstacles, so this is the clearance the camera's cloud did or
did not protect. A negative value is a penetration depth (as far as coal reports one).
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from rmp.geometry import Box, Capsule, Mesh, Plane, PointCloud, Sphere
from robots.mujoco_model import obstacle_pose

#: control ticks between two true-clearance checks (10 ms at 1 kHz)
DEFAULT_EVERY = 10


def coal_obstacle(obstacle) -> tuple[coal.CollisionGeometry, coal.Transform3s]:
    """The coal geometry of an obstacle and its world placement."""
    position, rotation = obstacle_pose(obstacle)
    placement = coal.Transform3s(np.asarray(rotation, float), np.asarray(position, float))
    if isinstance(obstacle, Sphere):
        return coal.Sphere(obstacle.radius), placement
    if isinstance(obstacle, Box):
        return coal.Box(*(2.0 * np.asarray(obstacle.half_extents))), placement
    if isinstance(obstacle, Capsule):
        return coal.Capsule(obstacle.radius, float(np.linalg.norm(obstacle.b - obstacle.a))), placement
    if isinstance(obstacle, Plane):
        return coal.Halfspace(np.asarray(obstacle.normal, float), float(obstacle.offset)), coal.Transform3s()
    if isinstance(obstacle, Mesh):
        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(len(obstacle.faces), len(obstacle.vertices))
        bvh.addVertices(np.asarray(obstacle.vertices, float))
        bvh.addTriangles(np.asarray(obstacle.faces, dtype=np.int64))
        bvh.endModel()
        return bvh, coal.Transform3s()
    if isinstance(obstacle, PointCloud):
        points = [np.asarray(p, float) for p in obstacle.points]
        return coal.Convex.convexHull(points, False, None), coal.Transform3s()
    raise TypeError(f"no coal geometry for a {type(obstacle).__name__}")


class TrueClearance:
    """Smallest distance [m] between the robot's collision geometry and obstacles (module docstring).

    Args:
        robot: the loaded robot.
        obstacles: the world's obstacles (primitives, meshes, clouds) at their initial poses.

    """

    def __init__(self, robot, obstacles):
        self._model, self._geometry = robot.model, robot.collision_model
        self._data, self._gdata = pin.Data(self._model), pin.GeometryData(self._geometry)
        self._links = [g.geometry for g in self._geometry.geometryObjects]
        self._obstacles = [coal_obstacle(ob) for ob in obstacles]
        self._request, self._result = coal.DistanceRequest(), coal.DistanceResult()

    def move(self, index: int, obstacle) -> None:
        """Pose obstacle ``index`` like ``obstacle`` (a moved primitive; the shape stays)."""
        geometry, _ = self._obstacles[index]
        self._obstacles[index] = (geometry, coal_obstacle(obstacle)[1])

    def __call__(self, q) -> float:
        """The smallest link/obstacle distance [m] at configuration ``q`` (``inf`` without obstacles)."""
        if not self._obstacles:
            return math.inf
        pin.updateGeometryPlacements(
            self._model, self._data, self._geometry, self._gdata, np.asarray(q, float)
        )
        best = math.inf
        for link, placement in zip(self._links, self._gdata.oMg, strict=True):
            link_placement = coal.Transform3s(placement.rotation, placement.translation)
            for geometry, where in self._obstacles:
                self._result.clear()
                distance = coal.distance(link, link_placement, geometry, where, self._request, self._result)
                best = min(best, float(distance))
        return best
