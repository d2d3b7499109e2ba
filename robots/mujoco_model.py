"""The MuJoCo model of a robot, built from the same URDF as its Pinocchio model.

``build_spec(robot, obstacles)`` parses ``robot.urdf_path`` with MuJoCo, so both simulators see the same
links, inertias, joint axes and limits, and then edits the :class:`mujoco.MjSpec`:

- ``package://`` mesh paths point at the installed files under ``robot.package_dir``; ``<visual>`` elements
  are dropped (most are COLLADA ``.dae`` files, which MuJoCo cannot read), so the collision geometry (STL
  meshes and primitives) is both what collides and what is drawn. MuJoCo collides meshes through their
  convex hulls, as the Pinocchio collision model does.
- Static links are kept as bodies (``fusestatic=False``) and a site named :data:`EE_SITE` sits at the tool
  frame ``robot.ee_frame``, placed from the Pinocchio frame so the two agree to round-off.
- Locked joints (``robot.locked``, e.g. the Panda fingers) are removed: the child body is moved to the
  locked value and welded to its parent, and equality constraints naming them are deleted. ``qpos`` then
  has exactly the Pinocchio joint order and size ``robot.nq``.
- One motor per joint (gear 1, no control or force limit; the URDF effort limits are lifted):
  ``ctrl[i]`` is the joint torque [N m] (force [N] for a prismatic joint).
- A floor plane at ``z = 0`` (optional), lights, and the obstacle primitives as geoms named
  ``obstacle_{i}``, each in its own body; the indices listed in ``moving`` are mocap bodies, whose pose can
  be set at every step through ``data.mocap_pos`` / ``data.mocap_quat``.

Physics options (the model is meant to *realize commanded accelerations*, see :mod:`scenarios.sim`):
Euler integration without implicit damping (``mjDSBL_EULERDAMP``), so a step is
``v+ = v + dt qdd`` exactly; joint limits, dry friction (``frictionloss``) and equality constraints are
switched off in the dynamics (``mjDSBL_LIMIT``, ``mjDSBL_FRICTIONLOSS``, ``mjDSBL_EQUALITY``; the limits stay
in ``jnt_range`` for checks), viscous joint damping from the URDF is kept, and ``mjENBL_INVDISCRETE`` makes
``mj_inverse`` consistent with the discrete step. ``mjDSBL_AUTORESET``: a diverged state is never reset
silently (the simulator raises instead). The xArm's URDF dry friction is therefore not simulated.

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

from collections.abc import Iterable, Sequence
from pathlib import Path
from xml.etree import ElementTree

import mujoco
import numpy as np
import pinocchio as pin

from rmp.geometry.primitives import Box, Capsule, Plane, Sphere
from robots.errors import RobotError
from robots.mujoco_meshes import add_field_geoms
from robots.robot import Robot
from robots.urdf_file import resolve_mesh

EE_SITE = "ee"
"""Name of the tool-centre site (at ``robot.ee_frame``)."""
FLOOR = "floor"
"""Name of the floor geom."""
OBSTACLE_PREFIX = "obstacle_"
"""Obstacle ``i`` is the geom (and body) ``f"{OBSTACLE_PREFIX}{i}"``."""
ROBOT_BIT = 1
"""Collision bit shared by robot geoms (contype) and floor/obstacle geoms (conaffinity)."""
OBSTACLE_GROUP = 2
"""Geom group of the obstacles (robot and floor are group 0): what depth cameras render."""

ROBOT_RGBA = (0.85, 0.85, 0.88, 1.0)
OBSTACLE_RGBA = (0.85, 0.25, 0.2, 0.6)
MOVING_RGBA = (0.95, 0.55, 0.1, 0.6)
PHYSICS_DISABLED = (
    mujoco.mjtDisableBit.mjDSBL_CONTACT,
    mujoco.mjtDisableBit.mjDSBL_EULERDAMP,
    mujoco.mjtDisableBit.mjDSBL_LIMIT,
    mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS,
    mujoco.mjtDisableBit.mjDSBL_EQUALITY,
    mujoco.mjtDisableBit.mjDSBL_AUTORESET,
)


class ObstacleError(RobotError, ValueError):
    """An obstacle that is not one of the primitives, or a ``moving`` index out of range."""


def obstacle_name(index: int) -> str:
    """Return the geom (and body) name of obstacle ``index``."""
    return f"{OBSTACLE_PREFIX}{index}"


def build_model(
    robot: Robot,
    obstacles: Sequence = (),
    floor: bool = True,
    moving: Iterable[int] = (),
) -> mujoco.MjModel:
    """Compile :func:`build_spec` (same arguments)."""
    return build_spec(robot, obstacles, floor=floor, moving=moving).compile()


def build_spec(
    robot: Robot,
    obstacles: Sequence = (),
    floor: bool = True,
    moving: Iterable[int] = (),
) -> mujoco.MjSpec:
    """Return the MuJoCo spec of ``robot`` in a world with ``obstacles`` (see the module docstring).

    Args:
        robot: the loaded robot (``robots.load(name)``).
        obstacles: ``rmp.geometry`` primitives (``Sphere``, ``Box``, ``Capsule``, ``Plane``), world frame.
        floor: add a plane at ``z = 0``.
        moving: indices into ``obstacles`` that become mocap bodies (their pose can change every step).

    Raises:
        ObstacleError: if an obstacle is not a primitive or a ``moving`` index is out of range.

    """
    moving = set(int(i) for i in moving)
    bad = sorted(i for i in moving if not 0 <= i < len(obstacles))
    if bad:
        raise ObstacleError(f"moving obstacle indices {bad} out of range; valid: 0..{len(obstacles) - 1}")
    spec = mujoco.MjSpec.from_string(urdf_text(robot))
    spec.modelname = robot.name
    lock_joints(spec, robot.locked)
    name_robot_geoms(spec)
    add_ee_site(spec, robot)
    add_motors(spec, robot.joint_names)
    set_physics_options(spec)
    add_world(spec, floor)
    for index, obstacle in enumerate(obstacles):
        add_obstacle(spec, index, obstacle, mocap=index in moving)
    return spec


def urdf_text(robot: Robot) -> str:
    """Return the robot's URDF, ready for MuJoCo: absolute mesh paths, no visuals, static links kept."""
    root = ElementTree.parse(robot.urdf_path).getroot()
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        mesh.set(
            "filename", resolve_package(filename, robot.package_dir, robot.urdf_path, robot.package_dirs)
        )
    for extension in root.findall("mujoco"):
        root.remove(extension)
    extension = ElementTree.SubElement(root, "mujoco")
    ElementTree.SubElement(
        extension,
        "compiler",
        {"fusestatic": "false", "discardvisual": "false", "strippath": "false", "balanceinertia": "false"},
    )
    return ElementTree.tostring(root, encoding="unicode")


def resolve_package(filename: str, package_dir: Path, urdf_path: Path | None = None, package_dirs=()) -> str:
    """Map a mesh URI to an absolute path: ``package://`` under ``package_dir``, ``file://``, or as is.

    With ``urdf_path``, :func:`robots.urdf_file.resolve_mesh` is tried first (``package_dir``, then
    ``package_dirs`` and the folders above the URDF; relative paths from the URDF's folder).
    """
    if urdf_path is not None:
        found = resolve_mesh(filename, Path(urdf_path).parent, (package_dir, *package_dirs))
        if found is not None:
            return str(found)
    if filename.startswith("package://"):
        return str(Path(package_dir) / filename[len("package://") :])
    if filename.startswith("file://"):
        return filename[len("file://") :]
    return filename


def lock_joints(spec: mujoco.MjSpec, locked: dict[str, float]) -> None:
    """Remove the ``locked`` joints, welding each child body at the locked value.

    A prismatic joint at value ``d`` along axis ``a`` moves its body by ``R_body a d`` in the parent frame;
    a hinge at angle ``theta`` rotates the body by ``theta`` about ``a`` (about the joint anchor).
    """
    for name, value in locked.items():
        joint = spec.joint(name)
        if joint is None:
            raise RobotError(f"locked joint {name!r} is not in the MuJoCo model")
        body = joint.parent
        axis = np.asarray(joint.axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        rotation = quat_to_matrix(body.quat)
        if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
            body.pos = np.asarray(body.pos) + rotation @ (axis * value)
        elif joint.type == mujoco.mjtJoint.mjJNT_HINGE:
            turn = pin.AngleAxis(value, axis).matrix()
            anchor = np.asarray(joint.pos, dtype=float)
            body.pos = np.asarray(body.pos) + rotation @ (anchor - turn @ anchor)
            body.quat = matrix_to_quat(rotation @ turn)
        else:
            raise RobotError(f"cannot lock joint {name!r} of type {joint.type}; only hinge and slide joints")
        for equality in list(spec.equalities):
            if name in (equality.name1, equality.name2):
                spec.delete(equality)
        spec.delete(joint)


def name_robot_geoms(spec: mujoco.MjSpec) -> None:
    """Name each robot geom after its link (``link``, ``link_1``, ...) and set its collision bits."""
    counts: dict[str, int] = {}
    for geom in spec.geoms:
        link = geom.parent.name
        count = counts.get(link, 0)
        counts[link] = count + 1
        geom.name = link if count == 0 else f"{link}_{count}"
        geom.contype, geom.conaffinity = ROBOT_BIT, 0
        geom.group = 0
        geom.rgba = ROBOT_RGBA


def add_ee_site(spec: mujoco.MjSpec, robot: Robot) -> None:
    """Add the site :data:`EE_SITE` at ``robot.ee_frame``, placed relative to its parent joint's body.

    MuJoCo's URDF importer puts each body frame at its joint frame, which is Pinocchio's joint frame, so the
    Pinocchio frame placement (relative to its parent joint) is the site's pose in that body.
    """
    model = robot.model
    if not model.existFrame(robot.ee_frame):
        raise RobotError(f"tool frame {robot.ee_frame!r} is not in the Pinocchio model")
    frame = model.frames[model.getFrameId(robot.ee_frame)]
    if frame.parentJoint == 0:
        body = spec.worldbody
    else:
        joint = spec.joint(model.names[frame.parentJoint])
        if joint is None:
            raise RobotError(f"joint {model.names[frame.parentJoint]!r} is not in the MuJoCo model")
        body = joint.parent
    site = body.add_site()
    site.name = EE_SITE
    site.pos = frame.placement.translation
    site.quat = matrix_to_quat(frame.placement.rotation)
    site.size = [0.01, 0.01, 0.01]
    site.rgba = [0.1, 0.8, 0.2, 1.0]


def add_motors(spec: mujoco.MjSpec, joints: Sequence[str]) -> None:
    """Add one motor per joint, named like the joint: gear 1, unlimited control (``ctrl`` = torque).

    The URDF effort limits, which MuJoCo's importer turns into joint actuator-force limits, are lifted so
    that any commanded acceleration is realized; compare the torques with ``robot.tau_max`` instead.
    """
    for joint in spec.joints:
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    for name in joints:
        motor = spec.add_actuator()
        motor.name = name
        motor.target = name
        motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
        motor.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        motor.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE


def set_physics_options(spec: mujoco.MjSpec) -> None:
    """Euler integration, no implicit damping, no limit/friction/equality constraints (module docstring)."""
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    for flag in PHYSICS_DISABLED:
        spec.option.disableflags |= int(flag)
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_INVDISCRETE)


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


def detect_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """Run collision detection at the current kinematics; return ``data.ncon``.

    The physics runs with ``mjDSBL_CONTACT`` set; this clears the flag for one ``mj_collision`` call (which
    needs fresh ``geom_xpos``/``geom_xmat``, e.g. after ``mj_kinematics`` or a step) and restores it, so the
    contacts appear in ``data.contact`` without ever entering the dynamics. The next step empties them.
    """
    flags = model.opt.disableflags
    model.opt.disableflags = flags & ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    try:
        mujoco.mj_collision(model, data)
    finally:
        model.opt.disableflags = flags
    return data.ncon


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
        return np.asarray(obstacle.center, float), np.eye(3)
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
