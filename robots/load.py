"""``robots.load(name)``: build a :class:`~robots.robot.Robot` from the installed example-robot-data files."""

from __future__ import annotations

import functools
import json
import warnings
from importlib import resources

import numpy as np
import pinocchio as pin

from robots.errors import RobotDataMissing, UnknownRobot
from robots.paths import robot_file, share_dir, spec_file
from robots.robot import Robot, Spheres
from robots.spec import SPECS, RobotSpec
from robots.urdf_edit import bounded_urdf_text


def names() -> list[str]:
    """Return the names of the registered robots."""
    return sorted(SPECS)


def spec(name: str) -> RobotSpec:
    """Return the registry entry of ``name``.

    Raises:
        UnknownRobot: if ``name`` is not registered (the message lists the valid names).

    """
    try:
        return SPECS[name]
    except KeyError:
        raise UnknownRobot(name, SPECS) from None


@functools.cache
def load(name: str) -> Robot:
    """Load robot ``name`` once per process (later calls return the same object).

    The collision meshes are replaced by their convex hulls (same minimum distance to convex obstacles,
    about a hundred times faster in coal). Locked joints are removed from all models.

    Raises:
        UnknownRobot: if ``name`` is not registered.
        RobotDataMissing: if example-robot-data is not installed.

    """
    entry = spec(name)
    urdf, srdf, package_dir = robot_file(entry.urdf), spec_file(entry.srdf), share_dir()
    model, collision, visual = build_models(urdf, package_dir)
    if entry.locked:
        q_ref = pin.neutral(model)
        lock_ids = []
        for joint, value in entry.locked.items():
            jid = model.getJointId(joint)
            q_ref[model.joints[jid].idx_q] = value
            lock_ids.append(jid)
        model, (collision, visual) = pin.buildReducedModel(model, [collision, visual], lock_ids, q_ref)
    collision.addAllCollisionPairs()
    pin.removeCollisionPairs(model, collision, str(srdf))
    pairs = tuple(
        (collision.geometryObjects[p.first].name, collision.geometryObjects[p.second].name)
        for p in collision.collisionPairs
    )
    for geometry in collision.geometryObjects:
        if hasattr(geometry.geometry, "buildConvexHull"):
            geometry.geometry.buildConvexHull(True, "Qt")
            geometry.geometry = geometry.geometry.convex
    home = np.array(entry.home, dtype=float)
    if home.shape != (model.nq,):
        raise RobotDataMissing(f"home pose of {name!r} has {home.size} values, the model has nq={model.nq}")
    return Robot(
        name=name,
        model=model,
        collision_model=collision,
        visual_model=visual,
        ee_frame=entry.ee_frame,
        home=home,
        q_min=model.lowerPositionLimit.copy(),
        q_max=model.upperPositionLimit.copy(),
        v_max=model.velocityLimit.copy(),
        a_max=np.array(entry.accel_limit, dtype=float),
        tau_max=model.effortLimit.copy(),
        spheres=load_spheres(name, model),
        self_collision_pairs=pairs,
        urdf_path=urdf,
        srdf_path=srdf,
        package_dir=package_dir,
        locked=dict(entry.locked),
        description=entry.description,
    )


def build_models(urdf, package_dir) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """Build the kinematic, collision and visual models of ``urdf``, continuous joints made revolute."""
    text = bounded_urdf_text(urdf)
    model = pin.buildModelFromXML(text)
    geometry = [
        pin.buildGeomFromUrdfString(model, text, kind, package_dirs=[str(package_dir)])
        for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
    ]
    return model, geometry[0], geometry[1]


def spheres_file(name: str):
    """Return the packaged data file of robot ``name``'s control spheres."""
    return resources.files("robots") / "data" / f"{name}_spheres.json"


def load_spheres(name: str, model: pin.Model) -> Spheres:
    """Read the control spheres of ``name`` (written by ``python -m robots.fit_spheres``)."""
    file = spheres_file(name)
    if not file.is_file():
        warnings.warn(
            f"no control spheres for {name!r}: run 'python -m robots.fit_spheres {name}'", stacklevel=2
        )
        return Spheres((), np.zeros(0, dtype=int), np.zeros((0, 3)), np.zeros(0))
    data = json.loads(file.read_text())
    rows = data["spheres"]
    frames = tuple(row["frame"] for row in rows)
    frame_ids = np.array([model.getFrameId(frame, pin.BODY) for frame in frames], dtype=int)
    if np.any(frame_ids >= model.nframes):
        missing = sorted({f for f, i in zip(frames, frame_ids, strict=True) if i >= model.nframes})
        raise RobotDataMissing(f"spheres of {name!r} name frames the model lacks: {missing}")
    centers = np.array([row["center"] for row in rows], dtype=float).reshape(-1, 3)
    radii = np.array([row["radius"] for row in rows], dtype=float)
    return Spheres(frames, frame_ids, centers, radii)
