"""The MuJoCo model of a robot, built from the same URDF as its Pinocchio model.

``build_spec(robot, obstacles)`` parses ``robot.urdf_path`` with MuJoCo, so both simulators see the same
links, inertias, joint axes and limits, and then edits the :class:`mujoco.MjSpec`:

- ``package://`` mesh paths point at the installed files under ``robot.package_dir``; ``<visual>`` elements
  are dropped (most are COLLADA ``.dae`` files, which MuJoCo cannot read), so the collision geometry (STL
  meshes and primitives) is both what collides and what is drawn. A collision mesh MuJoCo cannot decode (the
  Kinova's ``.dae`` files) is converted to STL in a user cache (:mod:`robots.mesh_convert`); continuous
  joints are bounded as in the Pinocchio model (:mod:`robots.urdf_edit`). MuJoCo collides meshes through their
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
  be set at every step through ``data.mocap_pos`` / ``data.mocap_quat`` (:mod:`robots.mujoco_world`, whose
names are re-exported here, also says how contacts are detected without entering the dynamics).

Physics options (the model is meant to *realize commanded accelerations*, see :mod:`scenarios.sim`):
Euler integration without implicit damping (``mjDSBL_EULERDAMP``), so a step is
``v+ = v + dt qdd`` exactly; joint limits, dry friction (``frictionloss``) and equality constraints are
switched off in the dynamics (``mjDSBL_LIMIT``, ``mjDSBL_FRICTIONLOSS``, ``mjDSBL_EQUALITY``; the limits stay
in ``jnt_range`` for checks), viscous joint damping from the URDF is kept, and ``mjENBL_INVDISCRETE`` makes
``mj_inverse`` consistent with the discrete step. ``mjDSBL_AUTORESET``: a diverged state is never reset
silently (the simulator raises instead). The xArm's URDF dry friction is therefore not simulated.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from xml.etree import ElementTree

import mujoco
import numpy as np
import pinocchio as pin

from robots.errors import RobotError
from robots.mesh_convert import mujoco_mesh
from robots.mujoco_world import (
    FLOOR,
    MOVING_RGBA,
    OBSTACLE_GROUP,
    OBSTACLE_PREFIX,
    OBSTACLE_RGBA,
    ROBOT_BIT,
    ObstacleError,
    add_obstacle,
    add_world,
    detect_contacts,
    detection_only,
    matrix_to_quat,
    obstacle_name,
    obstacle_pose,
    quat_to_matrix,
    rotation_z_to,
)
from robots.robot import Robot
from robots.spec import SPECS
from robots.urdf_edit import bounded_urdf
from robots.urdf_file import resolve_mesh

EE_SITE = "ee"
"""Name of the tool-centre site (at ``robot.ee_frame``)."""
ROBOT_RGBA = (0.85, 0.85, 0.88, 1.0)
PHYSICS_DISABLED = (
    mujoco.mjtDisableBit.mjDSBL_CONTACT,
    mujoco.mjtDisableBit.mjDSBL_EULERDAMP,
    mujoco.mjtDisableBit.mjDSBL_LIMIT,
    mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS,
    mujoco.mjtDisableBit.mjDSBL_EQUALITY,
    mujoco.mjtDisableBit.mjDSBL_AUTORESET,
)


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
    registered = robot.source in SPECS  # a URDF path keeps its continuous joints (robots.from_urdf)
    if registered:
        root = bounded_urdf(robot.urdf_path, SPECS[robot.source].mount_yaw)
    else:
        root = ElementTree.parse(robot.urdf_path).getroot()
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        resolved = resolve_package(filename, robot.package_dir, robot.urdf_path, robot.package_dirs)
        mesh.set("filename", str(mujoco_mesh(resolved)))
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


__all__ = [
    "EE_SITE",
    "FLOOR",
    "MOVING_RGBA",
    "OBSTACLE_GROUP",
    "OBSTACLE_PREFIX",
    "OBSTACLE_RGBA",
    "ObstacleError",
    "PHYSICS_DISABLED",
    "ROBOT_BIT",
    "ROBOT_RGBA",
    "add_ee_site",
    "add_motors",
    "add_obstacle",
    "add_world",
    "build_model",
    "build_spec",
    "detect_contacts",
    "detection_only",
    "lock_joints",
    "matrix_to_quat",
    "name_robot_geoms",
    "obstacle_name",
    "obstacle_pose",
    "quat_to_matrix",
    "resolve_package",
    "rotation_z_to",
    "set_physics_options",
    "urdf_text",
]
