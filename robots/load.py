"""``robots.load(source)``: a registered arm of example-robot-data by name, or any URDF by path.

Registered robots are built once per process from the installed files (:data:`robots.spec.SPECS`); their
control spheres are packaged (``robots/data/NAME_spheres.json``), or fitted and cached in the user cache
folder when no file is packaged yet. A URDF path goes to :func:`robots.from_urdf.load_urdf`; its loads are
kept per process under the resolved path, the options and the SHA-256 of the URDF, SRDF and Lula files, so
an edited file loads again.
"""

from __future__ import annotations

import functools
import json
import os
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from robots.collision_pairs import srdf_pairs
from robots.errors import RobotDataMissing, RobotError, UnknownRobot
from robots.paths import robot_file, share_dir, spec_file
from robots.robot import Robot, Spheres
from robots.spec import SPECS, RobotSpec
from robots.sphere_fit import FitParameters
from robots.urdf_edit import bounded_urdf_text
from robots.urdf_file import file_digest

_BY_PATH: dict[tuple, Robot] = {}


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


def is_path(source) -> bool:
    """Whether ``source`` names a URDF file rather than a registered robot.

    A :class:`~pathlib.Path`, a string ending in ``.urdf`` or ``.xml``, holding a path separator, or naming
    an existing file is a path; any other string is a robot name.
    """
    if isinstance(source, os.PathLike):
        return True
    text = str(source)
    return text.endswith((".urdf", ".xml")) or "/" in text or os.sep in text or Path(text).is_file()


def load(
    source: str | os.PathLike,
    *,
    ee_frame: str | None = None,
    srdf: str | os.PathLike | None = None,
    lula: str | os.PathLike | None = None,
    package_dirs=None,
    home=None,
    fit: FitParameters | None = None,
) -> Robot:
    """Load a registered robot by name, or a robot from a URDF file.

    Args:
        source: a name of :func:`names` (the same object is returned on every call), or a URDF path.
        ee_frame: tool frame (URDF only; default: the chain's single leaf link).
        srdf: SRDF file: disabled collision pairs and home (its first group state).
        lula: Lula robot description: controlled joints, home, acceleration limits, collision spheres.
        package_dirs: folders that resolve ``package://`` mesh paths.
        home: home configuration [rad], one value per controlled joint.
        fit: sphere fitting parameters (default :class:`~robots.sphere_fit.FitParameters`).

    Raises:
        UnknownRobot: ``source`` is neither a registered name nor a path.
        RobotError: options given with a registered name; for a URDF, see
            :func:`robots.from_urdf.load_urdf` (every error is a :class:`RobotError` naming the file).

    """
    options = {"ee_frame": ee_frame, "srdf": srdf, "lula": lula, "package_dirs": package_dirs, "home": home}
    if not is_path(source):
        if any(value is not None for value in options.values()) or fit is not None:
            given = ", ".join(key for key, value in options.items() if value is not None) or "fit"
            raise RobotError(f"{given}: options apply to a robot loaded from a URDF path, not to {source!r}")
        return _load_registered(str(source))
    from dataclasses import replace

    from robots.from_urdf import load_urdf

    path = Path(source).resolve()
    srdf = Path(srdf).resolve() if srdf is not None else None
    lula = Path(lula).resolve() if lula is not None else None
    dirs = tuple(Path(d).resolve() for d in (package_dirs or ()))
    q = None if home is None else tuple(float(x) for x in np.asarray(home, dtype=float).reshape(-1))
    key = (str(path), ee_frame, srdf, lula, dirs, q, fit, *(file_digest(f) for f in (path, srdf, lula)))
    robot = _BY_PATH.get(key)
    if robot is None:
        robot = load_urdf(path, ee_frame=ee_frame, srdf=srdf, lula=lula, package_dirs=dirs, home=q, fit=fit)
        kept = {"ee_frame": ee_frame, "srdf": srdf, "lula": lula, "package_dirs": dirs, "home": q, "fit": fit}
        robot = replace(robot, options={k: v for k, v in kept.items() if v not in (None, ())})
        _BY_PATH[key] = robot
    return robot


def forget_paths() -> None:
    """Forget the robots loaded from URDF paths in this process (the next load builds them again)."""
    _BY_PATH.clear()


def reload(robot: Robot) -> Robot:
    """Load ``robot`` again from what it was loaded from (in another process, say)."""
    return load(robot.source or robot.name, **robot.options)


@functools.cache
def _load_registered(name: str) -> Robot:
    """Load robot ``name`` once per process (later calls return the same object).

    The collision meshes are replaced by their convex hulls (same minimum distance to convex obstacles,
    about a hundred times faster in coal). Locked joints are removed from all models.

    Raises:
        UnknownRobot: if ``name`` is not registered.
        RobotDataMissing: if example-robot-data is not installed.

    """
    entry = spec(name)
    urdf, srdf, package_dir = robot_file(entry.urdf), spec_file(entry.srdf), share_dir()
    model, collision, visual = registered_models(entry)
    srdf_pairs(model, collision, srdf)
    pairs = tuple(
        (collision.geometryObjects[p.first].name, collision.geometryObjects[p.second].name)
        for p in collision.collisionPairs
    )
    home = np.array(entry.home, dtype=float)
    if home.shape != (model.nq,):
        raise RobotDataMissing(f"home pose of {name!r} has {home.size} values, the model has nq={model.nq}")
    robot = Robot(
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
        spheres=Spheres((), np.zeros(0, dtype=int), np.zeros((0, 3)), np.zeros(0)),
        self_collision_pairs=pairs,
        urdf_path=urdf,
        srdf_path=srdf,
        package_dir=package_dir,
        locked=dict(entry.locked),
        description=entry.description,
        source=name,
    )
    return _with_spheres(robot)


def _with_spheres(robot: Robot) -> Robot:
    """Attach the packaged spheres, or fit and cache them when no file is packaged."""
    from dataclasses import replace

    from robots.sphere_cache import cache_key, cached_spheres

    packaged = load_spheres(robot.name, robot.model)
    if packaged is not None:
        return replace(robot, spheres=packaged, spheres_origin="packaged")
    meshes = sorted({g.meshPath for g in robot.collision_model.geometryObjects if Path(g.meshPath).is_file()})
    text = robot.urdf_path.read_text(encoding="utf-8")
    key = cache_key(text, meshes, robot.locked, FitParameters())
    spheres, hit = cached_spheres(robot, key, FitParameters())
    return replace(robot, spheres=spheres, spheres_origin="cached" if hit else "fitted")


def registered_models(entry: RobotSpec) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """Build the models of a registry entry: locked joints removed, collision meshes made convex hulls.

    Raises:
        RobotDataMissing: if example-robot-data is not installed.

    """
    model, collision, visual = build_models(robot_file(entry.urdf), share_dir(), entry.mount_yaw)
    if entry.locked:
        q_ref = pin.neutral(model)
        lock_ids = []
        for joint, value in entry.locked.items():
            jid = model.getJointId(joint)
            q_ref[model.joints[jid].idx_q] = value
            lock_ids.append(jid)
        model, (collision, visual) = pin.buildReducedModel(model, [collision, visual], lock_ids, q_ref)
    for geometry in collision.geometryObjects:
        if hasattr(geometry.geometry, "buildConvexHull"):
            geometry.geometry.buildConvexHull(True, "Qt")
            geometry.geometry = geometry.geometry.convex
    return model, collision, visual


def build_models(
    urdf, package_dir, mount_yaw: float = 0.0
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel]:
    """Build the kinematic, collision and visual models of ``urdf``, continuous joints made revolute.

    ``mount_yaw`` [rad] turns the arm about the world ``z`` axis (:func:`robots.urdf_edit.mount`).
    """
    text = bounded_urdf_text(urdf, mount_yaw)
    model = pin.buildModelFromXML(text)
    geometry = [
        pin.buildGeomFromUrdfString(model, text, kind, package_dirs=[str(package_dir)])
        for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
    ]
    return model, geometry[0], geometry[1]


def spheres_file(name: str):
    """Return the packaged data file of robot ``name``'s control spheres."""
    return resources.files("robots") / "data" / f"{name}_spheres.json"


def load_spheres(name: str, model: pin.Model) -> Spheres | None:
    """Read the packaged control spheres of ``name`` (``python -m robots.fit_spheres``); ``None`` if none."""
    file = spheres_file(name)
    if not file.is_file():
        return None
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
