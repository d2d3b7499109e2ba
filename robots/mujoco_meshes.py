"""Mesh and point-cloud obstacles as MuJoCo collision geoms.

MuJoCo collides a mesh geom as the convex hull of its vertices, so a non-convex :class:`rmp.geometry.Mesh`
becomes one mesh geom per connected piece (a shelf's boards, a bin's walls, each the hull of its piece);
a piece that is itself non-convex is collided as its hull (conservative: contacts may be reported in the
concavity). A :class:`rmp.geometry.PointCloud` becomes the convex hull of its points, inflated by nothing
(its points' radius is the controller's margin). Geoms of obstacle ``i`` are named ``obstacle_i``,
``obstacle_i_1``, ... in the body ``obstacle_i``.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: at most this many points of a cloud go into its MuJoCo hull (a seeded subsample beyond)
MAX_HULL_POINTS = 20_000


def add_field_geoms(spec: mujoco.MjSpec, body, name: str, obstacle, rgba) -> list:
    """Add the geoms of a mesh or point cloud (world coordinates) to ``body`` (at the world origin)."""
    if hasattr(obstacle, "components"):
        pieces = obstacle.components()
    else:
        points = obstacle.points
        if len(points) > MAX_HULL_POINTS:
            points = points[np.random.default_rng(0).choice(len(points), MAX_HULL_POINTS, replace=False)]
        pieces = [(points, None)]
    geoms = []
    for k, (vertices, faces) in enumerate(pieces):
        mesh = spec.add_mesh()
        mesh.name = f"{name}_mesh" if k == 0 else f"{name}_mesh_{k}"
        mesh.uservert = np.asarray(vertices, dtype=float).reshape(-1).tolist()
        if faces is not None:
            mesh.userface = np.asarray(faces, dtype=np.int32).reshape(-1).tolist()
        geom = body.add_geom()
        geom.name = name if k == 0 else f"{name}_{k}"
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = mesh.name
        geom.rgba = rgba
        geoms.append(geom)
    return geoms
