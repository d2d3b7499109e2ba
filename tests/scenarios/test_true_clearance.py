"""The true clearance (collision meshes against obstacles, by coal) agrees with MuJoCo's own distances."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from scenarios.shelf_mesh import shelf_triangles
from scenarios.sim import Simulator
from scenarios.true_clearance import TrueClearance
from scenarios.world_bench import box_surface_points
from tests.conftest import load_robot, random_state
from tests.robots.conftest import ur5_loaded_by_path


def _robot(name: str):
    """The Panda by name, or the UR5 loaded by path."""
    return load_robot(name) if name == "panda" else ur5_loaded_by_path()


def _obstacles():
    triangles = shelf_triangles().reshape(-1, 3)
    shelf = rmp.Mesh(triangles, np.arange(len(triangles)).reshape(-1, 3), position=[0.75, 0.0, 0.0])
    return [
        rmp.Box([0.42, -0.16, 0.25], [0.04, 0.04, 0.25]),
        rmp.Sphere([0.1, 0.45, 0.5], 0.08),
        shelf,
        rmp.PointCloud(box_surface_points(2000, center=[-0.3, -0.3, 0.4], half=[0.05, 0.05, 0.1])),
    ]


@pytest.mark.parametrize("robot_name", ["panda", "ur5"])
def test_true_clearance_matches_mujoco(robot_name):
    robot = load_robot(robot_name)
    obstacles = _obstacles()
    truth = TrueClearance(robot, obstacles)
    sim = Simulator(robot, obstacles)
    rng = np.random.default_rng(11)
    compared = 0
    for _ in range(12):
        q, _ = random_state(robot, rng)
        sim.reset(q)
        expected = sim.min_clearance(distmax=2.0)
        got = truth(q)
        if expected <= 0.0:  # penetration depths are computed differently; signs must agree
            assert got <= 1e-6
            continue
        assert got == pytest.approx(expected, abs=2e-3), (q, got, expected)
        compared += 1
    assert compared >= 6
    assert TrueClearance(robot, [])(robot.home) == np.inf


@pytest.mark.parametrize("robot_name", ["panda", "ur5"])
def test_moved_obstacles_give_the_clearance_of_a_fresh_measure(robot_name):
    robot = load_robot(robot_name)
    obstacles = [
        rmp.Box([0.42, -0.16, 0.25], [0.04, 0.04, 0.25]),
        rmp.Sphere([0.1, 0.45, 0.5], 0.08),
        rmp.Capsule([0.3, 0.3, 0.2], [0.3, 0.3, 0.6], 0.04),
        rmp.Plane([0.0, 0.0, 1.0], -0.3),
    ]
    truth = TrueClearance(robot, obstacles)
    rng = np.random.default_rng(5)
    for _ in range(10):
        index = int(rng.integers(len(obstacles)))
        obstacles[index] = obstacles[index].moved(obstacles[index].position + rng.uniform(-0.15, 0.15, 3))
        truth.move(index, obstacles[index])
        q = random_state(robot, rng)[0]
        assert truth(q) == pytest.approx(TrueClearance(robot, obstacles)(q), abs=1e-12)


@pytest.mark.parametrize("robot_name", ["panda", "ur5 by path"])
def test_several_moves_between_measures_give_the_last_poses(robot_name):
    """Moves are taken at the next measure: only each obstacle's last pose counts, whatever came between."""
    robot = _robot(robot_name)
    obstacles = [rmp.Sphere([0.35, 0.1, 0.45], 0.06), rmp.Box([0.3, -0.3, 0.3], [0.05, 0.05, 0.05])]
    truth = TrueClearance(robot, obstacles)
    rng = np.random.default_rng(8)
    for _ in range(6):
        for _ in range(int(rng.integers(1, 12))):  # a control tick's move each, then one measure
            index = int(rng.integers(len(obstacles)))
            obstacles[index] = obstacles[index].moved(obstacles[index].position + rng.uniform(-0.1, 0.1, 3))
            truth.move(index, obstacles[index])
        q = random_state(robot, rng)[0]
        assert truth(q) == TrueClearance(robot, obstacles)(q)


@pytest.mark.parametrize("robot_name", ["panda", "ur5 by path"])
def test_a_mesh_apart_in_its_pieces_gives_the_distance_to_the_whole_mesh(robot_name):
    import coal
    import pinocchio as pin

    from scenarios.true_clearance import coal_obstacle, coal_pieces

    robot = _robot(robot_name)
    shelf = _obstacles()[2]
    assert len(coal_pieces(shelf)) == len(shelf.components()) > 1
    truth = TrueClearance(robot, [shelf])
    whole, where = coal_obstacle(shelf)
    data, gdata = pin.Data(robot.model), pin.GeometryData(robot.collision_model)
    links = [g.geometry for g in robot.collision_model.geometryObjects]
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = random_state(robot, rng)[0]
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, q)
        request = coal.DistanceRequest()
        exact = min(
            coal.distance(link, placed, whole, where, request, coal.DistanceResult())
            for link, placed in zip(links, gdata.oMg, strict=True)
        )
        assert truth(q) == pytest.approx(exact, abs=1e-9)
