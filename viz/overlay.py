"""What a snapshot draws over the MuJoCo scene: balls, points, the tool's trace and ghosted poses.

:func:`motion` picks, from a run's series, the trace (the tool positions up to the shown time) and a few
poses spread evenly along the tool's path (by arc length, the start pose first). The ``add_*`` functions
append geoms to a :class:`mujoco.MjvScene` after ``mjv_updateScene``; each stops quietly when the scene's
geom buffer is full.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

TRACE_RGBA = (0.62, 0.12, 0.86, 1.0)
TRACE_WIDTH_M = 0.005
"""Radius [m] of the capsules that draw the trace."""
TRACE_STEP_M = 0.004
"""The trace is drawn through points at least this far apart [m]."""
MAX_TRACE_SEGMENTS = 600
GHOST_RGBA = (0.45, 0.68, 1.0, 0.16)
MAX_GHOSTS = 12


class Motion(NamedTuple):
    """The tool's trace ``(N, 3)`` [m] and the ghosted configurations (each ``(nq,)`` [rad])."""

    trace: np.ndarray
    ghosts: list[np.ndarray]


def motion(t: np.ndarray, q: np.ndarray, ee_position: np.ndarray, until_s: float, ghosts: int = 3) -> Motion:
    """The trace of the tool up to ``until_s`` [s] and ``ghosts`` poses along it.

    Ghost ``k`` of ``n`` is the first recorded pose whose tool has travelled ``k / n`` of the path length up
    to ``until_s`` (ghost 0 is the start pose). A path shorter than 1 cm has no ghosts.

    Args:
        t: times (T,) [s].
        q: configurations (T, nq) [rad].
        ee_position: tool positions (T, 3) [m].
        until_s: the shown time [s].
        ghosts: number of ghosted poses (0 to :data:`MAX_GHOSTS`).

    """
    keep = np.asarray(t, dtype=float) <= until_s + 1e-9
    trace = np.asarray(ee_position, dtype=float).reshape(-1, 3)[keep]
    poses = np.asarray(q, dtype=float)[keep]
    if len(trace) < 2 or ghosts <= 0:
        return Motion(trace, [])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(trace, axis=0), axis=1))])
    if arc[-1] < 0.01:
        return Motion(trace, [])
    count = min(int(ghosts), MAX_GHOSTS)
    levels = arc[-1] * np.arange(count) / count
    index = np.minimum(np.searchsorted(arc, levels), len(arc) - 1)
    return Motion(trace, [poses[i].copy() for i in index])


def _room(scene) -> bool:
    return scene.ngeom < scene.maxgeom


def add_ball(scene, position, radius: float, rgba) -> None:
    """Append a sphere of ``radius`` [m] at ``position`` [m]."""
    import mujoco

    if not _room(scene):
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        mujoco.mjtGeom.mjGEOM_SPHERE,
        np.array([radius, 0.0, 0.0]),
        np.asarray(position, dtype=float),
        np.eye(3).ravel(),
        np.array(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def add_trace(scene, points: np.ndarray, rgba=TRACE_RGBA, width_m: float = TRACE_WIDTH_M) -> int:
    """Append the polyline through ``points`` (N, 3) [m] as capsules; return the number of segments.

    Points closer than :data:`TRACE_STEP_M` to the last kept one are skipped, and the rest thinned evenly
    to at most :data:`MAX_TRACE_SEGMENTS` segments.
    """
    import mujoco

    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) < 2:
        return 0
    kept = [points[0]]
    for point in points[1:]:
        if np.linalg.norm(point - kept[-1]) >= TRACE_STEP_M:
            kept.append(point)
    if len(kept) == 1:
        return 0
    kept = np.array(kept)
    if len(kept) > MAX_TRACE_SEGMENTS + 1:
        kept = kept[np.linspace(0, len(kept) - 1, MAX_TRACE_SEGMENTS + 1).round().astype(int)]
    colour = np.array(rgba, dtype=np.float32)
    drawn = 0
    for start, end in zip(kept[:-1], kept[1:], strict=True):
        if not _room(scene):
            break
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), colour
        )
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, width_m, start, end)
        scene.ngeom += 1
        drawn += 1
    return drawn


def robot_geoms(model) -> np.ndarray:
    """Mask ``(ngeom,)`` of the robot's geoms: those in the kinematic tree of the tool site's body."""
    import mujoco

    from robots.mujoco_model import EE_SITE

    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, EE_SITE)
    root = model.body_rootid[model.site_bodyid[site]]
    return model.body_rootid[model.geom_bodyid] == root


def add_ghosts(model, data, scene, poses: Sequence[np.ndarray], nq: int, rgba=GHOST_RGBA) -> int:
    """Append the robot's geoms at each of ``poses``, tinted ``rgba`` (translucent); return how many.

    ``data`` is left at the last pose: pose the robot for the main picture after this call, or before
    ``mjv_updateScene``.
    """
    import mujoco

    if not len(poses):
        return 0
    mask = robot_geoms(model)
    option = mujoco.MjvOption()
    colour = np.array(rgba, dtype=np.float32)
    added = 0
    for q in poses:
        data.qpos[:nq] = q
        mujoco.mj_kinematics(model, data)
        first = scene.ngeom
        mujoco.mjv_addGeoms(
            model, data, option, mujoco.MjvPerturb(), int(mujoco.mjtCatBit.mjCAT_DYNAMIC), scene
        )
        keep = first
        for k in range(first, scene.ngeom):
            geom = scene.geoms[k]
            if geom.objtype != int(mujoco.mjtObj.mjOBJ_GEOM) or not mask[geom.objid]:
                continue
            if keep != k:
                _copy_geom(scene.geoms[keep], geom)
            scene.geoms[keep].rgba[:] = colour
            scene.geoms[keep].matid = -1
            scene.geoms[keep].castshadow = 0
            keep += 1
        added += keep - first
        scene.ngeom = keep
    return added


_GEOM_FIELDS = (
    "type", "dataid", "objtype", "objid", "category", "matid", "texcoord", "segid", "size", "pos", "mat",
    "rgba", "emission", "specular", "shininess", "reflectance", "transparent", "modelrbound", "castshadow",
)  # fmt: skip


def _copy_geom(target, source) -> None:
    for name in _GEOM_FIELDS:
        value = getattr(source, name)
        if isinstance(value, np.ndarray):
            getattr(target, name)[...] = value
        else:
            setattr(target, name, value)
