"""Collision leaves with meshes and point clouds inside the flow's compiled program (``FIELD_COLLISION``)."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from rmp.fused import fusible
from rmp.geometry.field import DistanceField
from rmp.kernels import fused as kernel
from robots.paths import share_dir
from scenarios.shelf_mesh import shelf_triangles
from scenarios.world_bench import box_surface_points
from tests.rmp.test_fused import _general
from tests.robots.conftest import load_quietly, ur5_urdf


@pytest.fixture(scope="module")
def ur5_by_path():
    """The UR5 loaded by its URDF path (not by its registered name)."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()])


@pytest.fixture(scope="module")
def shelf():
    triangles = shelf_triangles()
    faces = np.arange(3 * len(triangles)).reshape(-1, 3)
    return rmp.Mesh(triangles.reshape(-1, 3), faces, position=[0.55, 0.0, 0.0])


@pytest.fixture(scope="module")
def cloud():
    return rmp.PointCloud(box_surface_points(3000, center=[0.3, -0.25, 0.3]))


WORLDS = {
    "mesh": lambda shelf, cloud: [shelf],
    "cloud": lambda shelf, cloud: [cloud],
    "mixed": lambda shelf, cloud: [
        rmp.Sphere([0.3, 0.3, 0.5], 0.05),
        shelf,
        rmp.Box([0.2, 0.35, 0.2], [0.05, 0.05, 0.1]),
        cloud,
        rmp.Capsule([0.0, -0.4, 0.1], [0.2, -0.4, 0.6], 0.04),
    ],
}


def _flow(robot, obstacles):
    flow = rmp.Flow(robot, resolver=rmp.Deterministic())
    flow.add(rmp.leaves.Target(robot.ee_frame, [0.4, 0.1, 0.4]))
    flow.add(rmp.leaves.JointLimits())
    flow.add(rmp.leaves.CollisionAvoidance(obstacles))
    flow.add(rmp.leaves.Damping())
    return flow


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    q = np.clip(robot.home + rng.uniform(-1.2, 1.2, (count, robot.nv)), robot.q_min, robot.q_max)
    return q, rng.uniform(-1.5, 1.5, (count, robot.nv))


@pytest.mark.parametrize("world", sorted(WORLDS))
@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_fields_fuse_and_equal_the_leaves_own_path_bit_for_bit(request, arm, world, shelf, cloud):
    robot = request.getfixturevalue(arm)
    flow, reference = (_flow(robot, WORLDS[world](shelf, cloud)) for _ in range(2))
    collision = flow.leaves[2]
    assert fusible(collision) and flow.plan().complete
    assert kernel.FIELD_COLLISION in flow.plan().program[:, 0]
    tasks = []
    for q, v in zip(*_states(robot, 30, 1), strict=True):
        fused = flow.pullback(q, v)
        own = _general(reference, q, v)
        np.testing.assert_array_equal(fused.f, own.f)
        np.testing.assert_array_equal(fused.M, own.M)
        mine = reference.leaves[2]
        assert collision.last_min_distance == mine.last_min_distance
        assert collision.closest_obstacle == mine.closest_obstacle
        np.testing.assert_array_equal(collision.map.pairs, mine.map.pairs)
        np.testing.assert_array_equal(collision.last.task.x, mine.last.task.x)
        tasks.append(len(mine.map.pairs))
        np.testing.assert_array_equal(flow.step(q, v), flow.resolver.resolve(flow.pullback(q, v)))
    assert min(tasks) >= 0 and np.mean(np.array(tasks) > 0) > 0.5  # the states do reach the fields


def test_each_field_is_placed_once_and_an_edit_that_keeps_the_fields_is_in_place(panda, shelf, cloud):
    flow = _flow(panda, WORLDS["mixed"](shelf, cloud))
    flow.add(rmp.leaves.CollisionAvoidance([shelf], spheres=None, repulsion_gain=900.0))
    plan = flow.plan()
    grid = shelf.grid[0].size
    assert grid < len(plan.F) < 2 * grid  # two leaves, one copy of the shelf's distance grid
    F = plan.F
    collision = flow.leaves[2]
    collision.move_obstacle(0, collision.obstacles[0].moved([0.35, 0.25, 0.45], [0.0, 0.1, 0.0]))
    collision.repulsion_gain = 1500.0
    assert flow.plan() is plan and plan.F is F  # rewritten in place, the fields' data untouched
    reference = _flow(panda, collision.obstacles)
    reference.leaves[2].repulsion_gain = 1500.0
    reference.add(rmp.leaves.CollisionAvoidance([shelf], spheres=None, repulsion_gain=900.0))
    for q, v in zip(*_states(panda, 10, 2), strict=True):
        np.testing.assert_array_equal(flow.pullback(q, v).f, _general(reference, q, v).f)


def test_a_new_cloud_frame_repacks_and_is_the_one_queried(panda, shelf, cloud):
    flow = _flow(panda, [cloud, shelf])
    collision = flow.leaves[2]
    q, v = _states(panda, 1, 3)
    flow.step(q[0], v[0])
    near = rmp.PointCloud(box_surface_points(3000, center=[0.3, -0.25, 0.3]) + [0.0, 0.1, 0.05])
    before = collision.map.pairs, collision.last.task.x.copy()
    flow.leaves[1].metric_scalar = 600.0  # edits before and after the re-laid leaf, in the same refresh
    collision.update([near, shelf])
    flow.leaves[3].accel_d_gain = 12.0
    flow.step(q[0], v[0])
    reference = _flow(panda, [near, shelf])
    reference.leaves[1].metric_scalar, reference.leaves[3].accel_d_gain = 600.0, 12.0
    np.testing.assert_array_equal(flow.pullback(q[0], v[0]).M, _general(reference, q[0], v[0]).M)
    mine = reference.leaves[2]
    assert collision.last_min_distance == mine.last_min_distance
    np.testing.assert_array_equal(collision.map.pairs, mine.map.pairs)
    assert not np.array_equal(collision.last.task.x, before[1]) or len(before[0]) != len(mine.map.pairs)


def test_an_empty_cloud_is_no_obstacle(panda):
    flow = _flow(panda, [rmp.PointCloud(np.zeros((0, 3)))])
    q, v = _states(panda, 1, 4)
    flow.step(q[0], v[0])
    assert flow.plan().complete and flow.leaves[2].last_min_distance == np.inf
    assert len(flow.leaves[2].map.pairs) == 0


class _Ball(DistanceField):
    """A user's own distance field: a ball of radius 0.1 m at (0.4, 0, 0.4)."""

    def field_query(self, points, phi, normals, curvature, tangents=None):
        offset = points - [0.4, 0.0, 0.4]
        norm = np.linalg.norm(offset, axis=1)
        phi[:] = norm - 0.1
        normals[:] = offset / norm[:, None]
        curvature[:] = 1.0 / norm
        if tangents is not None:
            tangents[:] = 0.0


def test_a_users_own_field_keeps_the_leaf_on_its_own_path(panda, shelf):
    flow = _flow(panda, [shelf])
    collision = flow.leaves[2]
    plan = flow.plan()
    collision.update([shelf, _Ball()])
    assert not fusible(collision) and flow.plan() is not plan and collision in flow.plan().general
    q, v = _states(panda, 1, 5)
    np.testing.assert_array_equal(flow.pullback(q[0], v[0]).f, _general(flow, q[0], v[0]).f)


def test_batches_take_meshes_and_clouds(panda, shelf, cloud):
    flow = _flow(panda, WORLDS["mixed"](shelf, cloud))
    Q, V = _states(panda, 16, 6)
    batch = flow.step_batch(Q, V)
    single = np.array([flow.step(q, v) for q, v in zip(Q, V, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=0.0, atol=1e-12)


def test_a_cloud_swapped_in_two_updates_between_steps_is_the_one_queried(panda):
    """Two updates between steps (no cloud, then a new one of the same sizes): the new one is laid out."""
    box = rmp.Box([0.2, 0.35, 0.2], [0.05, 0.05, 0.1])
    points = box_surface_points(2000, center=[0.3, -0.25, 0.3])
    flow = _flow(panda, [box, rmp.PointCloud(points)])
    collision = flow.leaves[2]
    q, v = _states(panda, 1, 7)
    flow.step(q[0], v[0])
    for shift in (0.05, 0.1, 0.15):
        F = flow.plan().F
        collision.update([box])
        collision.update([box, rmp.PointCloud(points + [0.0, shift, 0.0])])  # the same sizes
        reference = _flow(panda, collision.obstacles)
        np.testing.assert_array_equal(flow.step(q[0], v[0]), reference.step(q[0], v[0]))
        assert flow.plan().F is not F
