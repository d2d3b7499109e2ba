"""Finite-difference checks of every task map's Jacobian and ``Jdot q_dot`` at random states of each robot."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from rmp.kinematics import Kinematics
from rmp.maps import FrameAxes, FramePosition, GeometryPairDistance, JointLimitDistance, JointSpace
from rmp.maps.sphere_distance import SphereObstacleDistance
from robots.robot import Spheres
from tests.conftest import random_state

H = 1e-6


def fd_check(robot, task_map, seed: int, rtol: float = 1e-5, atol: float = 1e-6, jdv_atol: float = 1e-5):
    """Compare J and Jdot v of ``task_map`` with central differences along every joint and along v."""
    rng = np.random.default_rng(seed)
    q, v = random_state(robot, rng)
    kin = Kinematics(robot.model)
    task_map.bind(kin)

    def at(qq, vv):
        kin.compute(qq, vv)
        s = task_map.compute(kin)
        return s.x.copy(), s.xd.copy(), s.J.copy(), s.Jdv.copy()

    x, xd, J, jdv = at(q, v)
    assert x.ndim == 2 and J.shape == (*x.shape, robot.nv) and jdv.shape == x.shape
    np.testing.assert_allclose(xd, np.einsum("pmn,n->pm", J, v), atol=1e-12)
    for k in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[k] = H
        xp, *_ = at(q + dq, v)
        xm, *_ = at(q - dq, v)
        np.testing.assert_allclose((xp - xm) / (2 * H), J[..., k], rtol=rtol, atol=atol)
    # Jdot v = d/dt (J(q + t v) v) at t = 0
    _, xdp, *_ = at(q + H * v, v)
    _, xdm, *_ = at(q - H * v, v)
    np.testing.assert_allclose((xdp - xdm) / (2 * H), jdv, rtol=1e-4, atol=jdv_atol)


@pytest.mark.parametrize("seed", range(4))
def test_frame_position(any_robot, seed):
    fd_check(any_robot, FramePosition(any_robot.ee_frame, offset=[0.01, -0.02, 0.03]), seed)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("axes", ["z", "xyz"])
def test_frame_axes(any_robot, seed, axes):
    fd_check(any_robot, FrameAxes(any_robot.ee_frame, axes), seed)


@pytest.mark.parametrize("seed", range(2))
def test_joint_maps(any_robot, seed):
    fd_check(any_robot, JointSpace(), seed)
    fd_check(any_robot, JointSpace(any_robot.joint_names[1:3]), seed)
    fd_check(any_robot, JointLimitDistance(), seed)


def _spheres(robot, rng, count=12):
    """Random spheres on random moving links (frames of the robot's links)."""
    frames = [f for f in robot.model.frames if f.parentJoint > 0]
    chosen = [frames[i] for i in rng.integers(0, len(frames), count)]
    return Spheres(
        tuple(f.name for f in chosen),
        np.array([robot.model.getFrameId(f.name) for f in chosen]),
        rng.uniform(-0.05, 0.05, (count, 3)),
        rng.uniform(0.02, 0.06, count),
    )


OBSTACLE_SETS = {
    "sphere": [rmp.Sphere([0.4, 0.1, 0.5], 0.1), rmp.Sphere([-0.3, 0.3, 0.2], 0.05)],
    "box": [
        rmp.Box([0.5, -0.3, 0.2], [0.1, 0.2, 0.15], rotation=np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]))
    ],
    "capsule": [rmp.Capsule([0.3, -0.4, 0.1], [0.3, 0.4, 0.6], 0.04)],
    "plane": [rmp.Plane([0, 0, 1], -0.2), rmp.Plane([1, 1, 0], 0.9)],
}


@pytest.mark.parametrize("kind", sorted(OBSTACLE_SETS))
@pytest.mark.parametrize("seed", range(3))
def test_sphere_obstacle_distance(any_robot, kind, seed):
    rng = np.random.default_rng(100 + seed)
    fd_check(any_robot, SphereObstacleDistance(_spheres(any_robot, rng), OBSTACLE_SETS[kind]), seed)


def test_sphere_obstacle_distance_moving_obstacle(panda):
    """With an obstacle moving at constant velocity u, x_dot and Jdot v include u exactly."""
    rng = np.random.default_rng(7)
    q, v = random_state(panda, rng)
    u = np.array([0.3, -0.2, 0.1])
    spheres = _spheres(panda, rng)
    kin = Kinematics(panda.model)

    def at(t):
        ob = rmp.Sphere(np.array([0.4, 0.1, 0.5]) + t * u, 0.1, velocity=u)
        m = SphereObstacleDistance(spheres, [ob])
        m.bind(kin)
        kin.compute(q + t * v, v)
        s = m.compute(kin)
        return s.x.copy(), s.xd.copy(), s.Jdv.copy()

    x0, xd0, jdv0 = at(0.0)
    xp, xdp, _ = at(H)
    xm, xdm, _ = at(-H)
    np.testing.assert_allclose((xp - xm) / (2 * H), xd0, atol=1e-6)
    np.testing.assert_allclose((xdp - xdm) / (2 * H), jdv0, atol=1e-5, rtol=1e-4)


def test_sphere_cutoff_drops_far_pairs(panda):
    rng = np.random.default_rng(3)
    kin = Kinematics(panda.model)
    m = SphereObstacleDistance(_spheres(panda, rng), [rmp.Sphere([2.0, 2.0, 2.0], 0.1)], cutoff=0.5)
    m.bind(kin)
    kin.compute(panda.home, np.zeros(panda.nv))
    assert m.compute(kin).count == 0
    assert m.min_distance > 0.5


@pytest.mark.parametrize("seed", range(3))
def test_link_pair_distance_jacobian(any_robot, seed):
    """Coal distances between link hulls: exact Jacobian; Jdot v is the material-point term (documented)."""
    rng = np.random.default_rng(seed)
    q, v = random_state(any_robot, rng)
    m = GeometryPairDistance(any_robot.collision_model, any_robot.self_collision_pairs)
    kin = Kinematics(any_robot.model)
    m.bind(kin)

    def distances(qq):
        kin.compute(qq, v)
        return m.compute(kin).x[:, 0].copy()

    kin.compute(q, v)
    s = m.compute(kin)
    J = s.J[:, 0, :].copy()
    # directional derivative along random joint directions; polytope distances are piecewise smooth, so
    # compare where the distance is clearly positive and check most pairs agree tightly
    for _ in range(3):
        dq = rng.normal(size=any_robot.nv)
        dq /= np.linalg.norm(dq)
        fd = (distances(q + H * dq) - distances(q - H * dq)) / (2 * H)
        err = np.abs(fd - J @ dq)
        positive = s.x[:, 0] > 1e-3
        assert np.median(err[positive]) < 1e-6
        assert np.mean(err[positive] < 1e-4) > 0.9


@pytest.mark.parametrize("seed", range(3))
def test_link_pair_cutoff_keeps_the_pairs_within_it(any_robot, seed):
    """With a cutoff, exactly the pairs closer than it are tasks, and the minimum is the same as without."""
    q, v = random_state(any_robot, np.random.default_rng(seed))
    kin = Kinematics(any_robot.model)
    full = GeometryPairDistance(any_robot.collision_model, any_robot.self_collision_pairs)
    full.bind(kin)
    kin.compute(q, v)
    x = full.compute(kin).x[:, 0].copy()
    for cutoff in (x.min() - 1e-3, np.median(x)):
        cut = GeometryPairDistance(any_robot.collision_model, any_robot.self_collision_pairs, cutoff=cutoff)
        cut.bind(kin)
        state = cut.compute(kin)
        assert cut.min_distance == pytest.approx(full.min_distance, abs=1e-12)
        np.testing.assert_allclose(np.sort(state.x[:, 0]), np.sort(x[x < cutoff]), atol=1e-12)


def _field_obstacles():
    from scenarios.world_bench import box_mesh, box_surface_points

    mesh = box_mesh(4)
    mesh.exact_band_m = 2.0  # every sphere on the exact path (closest triangle)
    return {
        "mesh": [mesh],
        "cloud": [rmp.PointCloud(box_surface_points(3000))],
        "mixed": [rmp.Sphere([0.4, 0.1, 0.5], 0.1), mesh, rmp.PointCloud(box_surface_points(500, seed=1))],
    }


FIELD_SETS = _field_obstacles()


@pytest.mark.parametrize("kind", sorted(FIELD_SETS))
@pytest.mark.parametrize("seed", range(3))
def test_sphere_field_distance(any_robot, kind, seed):
    rng = np.random.default_rng(200 + seed)
    fd_check(any_robot, SphereObstacleDistance(_spheres(any_robot, rng), FIELD_SETS[kind]), seed)


def test_mixed_obstacles_report_indices_in_the_order_given(panda):
    rng = np.random.default_rng(5)
    q, v = random_state(panda, rng)
    kin = Kinematics(panda.model)
    obstacles = FIELD_SETS["mixed"]
    whole = SphereObstacleDistance(panda.spheres, obstacles)
    whole.bind(kin)
    kin.compute(q, v)
    state = whole.compute(kin)
    for index, obstacle in enumerate(obstacles):
        alone = SphereObstacleDistance(panda.spheres, [obstacle])
        alone.bind(kin)
        part = alone.compute(kin)
        mine = whole.obstacle_index == index
        np.testing.assert_array_equal(whole.sphere_index[mine], alone.sphere_index)
        np.testing.assert_allclose(state.x[mine], part.x)
    best = min(range(3), key=lambda i: _alone_min(panda, kin, obstacles[i]))
    assert whole.min_pair[1] == best
    assert whole.min_distance == pytest.approx(_alone_min(panda, kin, obstacles[best]))


def _alone_min(robot, kin, obstacle):
    m = SphereObstacleDistance(robot.spheres, [obstacle])
    m.bind(kin)
    m.compute(kin)
    return m.min_distance
