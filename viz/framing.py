"""Camera framing: a view that fits the robot, its obstacles, targets and path, with the arm in sight.

A :class:`View` is an orbit camera in MuJoCo's convention: it looks at ``lookat`` along the forward direction
``f = (cos e cos a, cos e sin a, sin e)`` (azimuth ``a``, elevation ``e``, both in degrees; ``e < 0`` looks
down) from ``position = lookat - distance f``; ``right = f x z / |f x z|``, ``up = right x f``.

:func:`frame` chooses one from what must be seen:

1. the subject: spheres ``(c_k, r_k)`` (the arm's control spheres at every shown pose, the targets, the
   tool's trace) and the corners of each obstacle's bounding box;
2. for each candidate azimuth (:data:`AZIMUTH_OFFSETS_DEG` around a preferred one, which looks at the scene
   from the front and a little to the side of the arm's base), the look-at point and the distance that fit
   the subject in the frustum (:func:`fit`);
3. the occlusion of each candidate (:func:`occluded`): the share of the arm's spheres whose point facing
   the camera is hidden by an obstacle (the segment from the camera to it passes inside one), plus half
   the share of hidden targets and trace points;
4. the candidate of least ``occlusion + ANGLE_COST * |offset| / 180 deg + HIGHER_COST * step -
   AREA_GAIN * area / largest area``, where ``step`` counts the higher elevations
   (:data:`HIGHER_ELEVATIONS_DEG`) and ``area`` is the obstacles' share of the picture: the preferred side,
   low, unless another view shows clearly more of the arm, or the obstacles face on.

Obstacles are :mod:`rmp.geometry` primitives, meshes and point clouds (planes are not framed: they have no
extent).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

#: Candidate azimuths, as offsets [deg] from the preferred one.
AZIMUTH_OFFSETS_DEG = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0, 120.0, -120.0, 150.0, -150.0, 180.0)
#: Preferred camera side: this many degrees to the right of looking straight at the scene from the front.
SIDE_DEG = 20.0
ELEVATION_DEG = -30.0
FOVY_DEG = 45.0
#: Share of the half-width and half-height left free around the subject.
MARGIN = 0.14
#: Cost of turning the camera half a turn away from the preferred side, in units of "the whole arm hidden".
ANGLE_COST = 0.25
#: Arm length [m] for which the marks (joint and target balls) have their nominal size (:func:`camera_scale`).
CAMERA_REFERENCE_LENGTH_M = 1.0
#: Higher elevations tried too [deg], each step costing :data:`HIGHER_COST` (a view from above sees past
#: walls that a low one does not).
HIGHER_ELEVATIONS_DEG = (-50.0,)
HIGHER_COST = 0.08
#: Reward for the obstacles' share of the picture (their projected bounding boxes), relative to the candidate
#: that shows them largest: a wall seen face on, not edge on.
AREA_GAIN = 0.15
#: Radius [m] of the ball around each joint origin that is framed with the arm (for a 1 m arm).
JOINT_RADIUS_M = 0.08
#: Spacing [m] of the points tested along a line of sight.
RAY_STEP_M = 0.02


class View(NamedTuple):
    """An orbit camera (module docstring): ``lookat`` [m], ``distance_m``, angles and vertical fov [deg]."""

    lookat: np.ndarray
    distance_m: float
    azimuth_deg: float
    elevation_deg: float
    fovy_deg: float = FOVY_DEG

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit ``right``, ``up`` and ``forward`` vectors (3,) of the camera in the world."""
        return basis(self.azimuth_deg, self.elevation_deg)

    @property
    def position(self) -> np.ndarray:
        """The camera's position [m]: ``lookat - distance * forward``."""
        return np.asarray(self.lookat, dtype=float) - self.distance_m * self.basis()[2]

    def project(self, points: np.ndarray, aspect: float) -> np.ndarray:
        """Normalized image coordinates (N, 2) of ``points`` (N, 3): ``|u|, |v| <= 1`` is in the picture.

        ``u`` grows to the right and ``v`` upwards; ``aspect`` is width / height.
        """
        right, up, forward = self.basis()
        relative = np.asarray(points, dtype=float).reshape(-1, 3) - self.position
        depth = relative @ forward
        tan_v = np.tan(np.radians(self.fovy_deg) / 2.0)
        return np.stack(
            [relative @ right / (depth * tan_v * aspect), relative @ up / (depth * tan_v)], axis=1
        )


class Framing(NamedTuple):
    """The chosen view, and every candidate with its occlusion score (for reports and tests)."""

    view: View
    candidates: list[tuple[View, float]]


def basis(azimuth_deg: float, elevation_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``right``, ``up``, ``forward`` unit vectors of a camera with these angles (module docstring)."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    forward = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return right, np.cross(right, forward), forward


def obstacle_corners(obstacle) -> np.ndarray:
    """The 8 corners (8, 3) [m] of the world bounding box of ``obstacle`` (none (0, 3) for a plane)."""
    from rmp.geometry import Box, Capsule, Mesh, PointCloud, Sphere

    if isinstance(obstacle, Sphere):
        low, high = obstacle.center - obstacle.radius, obstacle.center + obstacle.radius
    elif isinstance(obstacle, Box):
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
        return obstacle.center + (signs * obstacle.half_extents) @ obstacle.rotation.T
    elif isinstance(obstacle, Capsule):
        ends = np.stack([obstacle.a, obstacle.b])
        low, high = ends.min(axis=0) - obstacle.radius, ends.max(axis=0) + obstacle.radius
    elif isinstance(obstacle, Mesh):
        low, high = obstacle.bounds
    elif isinstance(obstacle, PointCloud) and len(obstacle):
        low = obstacle.points.min(axis=0) - obstacle.radius
        high = obstacle.points.max(axis=0) + obstacle.radius
    else:
        return np.zeros((0, 3))
    xs, ys, zs = zip(low, high, strict=True)
    return np.array([[x, y, z] for x in xs for y in ys for z in zs])


def signed_distances(points: np.ndarray, obstacles: Sequence) -> np.ndarray:
    """Signed distance (P, O) [m] of every point to every obstacle (negative inside)."""
    from rmp.geometry import Mesh, PointCloud
    from rmp.geometry.obstacle_set import ObstacleSet

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    phi = np.full((len(points), len(obstacles)), np.inf)
    simple = [i for i, ob in enumerate(obstacles) if not isinstance(ob, Mesh | PointCloud)]
    if simple and len(points):
        phi[:, simple] = ObstacleSet([obstacles[i] for i in simple]).distances(points)
    for i, ob in enumerate(obstacles):
        if isinstance(ob, Mesh | PointCloud) and len(points) and (not isinstance(ob, PointCloud) or len(ob)):
            phi[:, i] = ob.distances(points)
    return phi


def occluded(camera: np.ndarray, points: np.ndarray, obstacles: Sequence) -> np.ndarray:
    """Whether each of ``points`` (N, 3) is hidden from ``camera`` (3,) by an obstacle, shape ``(N,)``.

    The line of sight is sampled every :data:`RAY_STEP_M` from the camera up to 1 cm before the point; the
    point is hidden if a sample lies inside an obstacle (signed distance below zero).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if not len(points) or not len(obstacles):
        return np.zeros(len(points), dtype=bool)
    rays = points - np.asarray(camera, dtype=float)
    length = np.linalg.norm(rays, axis=1)
    steps = int(np.ceil(length.max() / RAY_STEP_M))
    fractions = np.linspace(0.0, 1.0, steps + 1)[None, :] * np.maximum(length - 0.01, 0.0)[:, None]
    samples = camera + rays[:, None, :] / np.maximum(length, 1e-9)[:, None, None] * fractions[..., None]
    phi = signed_distances(samples.reshape(-1, 3), obstacles).min(axis=1, initial=np.inf)
    return (phi.reshape(len(points), -1) < 0.0).any(axis=1)


def fit(
    centers: np.ndarray,
    radii: np.ndarray,
    azimuth_deg: float,
    elevation_deg: float,
    *,
    fovy_deg: float = FOVY_DEG,
    aspect: float = 4.0 / 3.0,
    margin: float = MARGIN,
) -> View:
    """The view at these angles whose frustum holds every sphere ``(centers, radii)`` with ``margin`` free.

    For the look-at point ``l`` and a sphere at ``l + x right + y up + z forward``, the camera at distance
    ``d`` sees it inside the frame if ``|x| + r <= s_h (d + z)`` and ``|y| + r <= s_v (d + z)`` with
    ``s_v = (1 - margin) tan(fovy / 2)`` and ``s_h = aspect s_v``: ``d`` is the largest of
    ``(|x| + r) / s_h - z`` and ``(|y| + r) / s_v - z``. The look-at point starts at the centre of the
    bounding box and is moved twice to centre the projected extent.
    """
    centers = np.asarray(centers, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    right, up, forward = basis(azimuth_deg, elevation_deg)
    s_v = (1.0 - margin) * np.tan(np.radians(fovy_deg) / 2.0)
    s_h = aspect * s_v
    low, high = (centers - radii[:, None]).min(axis=0), (centers + radii[:, None]).max(axis=0)
    lookat = 0.5 * (low + high)
    for _ in range(3):
        relative = centers - lookat
        x, y, z = relative @ right, relative @ up, relative @ forward
        distance = float(
            max(np.max((np.abs(x) + radii) / s_h - z), np.max((np.abs(y) + radii) / s_v - z), 0.2)
        )
        depth = distance + z
        u_low, u_high = np.min((x - radii) / depth), np.max((x + radii) / depth)
        v_low, v_high = np.min((y - radii) / depth), np.max((y + radii) / depth)
        lookat = lookat + distance * (0.5 * (u_low + u_high) * right + 0.5 * (v_low + v_high) * up)
    relative = centers - lookat
    x, y, z = relative @ right, relative @ up, relative @ forward
    distance = float(max(np.max((np.abs(x) + radii) / s_h - z), np.max((np.abs(y) + radii) / s_v - z), 0.2))
    return View(lookat, distance, float(azimuth_deg), float(elevation_deg), float(fovy_deg))


def preferred_azimuth(center: np.ndarray) -> float:
    """Azimuth [deg] that looks at ``center`` from the front of the arm's base (at the origin), turned right.

    The camera sits on the side of ``center`` away from the base axis, :data:`SIDE_DEG` to the right.
    """
    heading = np.degrees(np.arctan2(center[1], center[0])) if np.hypot(*center[:2]) > 1e-6 else 0.0
    return float((heading + 180.0 - SIDE_DEG) % 360.0)


def frame(
    arm_centers: np.ndarray,
    arm_radii: np.ndarray,
    obstacles: Sequence = (),
    *,
    marks: np.ndarray | None = None,
    mark_radii: np.ndarray | None = None,
    aspect: float = 4.0 / 3.0,
    elevation_deg: float = ELEVATION_DEG,
    fovy_deg: float = FOVY_DEG,
    azimuth_deg: float | None = None,
) -> Framing:
    """Choose the view of the arm's spheres, the ``marks`` (targets, trace) and ``obstacles`` (module doc).

    Args:
        arm_centers: the arm's sphere centres (S, 3) [m] at every pose to be seen.
        arm_radii: their radii (S,) [m].
        obstacles: obstacles to frame and to look past.
        marks: other points to frame and keep in sight (M, 3) [m]: targets, the tool's trace.
        mark_radii: their radii (M,) [m] (zero if omitted).
        aspect: picture width / height.
        elevation_deg: the camera's elevation [deg].
        fovy_deg: vertical field of view [deg].
        azimuth_deg: a fixed azimuth [deg] instead of the search.

    Returns:
        The chosen view and every candidate with its score.

    """
    arm_centers = np.asarray(arm_centers, dtype=float).reshape(-1, 3)
    arm_radii = np.asarray(arm_radii, dtype=float).reshape(-1)
    marks = np.zeros((0, 3)) if marks is None else np.asarray(marks, dtype=float).reshape(-1, 3)
    mark_radii = np.zeros(len(marks)) if mark_radii is None else np.asarray(mark_radii, dtype=float)
    corner_sets = [obstacle_corners(ob) for ob in obstacles]
    corners = np.concatenate([np.zeros((0, 3)), *corner_sets])
    centers = np.concatenate([arm_centers, marks, corners])
    radii = np.concatenate([arm_radii, mark_radii, np.zeros(len(corners))])
    if not len(centers):
        centers, radii = np.zeros((1, 3)), np.array([0.5])
    if azimuth_deg is not None:
        view = fit(centers, radii, azimuth_deg, elevation_deg, fovy_deg=fovy_deg, aspect=aspect)
        return Framing(view, [(view, 0.0)])
    preferred = preferred_azimuth(0.5 * (centers.min(axis=0) + centers.max(axis=0)))
    views, costs, areas = [], [], []
    for k, elevation in enumerate((elevation_deg, *HIGHER_ELEVATIONS_DEG)):
        for offset in AZIMUTH_OFFSETS_DEG:
            azimuth = (preferred + offset) % 360.0
            view = fit(centers, radii, azimuth, elevation, fovy_deg=fovy_deg, aspect=aspect)
            score = occlusion(view, arm_centers, arm_radii, _thinned(marks), obstacles)
            views.append(view)
            costs.append(score + ANGLE_COST * abs(offset) / 180.0 + HIGHER_COST * k)
            areas.append(sum(_shown_area(view, c, aspect) for c in corner_sets))
    largest = max(areas) if areas and max(areas) > 0 else 1.0
    scores = [cost - AREA_GAIN * area / largest for cost, area in zip(costs, areas, strict=True)]
    best = int(np.argmin(scores))
    return Framing(views[best], list(zip(views, scores, strict=True)))


def _shown_area(view: View, corners: np.ndarray, aspect: float) -> float:
    """Area of the picture's part [share of the picture] covered by the box around the projected corners."""
    if not len(corners):
        return 0.0
    uv = np.clip(view.project(corners, aspect), -1.0, 1.0)
    return float(np.prod(uv.max(axis=0) - uv.min(axis=0)) / 4.0)


def occlusion(view: View, arm_centers, arm_radii, marks, obstacles: Sequence) -> float:
    """Share of the arm's spheres hidden by obstacles plus half the share of hidden ``marks``, at ``view``.

    A sphere is tested at its point facing the camera (``c - r u``, ``u`` the unit ray to the centre).
    """
    camera = view.position
    rays = arm_centers - camera
    facing = arm_centers - arm_radii[:, None] * rays / np.linalg.norm(rays, axis=1, keepdims=True)
    score = float(occluded(camera, facing, obstacles).mean()) if len(facing) else 0.0
    if len(marks):
        score += 0.5 * float(occluded(camera, marks, obstacles).mean())
    return score


def _thinned(points: np.ndarray, most: int = 64) -> np.ndarray:
    """At most ``most`` of ``points``, evenly spaced in their order."""
    if len(points) <= most:
        return points
    return points[np.linspace(0, len(points) - 1, most).round().astype(int)]


def sphere_world(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World centres [m] ``(S, 3)`` and radii ``(S,)`` of ``robot``'s control spheres at ``q``.

    A robot without spheres gives its joint origins with radius 5 cm.
    """
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    spheres = robot.spheres
    if not len(spheres):
        origins = np.array([placement.translation for placement in data.oMi[1:]]).reshape(-1, 3)
        return origins, np.full(len(origins), 0.05)
    centers = [data.oMf[int(f)].act(c) for f, c in zip(spheres.frame_ids, spheres.centers, strict=True)]
    return np.array(centers).reshape(-1, 3), np.asarray(spheres.radii, dtype=float)


def frame_robot(robot, poses: Sequence[np.ndarray], obstacles: Sequence = (), **options) -> Framing:
    """:func:`frame` for ``robot``'s control spheres at every configuration of ``poses``.

    The joint origins (and the base, at the world origin) are framed too, with :data:`JOINT_RADIUS_M`
    times :func:`camera_scale`: a base link without control spheres stays in the picture.
    ``options`` are those of :func:`frame` (``marks``, ``mark_radii``, ``aspect``, ...).
    """
    import pinocchio as pin

    spheres = [sphere_world(robot, q) for q in poses]
    data = robot.model.createData()
    for q in poses:
        pin.forwardKinematics(robot.model, data, np.asarray(q, dtype=float))
        origins = np.array([placement.translation for placement in data.oMi]).reshape(-1, 3)
        spheres.append((origins, np.full(len(origins), JOINT_RADIUS_M * camera_scale(robot))))
    centers = np.concatenate([np.zeros((0, 3)), *(c for c, _ in spheres)])
    radii = np.concatenate([np.zeros(0), *(r for _, r in spheres)])
    return frame(centers, radii, obstacles, **options)


def camera_scale(robot) -> float:
    """Return ``min(1, L / CAMERA_REFERENCE_LENGTH_M)``, ``L`` [m] the arm's length (sizes the marks).

    ``L`` is the sum of the joint offsets along the chain and the tool frame's offset, a size that does not
    depend on the configuration (1.4 m for the Panda, 0.5 m for the SO-ARM100).
    """
    model = robot.model
    tool = model.frames[model.getFrameId(robot.ee_frame)].placement.translation
    offsets = [model.jointPlacements[j].translation for j in range(1, model.njoints)]
    length = float(np.sum(np.linalg.norm([*offsets, tool], axis=1)))
    return min(1.0, length / CAMERA_REFERENCE_LENGTH_M)
