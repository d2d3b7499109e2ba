"""The world around the robot in its MuJoCo model: lights, floor, obstacle geoms, and contact detection.

:func:`robots.mujoco_model.build_spec` calls :func:`add_world` and :func:`add_obstacle` for each obstacle:
an ``rmp.geometry`` primitive (sphere, box, capsule, plane) becomes the geom ``obstacle_{i}`` in a body of
the same name placed at the primitive's frame (:func:`obstacle_pose`); a mesh or a point cloud becomes its
convex pieces (:mod:`robots.mujoco_meshes`). A mocap body's pose can be set at every step through
``data.mocap_pos`` / ``data.mocap_quat``.

Contacts are for detection only. Robot geoms have ``contype = ROBOT_BIT, conaffinity = 0`` and floor and
obstacle geoms ``contype = 0, conaffinity = ROBOT_BIT``: robot-obstacle and robot-floor pairs are collided,
robot-robot (self-collision is the controller's business) and obstacle-obstacle pairs are not. The dynamics
runs with ``mjDSBL_CONTACT`` (no contact forces: obstacles never push the robot, and the commanded
acceleration is realized even in penetration); :func:`detect_contacts` runs MuJoCo's collision detection on
demand and fills ``data.contact`` with signed distances (``dist < 0`` is penetration). These contacts are the
ground truth for "collided". Links welded to the world (the robot base) are never collided with the floor or
any obstacle, static or moving (MuJoCo's weld and parent filters); the base cannot move anyway.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rmp.geometry.primitives import Box, Capsule, Plane, Sphere
from robots.errors import RobotError
from robots.mujoco_meshes import add_field_geoms

FLOOR = "floor"
"""Name of the floor geom."""
OBSTACLE_PREFIX = "obstacle_"
"""Obstacle ``i`` is the geom (and body) ``f"{OBSTACLE_PREFIX}{i}"``."""
ROBOT_BIT = 1
"""Collision bit shared by robot geoms (contype) and floor/obstacle geoms (conaffinity)."""
OBSTACLE_GROUP = 2
"""Geom group of the obstacles (robot and floor are group 0): what depth cameras render."""

OBSTACLE_RGBA = (0.85, 0.25, 0.2, 0.6)
MOVING_RGBA = (0.95, 0.55, 0.1, 0.6)


class ObstacleError(RobotError, ValueError):
    """An obstacle that is not one of the primitives, or a ``moving`` index out of range."""


def obstacle_name(index: int) -> str:
    """Return the geom (and body) name of obstacle ``index``."""
    return f"{OBSTACLE_PREFIX}{index}"


def add_world(spec: mujoco.MjSpec, floor: bool) -> None:
    """Add lights and, if ``floor``, a checkered plane at ``z = 0``."""
    key = spec.worldbody.add_light()
    key.name = "key"
    key.pos = [1.0, -1.0, 3.0]
    key.dir = [-0.3, 0.3, -1.0]
    fill = spec.worldbody.add_light()
    fill.name = "fill"
    fill.pos = [-1.5, 1.0, 2.5]
    fill.dir = [0.5, -0.3, -1.0]
    fill.diffuse = [0.4, 0.4, 0.4]
    fill.castshadow = False
    if not floor:
        return
    texture = spec.add_texture()
    texture.name = "grid"
    texture.type = mujoco.mjtTexture.mjTEXTURE_2D
    texture.builtin = mujoco.mjtBuiltin.mjBUILTIN_CHECKER
    texture.rgb1 = [0.32, 0.34, 0.38]
    texture.rgb2 = [0.24, 0.26, 0.3]
    texture.width = texture.height = 256
    material = spec.add_material()
    material.name = "grid"
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    material.texrepeat = [8.0, 8.0]
    geom = spec.worldbody.add_geom()
    geom.name = FLOOR
    geom.type = mujoco.mjtGeom.mjGEOM_PLANE
    geom.size = [2.0, 2.0, 0.05]
    geom.material = "grid"
    detection_only(geom)


def add_obstacle(spec: mujoco.MjSpec, index: int, obstacle, mocap: bool) -> None:
    """Add ``obstacle`` as the geom ``obstacle_{index}`` in a body of the same name.

    The body frame is the primitive's frame (:func:`obstacle_pose`); the geom sits at its origin.
    """
    position, rotation = obstacle_pose(obstacle)
    body = spec.worldbody.add_body()
    body.name = obstacle_name(index)
    body.mocap = mocap
    body.pos = position
    body.quat = matrix_to_quat(rotation)
    if hasattr(obstacle, "field_query"):  # a mesh or a point cloud (robots.mujoco_meshes)
        for geom in add_field_geoms(spec, body, obstacle_name(index), obstacle, OBSTACLE_RGBA):
            detection_only(geom)
            geom.group = OBSTACLE_GROUP
        return
    geom = body.add_geom()
    geom.name = obstacle_name(index)
    geom.rgba = MOVING_RGBA if mocap else OBSTACLE_RGBA
    if isinstance(obstacle, Sphere):
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [obstacle.radius, 0.0, 0.0]
    elif isinstance(obstacle, Box):
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = obstacle.half_extents
    elif isinstance(obstacle, Capsule):
        half_length = 0.5 * float(np.linalg.norm(obstacle.b - obstacle.a))
        if half_length < 1e-9:  # a degenerate capsule is a sphere
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.size = [obstacle.radius, 0.0, 0.0]
        else:
            geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            geom.size = [obstacle.radius, half_length, 0.0]
    elif isinstance(obstacle, Plane):
        geom.type = mujoco.mjtGeom.mjGEOM_PLANE
        geom.size = [1.0, 1.0, 0.05]
    else:
        raise ObstacleError(
            f"obstacle {index} is a {type(obstacle).__name__}; valid types: Sphere, Box, Capsule, Plane"
        )
    detection_only(geom)
    geom.group = OBSTACLE_GROUP


def detection_only(geom) -> None:
    """Make ``geom`` collide with robot geoms only (touching or penetrating pairs; zero margin)."""
    geom.contype, geom.conaffinity = 0, ROBOT_BIT
    geom.margin = geom.gap = 0.0
    geom.group = 0


_CONTACT_BIT = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


def detect_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """Run collision detection at the current kinematics; return ``data.ncon``.

    The physics runs with ``mjDSBL_CONTACT`` set; this clears the flag for one ``mj_collision`` call (which
    needs fresh ``geom_xpos``/``geom_xmat``, e.g. after ``mj_kinematics`` or a step) and restores it, so the
    contacts appear in ``data.contact`` without ever entering the dynamics. The next step empties them.
    """
    options = model.opt
    flags = options.disableflags
    options.disableflags = flags & ~_CONTACT_BIT
    try:
        mujoco.mj_collision(model, data)
    finally:
        options.disableflags = flags
    return data.ncon


_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


def obstacle_pose(obstacle) -> tuple[np.ndarray, np.ndarray]:
    """Return the frame of a primitive: origin [m] (``obstacle.position``) and world-from-frame rotation.

    Sphere: identity; box: its rotation; capsule: local ``z`` along ``b - a``; plane: local ``z`` along the
    normal (MuJoCo's plane occupies ``z <= 0`` locally, the primitive's ``normal . p <= offset``).
    """
    if isinstance(obstacle, Box):
        return np.asarray(obstacle.center, float), np.asarray(obstacle.rotation, float)
    if isinstance(obstacle, Capsule):
        return np.asarray(obstacle.position, float), rotation_z_to(obstacle.b - obstacle.a)
    if isinstance(obstacle, Plane):
        return np.asarray(obstacle.position, float), rotation_z_to(obstacle.normal)
    if isinstance(obstacle, Sphere):
        return np.asarray(obstacle.center, float), _IDENTITY
    if hasattr(obstacle, "field_query"):  # meshes and clouds are in world coordinates
        return np.zeros(3), np.eye(3)
    raise ObstacleError(
        f"a {type(obstacle).__name__} is not an obstacle; valid types: Sphere, Box, Capsule, Plane"
    )


def rotation_z_to(direction) -> np.ndarray:
    """Return a rotation whose third column is ``direction`` normalized (identity for a zero vector)."""
    direction = np.asarray(direction, dtype=float)
    norm = np.linalg.norm(direction)
    if norm < 1e-12:
        return np.eye(3)
    z = direction / norm
    quat = np.zeros(4)
    mujoco.mju_quatZ2Vec(quat, z)
    return quat_to_matrix(quat)


def quat_to_matrix(quat) -> np.ndarray:
    """Return the rotation matrix of a MuJoCo quaternion ``(w, x, y, z)``."""
    matrix = np.zeros(9)
    quat = np.asarray(quat, dtype=float)
    mujoco.mju_quat2Mat(matrix, quat / np.linalg.norm(quat))
    return matrix.reshape(3, 3)


def matrix_to_quat(rotation) -> np.ndarray:
    """Return the MuJoCo quaternion ``(w, x, y, z)`` of a rotation matrix."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).reshape(9))
    return quat
