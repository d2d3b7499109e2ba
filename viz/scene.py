"""The drawn scene of a run: robot, obstacles, targets, control spheres, the tool's trace, the dominant leaf.

Layout of the meshcat tree (every path under meshcat's root ``/meshcat``)::

    <robot name>/visuals/...      Pinocchio's MeshcatVisualizer (visual meshes)
    rmp/obstacles/<i>/body        obstacle i (orange)
    rmp/obstacles/<i>/highlight   red shell, shown while the collision leaf dominates and i is the nearest
    rmp/targets/<i>/marker        target i: a small sphere, and a triad if it has an orientation
    rmp/targets/<i>/active        green halo around the target being tracked
    rmp/spheres/<k>               control sphere k (toggle the group ``rmp/spheres``)
    rmp/trace                     the tool's path

The whole tree (and meshcat's grid and axes) is shifted so that the framed view's look-at point is the
page's origin, which the camera orbits (:meth:`Scene.frame`).

Geometry goes to the real viewer once (:meth:`Scene.load`); poses and visibility go to a *sink* every
display frame (:meth:`Scene.draw`), which is either the live viewer or an animation keyframe.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from viz import shapes

OBSTACLE_COLOR = 0xF08C28
HIGHLIGHT_COLOR = 0xE02020
CLOUD_COLOR = 0x2878F0
TARGET_COLOR = 0x20B040
SPHERE_COLOR = 0x3080F0
TRACE_COLOR = 0x7030C0
HIGHLIGHT_SCALE = 1.06
TARGET_MARKER_RADIUS_M = 0.015
TARGET_HALO_RADIUS_M = 0.035
TRIAD_SCALE_M = 0.08
#: meshcat's camera: vertical field of view [deg], and the picture's width / height it is framed for.
CAMERA_FOVY_DEG = 75.0
CAMERA_ASPECT = 4.0 / 3.0
#: What is shifted by ``-lookat`` to put the framed view's look-at point at the page's origin.
SHIFTED_PATHS = ("/meshcat", "/Grid", "/Axes")
#: Poses of a run the recorded camera is framed on (evenly spaced over the run).
FRAMED_POSES = 8

COLLISION_LEAVES = ("collision_rmp",)


def _material(color: int, opacity: float = 1.0):
    import meshcat.geometry as mg

    if opacity < 1.0:
        return mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=True)
    return mg.MeshLambertMaterial(color=color)


def _drawable(collision: pin.GeometryModel) -> pin.GeometryModel:
    """A copy of the primitives (boxes, cylinders, spheres, capsules) of a collision model, to draw."""
    import coal

    drawn = pin.GeometryModel()
    for geometry in collision.geometryObjects:
        if isinstance(geometry.geometry, coal.Box | coal.Cylinder | coal.Sphere | coal.Capsule):
            copy = geometry.copy()
            copy.meshColor = np.array([0.85, 0.85, 0.88, 1.0])
            drawn.addGeometryObject(copy)
    return drawn


class Scene:
    """Draw one run of ``robot`` into the meshcat visualizer ``vis``.

    Args:
        vis: a ``meshcat.Visualizer`` (live or offline).
        robot: the robot (its ``visual_model`` is drawn; the collision hulls are not loaded).
        show_spheres: whether the control spheres are visible at first (toggle with :meth:`show_spheres`).

    """

    def __init__(self, vis, robot, *, show_spheres: bool = True):
        from pinocchio.visualize import MeshcatVisualizer

        self.vis = vis
        self.robot = robot
        visual = robot.visual_model
        if not len(visual.geometryObjects):  # a URDF without <visual>: draw its collision primitives
            visual = _drawable(robot.collision_model)
        self.pinviz = MeshcatVisualizer(robot.model, pin.GeometryModel(), visual)
        self.pinviz.initViewer(viewer=vis)
        self.pinviz.loadViewerModel(rootNodeName=robot.name)
        self.data = self.pinviz.data
        self.spheres_visible = bool(show_spheres)
        self.obstacle_keys: list[tuple | None] = []
        self.dominant_obstacle: int | None = None
        self.trace: list[np.ndarray] = []
        self.trace_frames: list[int] = []
        self.poses: list[np.ndarray] = []
        self.obstacles: list = []
        self.targets: list[np.ndarray] = []
        self.view = None

    # ----------------------------------------------------------------- the camera
    def frame(self, poses) -> None:
        """Aim the camera (:func:`viz.framing.frame_robot`) at the arm in ``poses``, obstacles, targets, path.

        meshcat's orbit controls always look at the origin of the page's world: the scene (``/meshcat``, with
        the grid and the axes) is shifted by ``-lookat`` so that the look-at point sits there, and the camera
        goes, in its y-up frame, to ``(x, z, -y)`` of the world offset ``-distance * forward``. Orbiting
        then turns about the look-at point.
        """
        from viz.framing import frame_robot

        marks = [np.zeros((0, 3)), *(t.reshape(1, 3) for t in self.targets), np.reshape(self.trace, (-1, 3))]
        view = frame_robot(
            self.robot,
            poses,
            self.obstacles,
            marks=np.concatenate(marks),
            aspect=CAMERA_ASPECT,
            fovy_deg=CAMERA_FOVY_DEG,
        ).view
        shift = shapes.homogeneous(np.eye(3), -np.asarray(view.lookat, dtype=float))
        for path in SHIFTED_PATHS:
            self.vis[path].set_transform(shift)
        offset = -view.distance_m * view.basis()[2]
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )
        self.view = view

    def frame_run(self) -> None:
        """Frame the camera on the run drawn so far: :data:`FRAMED_POSES` of its poses and its whole trace."""
        if not self.poses:
            return
        index = np.unique(np.linspace(0, len(self.poses) - 1, FRAMED_POSES).round().astype(int))
        self.frame([self.poses[i] for i in index])

    # ----------------------------------------------------------------- geometry, sent once
    def load(self, obstacles: Sequence, targets: Sequence[tuple[np.ndarray, np.ndarray | None]]) -> None:
        """Create the obstacle, target and control-sphere objects and point the camera at the robot."""
        import meshcat.geometry as mg

        self.obstacles = list(obstacles)
        self.targets = [np.asarray(position, dtype=float) for position, _ in targets]
        self.frame([self.robot.home])
        self._sync_obstacle_objects(obstacles)
        for i, (position, rotation) in enumerate(targets):
            node = self.vis[f"rmp/targets/{i}"]
            rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
            node.set_transform(shapes.homogeneous(rot, np.asarray(position, dtype=float)))
            node["marker/ball"].set_object(mg.Sphere(TARGET_MARKER_RADIUS_M), _material(TARGET_COLOR))
            if rotation is not None:
                node["marker/triad"].set_object(mg.triad(TRIAD_SCALE_M))
            node["active"].set_object(mg.Sphere(TARGET_HALO_RADIUS_M), _material(TARGET_COLOR, 0.35))
            node["active"].set_property("visible", False)
        for k, radius in enumerate(self.robot.spheres.radii):
            self.vis[f"rmp/spheres/{k}"].set_object(mg.Sphere(float(radius)), _material(SPHERE_COLOR, 0.3))
        self.vis["rmp/spheres"].set_property("visible", self.spheres_visible)

    def _sync_obstacle_objects(self, obstacles: Sequence) -> list[int]:
        """(Re)create obstacle objects whose shape changed; return the indices created now."""
        import meshcat.geometry as mg

        created = []
        for i, obstacle in enumerate(obstacles):
            key = shapes.shape_key(obstacle)
            if i < len(self.obstacle_keys) and self.obstacle_keys[i] == key:
                continue
            node = self.vis[f"rmp/obstacles/{i}"]
            geometry = shapes.geometry(obstacle)
            if isinstance(geometry, mg.PointsGeometry):  # a point cloud: points, no shell
                node["body"].set_object(mg.Points(geometry, mg.PointsMaterial(size=0.008, color=CLOUD_COLOR)))
                node["highlight"].set_object(
                    mg.Points(geometry, mg.PointsMaterial(size=0.012, color=HIGHLIGHT_COLOR))
                )
            else:
                node["body"].set_object(geometry, _material(OBSTACLE_COLOR, 0.85))
                node["highlight"].set_object(geometry, _material(HIGHLIGHT_COLOR, 0.6))
            node["highlight"].set_transform(np.diag([HIGHLIGHT_SCALE] * 3 + [1.0]))
            node["highlight"].set_property("visible", False)
            if i < len(self.obstacle_keys):
                self.obstacle_keys[i] = key
            else:
                self.obstacle_keys.append(key)
            created.append(i)
        return created

    def show_spheres(self, sink, flag: bool) -> None:
        """Show or hide the control spheres."""
        self.spheres_visible = bool(flag)
        sink.visible("rmp/spheres", self.spheres_visible)

    # ----------------------------------------------------------------- poses, every display frame
    def sphere_centers(self) -> np.ndarray:
        """World positions [m] of the control spheres at the last drawn configuration, shape ``(S, 3)``."""
        spheres = self.robot.spheres
        return np.array(
            [self.data.oMf[int(f)].act(c) for f, c in zip(spheres.frame_ids, spheres.centers, strict=True)]
        ).reshape(-1, 3)

    def _robot_points(self) -> tuple[np.ndarray, np.ndarray]:
        if len(self.robot.spheres):
            return self.sphere_centers(), self.robot.spheres.radii
        points = np.array([placement.translation for placement in self.data.oMi[1:]]).reshape(-1, 3)
        return points, np.zeros(len(points))

    def draw(
        self,
        sink,
        q: np.ndarray,
        obstacles: Sequence,
        ee_position: np.ndarray,
        active_target: int,
        dominant: str | None,
        n_targets: int,
    ) -> None:
        """Pose everything at configuration ``q`` and record the tool position ``ee_position`` [m]."""
        self._sync_obstacle_objects(obstacles)
        if not self.poses:  # the first frame: frame the camera on the start pose
            self.frame([np.asarray(q, dtype=float)])
        self.poses.append(np.array(q, dtype=float))
        self.pinviz.viewer = sink
        try:
            self.pinviz.display(np.asarray(q, dtype=float))
        finally:
            self.pinviz.viewer = self.vis
        pin.updateFramePlacements(self.robot.model, self.data)
        for k, center in enumerate(self.sphere_centers()):
            sink.transform(f"rmp/spheres/{k}", shapes.homogeneous(np.eye(3), center))
        for i, obstacle in enumerate(obstacles):
            sink.transform(f"rmp/obstacles/{i}", shapes.transform(obstacle))
            sink.visible(f"rmp/obstacles/{i}", True)
        for i in range(len(obstacles), len(self.obstacle_keys)):
            sink.visible(f"rmp/obstacles/{i}", False)
        self.dominant_obstacle = None
        if dominant in COLLISION_LEAVES:
            points, radii = self._robot_points()
            self.dominant_obstacle = shapes.nearest(points, radii, list(obstacles))
        for i in range(len(self.obstacle_keys)):
            sink.visible(f"rmp/obstacles/{i}/highlight", i == self.dominant_obstacle)
        for i in range(n_targets):
            sink.visible(f"rmp/targets/{i}/active", i == active_target)
        self.trace.append(np.array(ee_position, dtype=float).reshape(3))

    def draw_trace(self, path: str = "rmp/trace", points: np.ndarray | None = None) -> None:
        """Draw ``points`` (default: the whole trace so far, shape ``(N, 3)`` [m]) as a line at ``path``."""
        import meshcat.geometry as mg

        points = np.asarray(self.trace if points is None else points, dtype=float).reshape(-1, 3)
        if len(points) < 2:
            return
        line = mg.Line(
            mg.PointsGeometry(points.T.astype(np.float32)), mg.LineBasicMaterial(color=TRACE_COLOR)
        )
        self.vis[path].set_object(line)
