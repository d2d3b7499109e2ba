"""Simulated depth cameras: MuJoCo renders the obstacles' depth, the collision leaf gets the point cloud.

Each ``[[cameras]]`` entry (:class:`scenarios.schema_world.CameraSpec`) is a free MuJoCo camera at
``position`` looking at ``look_at`` (image up = world ``+z``), with vertical field of view ``fovy_deg``.
Every ``1 / rate_hz`` seconds of simulated time each camera renders the depth buffer offscreen (EGL, else
OSMesa), linearized to the depth along the optical axis [m]:

    d = near / (1 - z (1 - near / far)),   z the depth-buffer value in [0, 1],

and :func:`rmp.geometry.point_cloud.depth_points` (as :meth:`rmp.geometry.PointCloud.from_depth`)
back-projects it with ``fx = fy = (height / 2) / tan(fovy / 2)``, ``cx = (width - 1) / 2``,
``cy = (height - 1) / 2`` and the pose MuJoCo rendered from (the average of its two eyes).
Only the obstacle geom group (:data:`robots.mujoco_model.OBSTACLE_GROUP`) is drawn, opaque: the robot and
the floor are not in the image, so the robot is never seen as an obstacle (nor does it occlude one). The
clouds of all cameras are merged and replace the collision leaf's obstacles; the flow never sees the true
geometry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from rmp.geometry import PointCloud
from rmp.geometry.point_cloud import depth_points
from robots.mujoco_model import OBSTACLE_GROUP


def camera_angles(position, look_at) -> tuple[float, float, float]:
    """``(distance [m], azimuth [deg], elevation [deg])`` of a MuJoCo free camera at ``position``."""
    forward = np.asarray(look_at, float) - np.asarray(position, float)
    distance = float(np.linalg.norm(forward))
    forward /= distance
    azimuth = math.degrees(math.atan2(forward[1], forward[0]))
    elevation = math.degrees(math.asin(np.clip(forward[2], -1.0, 1.0)))
    return distance, azimuth, elevation


class DepthCameras:
    """The depth cameras of a scenario, rendering from the simulator's model and data.

    Args:
        model: the simulator's MuJoCo model.
        specs: the scenario's cameras.

    Raises:
        viz.errors.VizUnavailable: no offscreen OpenGL backend works.

    """

    def __init__(self, model: mujoco.MjModel, specs: Sequence):
        from viz.errors import VizUnavailable
        from viz.gl import NoContextError as _NoContextError
        from viz.gl import gl_context as _gl_context

        self.model, self.specs = model, list(specs)
        width = max(spec.width for spec in self.specs)
        height = max(spec.height for spec in self.specs)
        model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
        model.vis.global_.offheight = max(height, model.vis.global_.offheight)
        try:
            self._context = _gl_context(model.vis.global_.offwidth, model.vis.global_.offheight)
        except _NoContextError as error:
            raise VizUnavailable(f"no offscreen OpenGL for the depth cameras ({error})") from error
        samples = model.vis.quality.offsamples
        model.vis.quality.offsamples = 0  # one depth sample per pixel, at its centre
        try:
            self._render = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        finally:
            model.vis.quality.offsamples = samples
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._render)
        self._scene = mujoco.MjvScene(model, maxgeom=1000)
        for flag in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX", "mjRND_FOG", "mjRND_HAZE"):
            self._scene.flags[getattr(mujoco.mjtRndFlag, flag)] = 0  # depth only: skip the costly passes
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[OBSTACLE_GROUP] = 1
        self._option.sitegroup[:] = 0
        self._next = 0.0
        self.last: PointCloud | None = None
        self.frames = 0

    def due(self, t: float) -> bool:
        """Whether a new frame is due at simulated time ``t`` [s] (every camera shares the first's rate)."""
        return t >= self._next - 1e-12

    def capture(self, data: mujoco.MjData, t: float) -> PointCloud:
        """Render every camera at the current kinematics and return the merged cloud."""
        clouds = [self._capture_one(spec, data) for spec in self.specs]
        self._next = t + 1.0 / self.specs[0].rate_hz
        points = np.concatenate([c[0] for c in clouds]) if clouds else np.zeros((0, 3))
        self.last = PointCloud(points, radius=self.specs[0].point_radius_m)
        self.frames += 1
        return self.last

    def _capture_one(self, spec, data) -> tuple[np.ndarray]:
        model, scene = self.model, self._scene
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = spec.look_at
        camera.distance, camera.azimuth, camera.elevation = camera_angles(spec.position, spec.look_at)
        fovy = model.vis.global_.fovy
        model.vis.global_.fovy = spec.fovy_deg
        try:
            mujoco.mjv_updateScene(model, data, self._option, None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
            for i in range(scene.ngeom):  # transparent geoms write no depth: the camera sees them opaque
                scene.geoms[i].rgba[3] = 1.0
            viewport = mujoco.MjrRect(0, 0, spec.width, spec.height)
            mujoco.mjr_render(viewport, scene, self._render)
            zbuffer = np.empty((spec.height, spec.width), dtype=np.float32)
            mujoco.mjr_readPixels(None, zbuffer, viewport, self._render)
        finally:
            model.vis.global_.fovy = fovy
        extent = model.stat.extent
        near, far = model.vis.map.znear * extent, model.vis.map.zfar * extent
        depth = near / (1.0 - np.flipud(zbuffer).astype(float) * (1.0 - near / far))
        eye = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])  # mono: the eyes' average
        forward, up = np.asarray(eye.forward, float), np.asarray(eye.up, float)
        pose = np.eye(4)
        pose[:3, 0], pose[:3, 1], pose[:3, 2] = np.cross(forward, up), -up, forward
        pose[:3, 3] = eye.pos
        fy = 0.5 * spec.height / math.tan(math.radians(spec.fovy_deg) / 2.0)
        intrinsics = (fy, fy, (spec.width - 1) / 2.0, (spec.height - 1) / 2.0)
        limit = min(spec.max_range_m, 0.999 * far)
        return (depth_points(depth, intrinsics, pose, stride=spec.stride, max_depth_m=limit),)

    def close(self) -> None:
        """Free the GL resources."""
        self._render.free()
        self._context.free()
