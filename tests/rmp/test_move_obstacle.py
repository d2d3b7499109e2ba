"""CollisionAvoidance.move_obstacle: an obstacle replaced in place gives a full update's steps, bitwise."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from rmp.errors import InvalidGain
from robots.paths import share_dir
from tests.robots.conftest import load_quietly, ur5_urdf


@pytest.fixture(scope="module")
def ur5_by_path():
    """The UR5 loaded by its URDF path (not by its registered name)."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()])


def _rotation_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _obstacles():
    return [
        rmp.Sphere([0.45, 0.2, 0.45], 0.06),
        rmp.Box([0.4, -0.2, 0.3], [0.04, 0.05, 0.2], rotation=_rotation_z(0.3)),
        rmp.Capsule([0.3, 0.3, 0.2], [0.3, 0.3, 0.6], 0.04),
        rmp.Plane([0.0, 0.0, 1.0], -0.05),
    ]


def _flow(robot, resolver, obstacles):
    flow = rmp.Flow(robot, resolver=resolver)
    flow.add(rmp.leaves.Target(robot.ee_frame, [0.35, 0.1, 0.4]))
    flow.add(rmp.leaves.JointLimits())
    flow.add(rmp.leaves.Damping())
    leaf = rmp.leaves.CollisionAvoidance(obstacles, metric_modulation_radius=0.5)
    flow.add(leaf)
    return flow, leaf


def _moves(seed, count):
    """``count`` random (index, translation [m], velocity [m/s]) moves."""
    rng = np.random.default_rng(seed)
    return [
        (int(rng.integers(4)), rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.5, 0.5, 3)) for _ in range(count)
    ]


@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
@pytest.mark.parametrize("resolver", [rmp.Deterministic, rmp.Constrained])
def test_moving_in_place_equals_a_full_update_bit_for_bit(arm, resolver, request):
    robot = request.getfixturevalue(arm)
    moved, moved_leaf = _flow(robot, resolver(), _obstacles())
    updated, updated_leaf = _flow(robot, resolver(), _obstacles())
    rng = np.random.default_rng(7)
    q = robot.home + rng.uniform(-0.2, 0.2, robot.nv)
    v = rng.uniform(-0.5, 0.5, robot.nv)
    np.testing.assert_array_equal(moved.step(q, v), updated.step(q, v))  # both programs exist now
    current = _obstacles()
    for index, shift, velocity in _moves(1, 40):
        current[index] = current[index].moved(current[index].position + shift, velocity)
        moved_leaf.move_obstacle(index, current[index])
        updated_leaf.update(current)
        a, b = moved.step(q, v), updated.step(q, v)
        np.testing.assert_array_equal(a, b)
        assert moved_leaf.last_min_distance == updated_leaf.last_min_distance
    assert moved_leaf.obstacles == current
    Q = np.tile(q, (3, 1)) + rng.uniform(-0.1, 0.1, (3, robot.nv))
    np.testing.assert_array_equal(
        moved.step_batch(Q, np.tile(v, (3, 1))), updated.step_batch(Q, np.tile(v, (3, 1)))
    )


def test_the_moved_obstacle_changes_the_step_and_edits_still_reach_the_program(panda):
    flow, leaf = _flow(panda, rmp.Deterministic(), _obstacles())
    q, v = panda.home.copy(), np.full(panda.nv, 0.2)
    before = flow.step(q, v)
    ball = leaf.obstacles[0]
    leaf.move_obstacle(0, ball.moved(ball.position + [-0.2, -0.1, -0.1], [0.0, 0.3, 0.0]))
    after = flow.step(q, v)
    assert not np.array_equal(before, after)
    leaf.repulsion_gain = 400.0  # an edit after a move repacks the leaf from its moved obstacles
    reference, reference_leaf = _flow(panda, rmp.Deterministic(), leaf.obstacles)
    reference_leaf.repulsion_gain = 400.0
    np.testing.assert_array_equal(flow.step(q, v), reference.step(q, v))


def test_an_obstacle_of_another_kind_takes_the_full_update(panda):
    flow, leaf = _flow(panda, rmp.Deterministic(), _obstacles())
    q, v = panda.home.copy(), np.full(panda.nv, 0.1)
    flow.step(q, v)
    box = rmp.Box([0.45, 0.2, 0.45], [0.05, 0.05, 0.05])
    leaf.move_obstacle(0, box)  # a sphere's place taken by a box: repacked
    expected = _obstacles()
    expected[0] = box
    reference, _ = _flow(panda, rmp.Deterministic(), expected)
    np.testing.assert_array_equal(flow.step(q, v), reference.step(q, v))
    assert leaf.obstacles[0] is box


def test_a_bad_index_names_the_valid_ones(panda):
    _, leaf = _flow(panda, rmp.Deterministic(), _obstacles())
    with pytest.raises(InvalidGain, match=r"valid indices: 0\.\.3"):
        leaf.move_obstacle(4, rmp.Sphere([0.0, 0.0, 1.0], 0.1))


def test_with_a_mesh_and_a_cloud_among_the_obstacles_a_primitive_still_moves_in_place(panda):
    from scenarios.world_bench import box_surface_points

    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float) * 0.1
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    tetrahedron = rmp.Mesh(vertices, faces, position=[0.5, -0.3, 0.2])
    cloud = rmp.PointCloud(box_surface_points(500, center=[0.3, 0.3, 0.5], half=[0.03, 0.03, 0.03]))
    obstacles = [tetrahedron, *_obstacles()[:2], cloud, *_obstacles()[2:]]
    flow, leaf = _flow(panda, rmp.Deterministic(), obstacles)
    q, v = panda.home.copy(), np.full(panda.nv, 0.1)
    flow.step(q, v)
    plan, F = flow.plan(), flow.plan().F
    for index in (1, 2, 4, 5):  # every primitive: rows 0..3 among the primitives
        obstacles[index] = obstacles[index].moved(
            obstacles[index].position + [0.02, -0.01, 0.03], [0.1, 0, 0]
        )
        leaf.move_obstacle(index, obstacles[index])
        assert flow.plan() is plan and plan.F is F  # one row rewritten, nothing repacked
        reference, _ = _flow(panda, rmp.Deterministic(), obstacles)
        np.testing.assert_array_equal(flow.step(q, v), reference.step(q, v))
    assert leaf.obstacles[1] is obstacles[1] and leaf.obstacles[0] is tetrahedron
    near = rmp.PointCloud(cloud.points + [0.0, 0.0, -0.05])
    leaf.move_obstacle(3, near)  # a cloud takes the full update
    assert flow.plan().F is not F and leaf.obstacles[3] is near
    obstacles[3] = near
    reference, _ = _flow(panda, rmp.Deterministic(), obstacles)
    np.testing.assert_array_equal(flow.step(q, v), reference.step(q, v))
