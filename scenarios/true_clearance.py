"""The true clearance of a run: the robot's collision meshes against the world's obstacles, by coal.

``min_clearance_m`` measures the controller's picture (its control spheres against the obstacles it is
given); the *true* clearance measures the robot itself: every link's collision geometry
(``Robot.collision_model``, convex hulls of the link meshes) against every obstacle of the world as the
simulator has it, by ``coal.distance``, every ``every`` control ticks. Obstacles become coal objects:

- sphere, box, capsule, plane: ``coal.Sphere``, ``coal.Box``, ``coal.Capsule``, ``coal.Halfspace``;
- mesh: its triangles as a ``coal.BVHModelOBBRSS`` (the exact, non-convex surface), one per connected piece;
- point cloud: the convex hull of its points, grown by nothing (what MuJoCo collides too).

With a depth camera the world keeps its true obstacles, so this is the clearance the camera's cloud did or
did not protect. A negative value is a penetration depth (as far as coal reports one).

The minimum is exact, but coal does not run on every pair: every link and obstacle has a bounding capsule
(:mod:`rmp.maps.capsule_bounds`; a plane bounds a capsule by its ends' heights above it), the pairs are
taken in the order of their capsule bounds, and the search stops at the first pair whose bound is positive
and above the smallest distance found so far by :data:`SKIP_MARGIN_M` (coal's tolerance). Every skipped
pair is farther than that, so the result is the minimum over all pairs.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from rmp.geometry import Box, Capsule, Mesh, Plane, PointCloud, Sphere
from rmp.kinematics import Kinematics
from rmp.maps.capsule_bounds import bounding_capsule
from rmp.maps.culled_distance import capsule_bounds
from robots.mujoco_model import obstacle_pose

#: control ticks between two true-clearance checks (10 ms at 1 kHz)
DEFAULT_EVERY = 10
#: a pair is skipped only if its capsule bound exceeds the best distance so far by this much [m]
SKIP_MARGIN_M = 1e-5


def coal_placement(obstacle) -> coal.Transform3s:
    """The world placement of a sphere's, box's or capsule's coal geometry (:func:`obstacle_pose`)."""
    position, rotation = obstacle_pose(obstacle)
    return coal.Transform3s(np.asarray(rotation, float), np.asarray(position, float))


def coal_obstacle(obstacle) -> tuple[coal.CollisionGeometry, coal.Transform3s]:
    """The coal geometry of an obstacle and its world placement."""
    placement = coal_placement(obstacle)
    if isinstance(obstacle, Sphere):
        return coal.Sphere(obstacle.radius), placement
    if isinstance(obstacle, Box):
        return coal.Box(*(2.0 * np.asarray(obstacle.half_extents))), placement
    if isinstance(obstacle, Capsule):
        return coal.Capsule(obstacle.radius, float(np.linalg.norm(obstacle.b - obstacle.a))), placement
    if isinstance(obstacle, Plane):
        return coal.Halfspace(np.asarray(obstacle.normal, float), float(obstacle.offset)), coal.Transform3s()
    if isinstance(obstacle, Mesh):
        return _triangles(obstacle.vertices, obstacle.faces), coal.Transform3s()
    if isinstance(obstacle, PointCloud):
        points = [np.asarray(p, float) for p in obstacle.points]
        return coal.Convex.convexHull(points, False, None), coal.Transform3s()
    raise TypeError(f"no coal geometry for a {type(obstacle).__name__}")


def _triangles(vertices, faces) -> coal.BVHModelOBBRSS:
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(faces), len(vertices))
    bvh.addVertices(np.asarray(vertices, float))
    bvh.addTriangles(np.asarray(faces, dtype=np.int64))
    bvh.endModel()
    return bvh


def coal_pieces(obstacle) -> list[tuple[coal.CollisionGeometry, coal.Transform3s]]:
    """An obstacle's coal geometries: one per connected piece of a mesh, else :func:`coal_obstacle`'s one.

    The distance to a mesh is the smallest over its pieces (:meth:`rmp.geometry.Mesh.components`, e.g. a
    shelf's boards); apart, each piece has its own bounding capsule, so far pieces are skipped, and a
    smaller tree.
    """
    if isinstance(obstacle, Mesh):
        return [(_triangles(v, f), coal.Transform3s()) for v, f in obstacle.components()]
    return [coal_obstacle(obstacle)]


class TrueClearance:
    """Smallest distance [m] between the robot's collision geometry and obstacles (module docstring).

    Args:
        robot: the loaded robot.
        obstacles: the world's obstacles (primitives, meshes, clouds) at their initial poses.

    """

    def __init__(self, robot, obstacles):
        self._model, self._geometry = robot.model, robot.collision_model
        self._data, self._gdata = pin.Data(self._model), pin.GeometryData(self._geometry)
        objects = self._geometry.geometryObjects
        self._links = [g.geometry for g in objects]
        self._placed = list(self._gdata.oMg)  # the links' world placements: live references into the data
        pieces = [coal_pieces(ob) for ob in obstacles]  # obstacle i is row i; a mesh's other pieces follow
        self._obstacles = [first for first, *_ in pieces] + [more for _, *rest in pieces for more in rest]
        self._request, self._result = coal.DistanceRequest(), coal.DistanceResult()
        self._kinematics = Kinematics(self._model)
        self._zero = np.zeros(self._model.nv)
        L, O = len(objects), len(self._obstacles)  # noqa: E741
        self._planes = [o for o, (g, _) in enumerate(self._obstacles) if isinstance(g, coal.Halfspace)]
        solid = [o for o in range(O) if o not in self._planes]
        self._local = [  # (a, b, r) in the obstacle frame; planes are bounded on their own
            (np.zeros(3), np.zeros(3), 0.0) if o in self._planes else bounding_capsule(g)
            for o, (g, _) in enumerate(self._obstacles)
        ]
        self._point = [a.tobytes() == b.tobytes() for a, b, _ in self._local]  # a sphere's: both ends one
        self._joints = np.array([g.parentJoint for g in objects] + [0] * O, dtype=np.int64)
        self._ends = np.zeros((L + O, 2, 3))
        self._radii = np.zeros(L + O)
        for i, g in enumerate(objects):
            a, b, r = bounding_capsule(g.geometry)
            self._ends[i, 0], self._ends[i, 1], self._radii[i] = g.placement.act(a), g.placement.act(b), r
        for o in range(O):
            self._place(o)
        pairs = [(i, o) for o in solid for i in range(L)]
        self._pair_link = np.array([i for i, _ in pairs], dtype=np.int64)
        self._pair_obstacle = np.array([o for _, o in pairs], dtype=np.int64)
        self._pair_row = self._pair_obstacle + L  # the obstacles' rows of the capsule arrays
        self._world = np.zeros((L + O, 2, 3))
        self._bounds = np.zeros(len(pairs))
        self._candidates = np.zeros(len(pairs), dtype=np.int64)
        self._moves: dict = {}  # obstacle index -> its last moved primitive, placed at the next call

    def _place(self, index: int) -> None:
        """Put obstacle ``index``'s bounding capsule at its current placement (world frame)."""
        a, b, r = self._local[index]
        placement = self._obstacles[index][1]
        rotation, translation = np.asarray(placement.getRotation()), np.asarray(placement.getTranslation())
        row = len(self._links) + index
        if self._point[index]:
            self._ends[row] = rotation @ a + translation
        else:
            self._ends[row, 0], self._ends[row, 1] = rotation @ a + translation, rotation @ b + translation
        self._radii[row] = r

    def move(self, index: int, obstacle) -> None:
        """Pose obstacle ``index`` like ``obstacle`` (a moved primitive; the shape stays).

        The pose is taken at the next call: a runner that moves an obstacle every control tick and measures
        every tenth pays for one placement per measurement, and the distances are those of the last pose.
        """
        self._moves[index] = obstacle

    def _apply_moves(self) -> None:
        """Place every obstacle moved since the last call at its last pose."""
        for index, obstacle in self._moves.items():
            if isinstance(obstacle, Plane):  # a half-space is built in world coordinates: a new one
                self._obstacles[index] = coal_obstacle(obstacle)
            else:  # this object's own placement, set in place to coal_placement(obstacle)
                position, rotation = obstacle_pose(obstacle)
                placement = self._obstacles[index][1]
                placement.setRotation(np.asarray(rotation, float))
                placement.setTranslation(np.asarray(position, float))
            self._place(index)
        self._moves.clear()

    def _pair_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Capsule lower bounds of every (link, obstacle) pair at ``q``: ``(bounds, links, obstacles)``."""
        kinematics = self._kinematics
        kinematics.compute(q, self._zero)
        L = len(self._links)
        capsule_bounds(
            kinematics.joint_placements(),
            self._joints,
            self._ends,
            self._radii,
            self._pair_link,
            self._pair_row,
            -np.inf,
            self._world,
            self._bounds,
            self._candidates,
        )
        if not self._planes:  # the buffers themselves: the next call overwrites them
            return self._bounds, self._pair_link, self._pair_obstacle
        bounds, links, obstacles = [self._bounds], [self._pair_link], [self._pair_obstacle]
        for o in self._planes:  # signed heights of the link capsules' ends above the plane
            plane = self._obstacles[o][0]
            normal, offset = np.asarray(plane.n, dtype=float), float(plane.d)
            heights = self._world[:L] @ normal - offset  # (L, 2)
            bounds.append(heights.min(axis=1) - self._radii[:L])
            links.append(np.arange(L))
            obstacles.append(np.full(L, o))
        return np.concatenate(bounds), np.concatenate(links), np.concatenate(obstacles)

    def __call__(self, q) -> float:
        """The smallest link/obstacle distance [m] at configuration ``q`` (``inf`` without obstacles)."""
        if not self._obstacles:
            return math.inf
        if self._moves:
            self._apply_moves()
        q = np.asarray(q, float)
        pin.updateGeometryPlacements(self._model, self._data, self._geometry, self._gdata, q)
        bounds, links, obstacles = self._pair_bounds(q)
        placed, shapes, request, result = self._placed, self._links, self._request, self._result
        best = math.inf
        for k in np.argsort(bounds, kind="stable").tolist():
            bound = float(bounds[k])
            if bound > 0.0 and bound >= best + SKIP_MARGIN_M:
                break  # this pair and every later one are farther than the best so far
            link = int(links[k])
            geometry, where = self._obstacles[int(obstacles[k])]
            result.clear()  # coal takes Pinocchio's placement as its Transform3s (the same numbers)
            distance = coal.distance(shapes[link], placed[link], geometry, where, request, result)
            best = min(best, float(distance))
        return best
