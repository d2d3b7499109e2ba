"""The mesh and point-cloud cases of ``rmp bench step`` (deterministic resolver, Panda).

All of them avoid the same obstacle, the ``box_reach`` pillar (a 8 x 8 x 50 cm box at (0.42, -0.16, 0.25)),
given three ways:

- ``reach_box``: as the box primitive (the baseline the others add to);
- ``reach_cloud``: as N points drawn uniformly (seeded) on its surface, N = 1k, 10k, 100k
  (``obstacles`` column: N);
- ``reach_mesh``: as a closed triangle mesh, each face split into a k x k grid, about 1k and 10k triangles
  (``obstacles`` column: the triangle count; its distance grid is built before timing);
- ``cloud_update``: building the next 100k-point frame, handing it to the leaf and the first step with it,
  ``PointCloud(points)`` + ``leaf.update([cloud])`` + ``flow.step`` (time per frame; the step lays the
  flow's compiled program out with the new cloud).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

import rmp

PILLAR_CENTER = np.array([0.42, -0.16, 0.25])
PILLAR_HALF = np.array([0.04, 0.04, 0.25])
CLOUD_SIZES = (1_000, 10_000, 100_000)
MESH_SPLITS = (9, 29)  # 6 faces x 2 k^2 triangles: 972 and 10,092
UPDATE_SIZE = 100_000


def box_surface_points(count: int, center=PILLAR_CENTER, half=PILLAR_HALF, seed: int = 0) -> np.ndarray:
    """``count`` points (count, 3) [m] uniform on the surface of an axis-aligned box (by face area)."""
    rng = np.random.default_rng(seed)
    half = np.asarray(half, dtype=float)
    areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]]).repeat(2)
    face = rng.choice(6, size=count, p=areas / areas.sum())
    local = rng.uniform(-1.0, 1.0, (count, 3))
    axis, sign = face // 2, np.where(face % 2 == 0, -1.0, 1.0)
    local[np.arange(count), axis] = sign
    return np.asarray(center) + local * half


def box_mesh(splits: int, center=PILLAR_CENTER, half=PILLAR_HALF) -> rmp.Mesh:
    """A closed box mesh with each face split into ``splits x splits`` squares (2 triangles each)."""
    grid = np.linspace(-1.0, 1.0, splits + 1)
    vertices, faces = [], []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3
        for sign in (-1.0, 1.0):
            base = sum(len(block) for block in vertices)
            block = np.zeros(((splits + 1) ** 2, 3))
            a, b = np.meshgrid(grid, grid, indexing="ij")
            block[:, axis], block[:, u], block[:, v] = sign, a.ravel(), b.ravel()
            vertices.append(block)
            for i in range(splits):
                for j in range(splits):
                    p = base + i * (splits + 1) + j
                    quad = (p, p + splits + 1, p + splits + 2, p + 1)
                    tris = [(quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])]
                    faces += tris if sign > 0 else [t[::-1] for t in tris]
    return rmp.Mesh(np.concatenate(vertices) * half, np.array(faces), position=center)


def run(
    robot, qs, vs, calls: int, time_calls: Callable, reach_flow: Callable, row: Callable
) -> Iterator[object]:
    """Yield the rows (module docstring) made by ``row(case, resolver, obstacles, median, p90)``."""
    n = len(qs)

    def flow_with(obstacle):
        flow = reach_flow(robot, rmp.Deterministic(), None)
        flow.add(rmp.leaves.CollisionAvoidance([obstacle]))
        return flow

    def timed(flow):
        return time_calls(lambda i: flow.step(qs[i % n], vs[i % n]), calls)

    yield row("reach_box", "deterministic", 1, *timed(flow_with(rmp.Box(PILLAR_CENTER, PILLAR_HALF))))
    for size in CLOUD_SIZES:
        cloud = rmp.PointCloud(box_surface_points(size))
        yield row("reach_cloud", "deterministic", size, *timed(flow_with(cloud)))
    for splits in MESH_SPLITS:
        mesh = box_mesh(splits)
        mesh.grid  # noqa: B018 - built once, before timing
        yield row("reach_mesh", "deterministic", len(mesh.faces), *timed(flow_with(mesh)))
    frames = [box_surface_points(UPDATE_SIZE, seed=seed) for seed in range(4)]
    leaf = rmp.leaves.CollisionAvoidance([rmp.PointCloud(frames[0])])
    flow = reach_flow(robot, rmp.Deterministic(), None)
    flow.add(leaf)
    flow.step(qs[0], vs[0])
    updates = max(calls // 100, 5)

    def frame(i: int) -> None:  # the step lays the program out with the new cloud: part of a frame's cost
        leaf.update([rmp.PointCloud(frames[i % 4])])
        flow.step(qs[0], vs[0])

    stats = time_calls(frame, updates, warmup=2)
    yield row("cloud_update", "deterministic", UPDATE_SIZE, *stats)
