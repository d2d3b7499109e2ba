"""A :class:`~robots.robot.Robot` from a user's URDF file, with its optional SRDF and Lula robot description.

What a URDF does not say is filled in like this:

- tool frame: ``ee_frame``; else the chain's single leaf link; else :class:`ToolFrameError` listing the
  leaves;
- controlled joints: the Lula ``cspace`` (the others locked at their ``cspace_to_urdf_rules`` value, or 0);
  every movable joint without one;
- home: ``home``; else Lula's ``default_q``; else the SRDF's first ``<group_state>`` (joints it leaves out at
  the middle of their limits); else the middle of the limits (0 for a joint without limits);
- acceleration limits [rad/s^2]: Lula's ``acceleration_limits``; else :data:`DEFAULT_ACCEL_LIMIT` with a
  warning naming the fix;
- self-collision pairs: the SRDF's; else sampled (:mod:`robots.collision_pairs`), the dropped pairs
  reported in ``robot.dropped_pairs``;
- control spheres: Lula's ``collision_spheres``; else fitted and cached (:mod:`robots.sphere_cache`).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from robots.collision_pairs import read_srdf, sampled_pairs, srdf_pairs
from robots.errors import RobotError
from robots.lula import LulaDescription, LulaError, read_lula
from robots.robot import Robot, Spheres
from robots.sphere_cache import cache_key, cached_spheres
from robots.sphere_fit import FitParameters
from robots.urdf_file import RobotFileError, read_urdf

DEFAULT_ACCEL_LIMIT = 10.0
"""Acceleration limit [rad/s^2] of every joint when no Lula robot description gives them."""


class ToolFrameError(RobotError, KeyError):
    """No tool frame given and none implied, or an unknown one; the message lists the candidates."""

    def __str__(self) -> str:
        return self.args[0]


class HomeError(RobotError, ValueError):
    """A home configuration of the wrong size, not finite, or outside the joint limits."""


def load_urdf(
    path: str | Path,
    *,
    ee_frame: str | None = None,
    srdf: str | Path | None = None,
    lula: str | Path | None = None,
    package_dirs=None,
    home=None,
    fit: FitParameters | None = None,
) -> Robot:
    """Build the robot of the URDF at ``path`` (see the module docstring; arguments as :func:`robots.load`).

    Raises:
        RobotFileError: the URDF, SRDF or Lula file is missing or malformed (``MeshMissing``, ``SrdfError``,
            ``LulaError`` are kinds of it); the message names the file.
        ToolFrameError: the tool frame is unknown or cannot be implied.
        HomeError: ``home`` is malformed.

    """
    path = Path(path)
    dirs = tuple(Path(d) for d in (package_dirs or ()))
    urdf = read_urdf(path, dirs)
    description = read_lula(lula) if lula is not None else None
    group_state = read_srdf(srdf)[1] if srdf is not None else {}
    try:
        model = pin.buildModelFromXML(urdf.xml)
        geometry = [
            pin.buildGeomFromUrdfString(model, urdf.xml, kind, package_dirs=[str(d) for d in dirs])
            for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL)
        ]
    except (RuntimeError, ValueError) as error:
        raise RobotFileError(path, f"Pinocchio cannot build a model from the URDF: {error}") from None
    _unbound_continuous(model, urdf)
    locked = _locked_joints(model, description)
    if locked:
        q_ref = pin.neutral(model)
        for joint, value in locked.items():
            q_ref[model.joints[model.getJointId(joint)].idx_q] = value
        ids = [model.getJointId(joint) for joint in locked]
        model, geometry = pin.buildReducedModel(model, geometry, ids, q_ref)
    collision, visual = geometry
    frame = _tool_frame(model, urdf, ee_frame, path)
    q_home = _home(model, home, description, group_state, path)
    a_max = _accel_limits(model, description, path)
    for item in collision.geometryObjects:
        if hasattr(item.geometry, "buildConvexHull"):
            item.geometry.buildConvexHull(True, "Qt")
            item.geometry = item.geometry.convex
    dropped: tuple[tuple[str, str, str], ...] = ()
    if srdf is not None:
        srdf_pairs(model, collision, Path(srdf))
    else:
        low = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -math.pi)
        high = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, math.pi)
        dropped = sampled_pairs(model, collision, urdf, q_home, low, high)
    pairs = tuple(
        (collision.geometryObjects[p.first].name, collision.geometryObjects[p.second].name)
        for p in collision.collisionPairs
    )
    robot = Robot(
        name=model.name or path.stem,
        model=model,
        collision_model=collision,
        visual_model=visual,
        ee_frame=frame,
        home=q_home,
        q_min=model.lowerPositionLimit.copy(),
        q_max=model.upperPositionLimit.copy(),
        v_max=model.velocityLimit.copy(),
        a_max=a_max,
        tau_max=model.effortLimit.copy(),
        spheres=Spheres((), np.zeros(0, dtype=int), np.zeros((0, 3)), np.zeros(0)),
        self_collision_pairs=pairs,
        urdf_path=urdf.path,
        srdf_path=Path(srdf).resolve() if srdf is not None else None,
        package_dir=dirs[0] if dirs else urdf.path.parent,
        locked=locked,
        description=f"{path.name} ({model.nv} joints)",
        package_dirs=dirs,
        source=str(urdf.path),
        continuous_joints=tuple(j for j in urdf.continuous if j in model.names),
        lula_path=Path(lula).resolve() if lula is not None else None,
    )
    if description is not None and description.spheres is not None:
        return _replace(robot, spheres=_lula_spheres(model, description), spheres_origin="lula")
    parameters = fit or FitParameters()
    key = cache_key(urdf.xml, urdf.collision_meshes, locked, parameters)
    spheres, hit = cached_spheres(robot, key, parameters)
    return _replace(
        robot, spheres=spheres, spheres_origin="cached" if hit else "fitted", dropped_pairs=dropped
    )


def _replace(robot: Robot, **changes) -> Robot:
    from dataclasses import replace

    return replace(robot, **changes)


def _unbound_continuous(model: pin.Model, urdf) -> None:
    """Give the (revolute-made) continuous joints infinite position limits and their URDF rates."""
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    velocity, effort = model.velocityLimit.copy(), model.effortLimit.copy()
    for name in urdf.continuous:
        joint = model.joints[model.getJointId(name)]
        lower[joint.idx_q], upper[joint.idx_q] = -math.inf, math.inf
        velocity[joint.idx_v], effort[joint.idx_v] = urdf.limits[name]
    model.lowerPositionLimit, model.upperPositionLimit = lower, upper
    model.velocityLimit, model.effortLimit = velocity, effort


def _locked_joints(model: pin.Model, description: LulaDescription | None) -> dict[str, float]:
    if description is None:
        return {}
    joints = list(model.names)[1:]
    for names, key in ((description.cspace, "cspace"), (list(description.fixed), "cspace_to_urdf_rules")):
        unknown = [j for j in names if j not in joints]
        if unknown:
            raise LulaError(
                description.path,
                f"key {key!r}: unknown joint {unknown[0]!r}; valid joints: {', '.join(joints)}",
            )
    return {j: description.fixed.get(j, 0.0) for j in joints if j not in description.cspace}


def _tool_frame(model: pin.Model, urdf, ee_frame: str | None, path: Path) -> str:
    if ee_frame is not None:
        if not model.existFrame(ee_frame):
            frames = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            raise ToolFrameError(
                f"{path}: no frame {ee_frame!r}; valid tool frames (links): {', '.join(frames)}"
            )
        return ee_frame
    leaves = urdf.leaf_links()
    if len(leaves) == 1:
        return leaves[0]
    raise ToolFrameError(
        f"{path}: the chain has {len(leaves)} leaf links, pass ee_frame=...; candidates: {', '.join(leaves)}"
    )


def _home(model: pin.Model, home, description, group_state: dict[str, float], path: Path) -> np.ndarray:
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    bounded = np.isfinite(lower) & np.isfinite(upper)
    middle = np.where(bounded, 0.5 * (np.where(bounded, lower, 0.0) + np.where(bounded, upper, 0.0)), 0.0)
    joints = list(model.names)[1:]
    if home is not None:
        q = np.asarray(home, dtype=float).reshape(-1)
        where = "home"
    elif description is not None and description.default_q is not None:
        q, where = middle.copy(), f"{description.path}: default_q"
        for name, value in zip(description.cspace, description.default_q, strict=True):
            q[model.joints[model.getJointId(name)].idx_q] = value
    else:
        q, where = middle.copy(), "the SRDF's group_state"
        for name, value in group_state.items():
            if name in joints:
                q[model.joints[model.getJointId(name)].idx_q] = value
    if q.shape != (model.nq,):
        raise HomeError(f"{where}: expected {model.nq} values (joints {', '.join(joints)}), got {q.size}")
    if not np.all(np.isfinite(q)):
        raise HomeError(f"{where}: values must be finite, got {q.tolist()}")
    outside = [
        f"{j} = {v:g}" for j, v, lo, hi in zip(joints, q, lower, upper, strict=True) if not lo <= v <= hi
    ]
    if outside:
        raise HomeError(f"{where}: outside the joint limits: {', '.join(outside)} ({path.name})")
    return q


def _accel_limits(model: pin.Model, description, path: Path) -> np.ndarray:
    if description is not None and description.acceleration_limits is not None:
        a_max = np.empty(model.nv)
        for name, value in zip(description.cspace, description.acceleration_limits, strict=True):
            a_max[model.joints[model.getJointId(name)].idx_v] = value
        return a_max
    warnings.warn(
        f"{path.name}: no acceleration limits, using {DEFAULT_ACCEL_LIMIT:g} rad/s^2 for every joint; "
        "give them as 'acceleration_limits' in a Lula robot description "
        "(robots.load(urdf, lula='robot_description.yaml'))",
        stacklevel=4,
    )
    return np.full(model.nv, DEFAULT_ACCEL_LIMIT)


def _lula_spheres(model: pin.Model, description: LulaDescription) -> Spheres:
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    rows = description.spheres
    unknown = sorted({link for link, _, _ in rows if link not in links})
    if unknown:
        raise LulaError(
            description.path,
            f"key 'collision_spheres': unknown link {unknown[0]!r}; valid links: {', '.join(links)}",
        )
    frames = tuple(link for link, _, _ in rows)
    return Spheres(
        frames,
        np.array([model.getFrameId(f, pin.FrameType.BODY) for f in frames], dtype=int),
        np.array([c for _, c, _ in rows], dtype=float).reshape(-1, 3),
        np.array([r for _, _, r in rows], dtype=float),
    )
