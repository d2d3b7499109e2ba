"""Meshes and point clouds in the viewers: the HTML recording, the meshcat shapes and the snapshot."""

import numpy as np
import pinocchio as pin
import pytest

import rmp
from scenarios.shelf_mesh import shelf_triangles
from scenarios.world_bench import box_surface_points
from tests.viz.test_record import decoded_commands
from viz import shapes
from viz.record import HtmlRecorder
from viz.snapshot import render_array


def _shelf():
    triangles = shelf_triangles().reshape(-1, 3)
    return rmp.Mesh(triangles, np.arange(len(triangles)).reshape(-1, 3), position=[0.7, 0.0, 0.0])


def _cloud():
    return rmp.PointCloud(box_surface_points(3000, center=[0.4, -0.35, 0.2], half=[0.05, 0.05, 0.2]))


def test_recording_draws_a_mesh_and_a_cloud(panda, tmp_path):
    path = tmp_path / "world.html"
    recorder = HtmlRecorder(path)
    obstacles = [_shelf(), _cloud()]
    recorder.start(panda, obstacles, [(np.array([0.58, 0.0, 0.3]), None)], 0.1)
    data = panda.model.createData()
    for k in range(4):
        q = panda.home + 0.05 * k
        pin.framesForwardKinematics(panda.model, data, q)
        recorder.update(0.03 * k, q, obstacles, np.zeros(3), 0, "collision_rmp")
    recorder.close()
    objects = {
        c["path"]: c for c in decoded_commands(path.read_text(encoding="utf-8")) if c["type"] == "set_object"
    }
    mesh = objects["/meshcat/rmp/obstacles/0/body"]["object"]
    points = objects["/meshcat/rmp/obstacles/1/body"]["object"]
    assert mesh["object"]["type"] == "Mesh" and points["object"]["type"] == "Points"
    geometries = {g["uuid"]: g for g in mesh["geometries"]}
    position = geometries[mesh["object"]["geometry"]]["data"]["attributes"]["position"]
    array = position["array"]
    assert len(np.frombuffer(getattr(array, "data", array), dtype=np.float32)) == 3 * len(_shelf().vertices)


def test_nearest_obstacle_with_meshes_and_clouds():
    points, radii = np.array([[0.4, -0.2, 0.2], [0.6, 0.0, 0.4]]), np.array([0.05, 0.05])
    obstacles = [rmp.Sphere([0.0, 0.9, 0.5], 0.1), _shelf(), _cloud()]
    assert shapes.nearest(points[:1], radii[:1], obstacles) == 2
    assert shapes.nearest(points[1:], radii[1:], obstacles) == 1


def test_snapshot_draws_the_mesh_and_the_cloud_points(panda):
    try:
        bare = render_array(panda, panda.home, [], width=320, height=240)
        shot = render_array(panda, panda.home, [_shelf()], width=320, height=240, points=_cloud().points)
    except rmp.errors.RmpError as error:
        pytest.skip(f"no offscreen OpenGL: {error}")
    red = (shot[..., 0] > shot[..., 2] + 40) & (bare[..., 0] <= bare[..., 2] + 40)
    blue = (shot[..., 2] > shot[..., 0] + 60) & (bare[..., 2] <= bare[..., 0] + 60)
    assert red.sum() > 2000  # the shelf
    assert blue.sum() > 200  # the cloud's points
