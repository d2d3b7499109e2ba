"""The simulator's per-step shortcuts: ``collided`` says what the listed contacts say; a sphere is posed."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import rmp
from rmp.geometry.primitives import Box, Capsule, Plane, Sphere
from scenarios.shelf_mesh import shelf_triangles
from scenarios.sim import FLOOR_INDEX, Simulator
from tests.conftest import load_robot, random_state


def _obstacles():
    triangles = shelf_triangles().reshape(-1, 3)
    shelf = rmp.Mesh(triangles, np.arange(len(triangles)).reshape(-1, 3), position=[0.7, -0.4, 0.0])
    return [
        Sphere([0.5, 0.0, 0.5], 0.08),
        Box([0.4, 0.3, 0.3], [0.1, 0.05, 0.1], rotation=pin.rpy.rpyToMatrix(0.3, 0.2, 0.1)),
        Capsule([0.3, -0.3, 0.2], [0.3, -0.3, 0.6], 0.05),
        Plane([0.0, 0.0, -1.0], offset=-0.95),
        shelf,
    ]


def _listed(sim: Simulator) -> bool:
    """``collided`` by its definition: a listed contact with an obstacle (not the floor) that penetrates."""
    return any(c.distance < 0.0 and c.obstacle >= 0 for c in sim.contacts())


@pytest.mark.parametrize("robot_name", ["panda", "ur5"])
def test_collided_agrees_with_the_listed_contacts(robot_name):
    robot = load_robot(robot_name)
    sim = Simulator(robot, _obstacles(), moving=[0, 1])
    bodies = [sim.model.body(i).name for i in range(sim.model.nbody)]
    links = [name for name in bodies if name in {frame.name for frame in robot.model.frames}]
    rng = np.random.default_rng(3)
    seen = {"none": 0, "touching": 0, "collided": 0, "floor": 0}
    for trial in range(80):
        q, v = random_state(robot, rng)
        sim.reset(q, v)
        if trial % 2:  # bring the moving sphere and box onto (or just off) a link
            for index in (0, 1):
                link = links[int(rng.integers(1, len(links)))]
                centre = sim.data.xpos[sim.model.body(link).id] + rng.uniform(-0.12, 0.12, 3)
                sim.set_obstacle_pose(index, centre)
        if trial % 3 == 0:
            sim.step(rng.normal(size=robot.nv))
        fresh = sim.collided()  # from the contact arrays: nothing was detected at this state yet
        contacts = sim.contacts()
        assert fresh == _listed(sim), (trial, contacts)
        assert sim.collided() == fresh  # from the listed contacts
        seen["collided" if fresh else "touching" if contacts else "none"] += 1
        seen["floor"] += any(c.obstacle == FLOOR_INDEX and c.distance < 0.0 for c in contacts)
    assert min(seen.values()) > 0, seen


def test_collided_after_the_state_changes(panda):
    """The contacts are detected again after a step, a reset or a moved obstacle."""
    sim = Simulator(panda, [Sphere([2.0, 2.0, 2.0], 0.1)], moving=[0], floor=False)
    assert not sim.collided()
    elbow = sim.data.xpos[sim.model.body("panda_link4").id].copy()
    sim.set_obstacle_pose(0, elbow)
    assert sim.collided() and _listed(sim)
    sim.set_obstacle_pose(0, elbow + 1.0)
    assert not sim.collided()
    sim.set_obstacle_pose(0, elbow)
    sim.reset()  # the obstacle goes back to where the world was built with it
    assert not sim.collided()
    sim.set_obstacle_pose(0, elbow)
    sim.step(np.zeros(panda.nv))
    assert sim.collided()


def test_a_moving_sphere_is_posed_like_any_frame(panda):
    """``set_obstacle`` of a sphere writes the identity's quaternion, even after a rotated pose."""
    sphere = Sphere([0.5, 0.0, 0.4], 0.05)
    sim = Simulator(panda, [sphere, Box([1.0, 1.0, 1.0], [0.1, 0.1, 0.1])], moving=[0, 1])
    mocap = sim.model.body_mocapid[sim.model.geom_bodyid[sim.model.geom("obstacle_0").id]]
    expected = np.zeros(4)
    mujoco.mju_mat2Quat(expected, np.eye(3).reshape(9))
    sim.set_obstacle_pose(0, [0.4, 0.1, 0.5], pin.rpy.rpyToMatrix(0.3, 0.2, 0.1))
    assert not np.array_equal(sim.data.mocap_quat[mocap], expected)
    sim.set_obstacle(0, sphere.moved([0.5, 0.1, 0.4]))
    assert sim.data.mocap_quat[mocap].tobytes() == expected.tobytes()
    np.testing.assert_array_equal(sim.data.mocap_pos[mocap], [0.5, 0.1, 0.4])
    position, rotation = sim.obstacle_pose(0)
    np.testing.assert_array_equal(position, [0.5, 0.1, 0.4])
    np.testing.assert_allclose(rotation, np.eye(3), atol=1e-15)
    box = Box([0.9, 1.0, 1.0], [0.1, 0.1, 0.1], rotation=pin.rpy.rpyToMatrix(0.0, 0.0, 0.5))
    sim.set_obstacle(1, box)  # a rotated frame: converted
    np.testing.assert_allclose(sim.obstacle_pose(1)[1], box.rotation, atol=1e-12)
