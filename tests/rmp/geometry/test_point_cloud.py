"""Point-cloud obstacles: nearest points against brute force, box-surface clouds, depth images, files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmp
from rmp.errors import GeometryFileError, NonFiniteError, ShapeError
from rmp.geometry.point_cloud import read_points_file
from rmp.kinematics import Kinematics
from rmp.maps.sphere_distance import SphereObstacleDistance
from scenarios.world_bench import box_surface_points
from tests.conftest import random_state


def _brute(points, cloud_points):
    d = np.linalg.norm(points[:, None, :] - cloud_points[None, :, :], axis=2)
    k = np.argmin(d, axis=1)
    return d[np.arange(len(points)), k], cloud_points[k]


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(1, 3000), st.integers(0, 2**31 - 1), st.floats(0.003, 0.05))
def test_nearest_point_against_brute_force(count, seed, cell):
    rng = np.random.default_rng(seed)
    points = rng.normal([0.4, 0.0, 0.4], 0.15, (count, 3))
    cloud = rmp.PointCloud(points, radius=0.01, cell_m=cell)
    queries = rng.normal([0.4, 0.0, 0.4], 0.3, (200, 3))
    phi, n, k = np.empty(200), np.empty((200, 3)), np.empty(200)
    cloud.field_query(queries, phi, n, k)
    exact, nearest = _brute(queries, points)
    got = phi + 0.01
    assert np.all(got >= exact - 1e-12)  # the distance to a point of the cloud, never below the nearest
    close = exact < cloud.h
    np.testing.assert_allclose(got[close], exact[close], atol=1e-12)  # exact near the cloud
    in_grid = np.all((queries >= cloud.origin) & (queries <= cloud.origin + cloud.h * cloud.shape), axis=1)
    excess = (got - exact)[in_grid]
    assert np.count_nonzero(excess > np.sqrt(3) * cloud.h + 1e-12) <= 0.01 * len(excess)  # about a cell
    np.testing.assert_allclose(n[close], (queries[close] - nearest[close]) / exact[close, None], atol=1e-9)
    np.testing.assert_allclose(k, 1.0 / got)


@pytest.mark.parametrize("robot_name", ["panda", "ur5"])
def test_sphere_clearance_to_a_box_cloud_is_within_the_spacing(robot_name, request):
    from tests.conftest import load_robot

    robot = load_robot(robot_name)
    center, half, spacing = np.array([0.45, 0.1, 0.35]), np.array([0.08, 0.12, 0.2]), 0.005
    faces = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        gu = np.arange(-half[u], half[u] + 1e-9, spacing)
        gv = np.arange(-half[v], half[v] + 1e-9, spacing)
        a, b = np.meshgrid(gu, gv, indexing="ij")
        for sign in (-1.0, 1.0):
            block = np.zeros((a.size, 3))
            block[:, axis], block[:, u], block[:, v] = sign * half[axis], a.ravel(), b.ravel()
            faces.append(block)
    cloud = rmp.PointCloud(np.concatenate(faces) + center, radius=1e-6)
    kin, rng = Kinematics(robot.model), np.random.default_rng(3)
    box_map = SphereObstacleDistance(robot.spheres, [rmp.Box(center, half)])
    cloud_map = SphereObstacleDistance(robot.spheres, [cloud])
    box_map.bind(kin)
    cloud_map.bind(kin)
    checked = 0
    for _ in range(40):
        q, v = random_state(robot, rng)
        kin.compute(q, v)
        box_map.compute(kin)
        cloud_map.compute(kin)
        if box_map.min_distance < 0:
            continue
        gap = cloud_map.min_distance - box_map.min_distance
        assert -1e-6 - 1e-9 <= gap <= spacing, (box_map.min_distance, cloud_map.min_distance)
        checked += 1
    assert checked > 10


def test_from_depth_back_projects_and_ignores_empty_pixels():
    fx, fy, cx, cy = 100.0, 120.0, 31.5, 23.5
    depth = np.full((48, 64), 2.0)
    depth[0, :] = 0.0
    depth[1, :5] = np.nan
    depth[2, :3] = np.inf
    pose = np.eye(4)
    pose[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # optical z along world x
    pose[:3, 3] = [0.1, 0.2, 0.3]
    cloud = rmp.PointCloud.from_depth(depth, (fx, fy, cx, cy), pose)
    assert len(cloud) == 48 * 64 - 64 - 5 - 3
    np.testing.assert_allclose(cloud.points[:, 0], 2.1)  # every return on the plane 2 m ahead
    strided = rmp.PointCloud.from_depth(
        depth, np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]]), pose, stride=4
    )
    assert len(strided) == 12 * 16 - 16  # rows 0, 4, 8, ...: only row 0 is empty
    centre = np.zeros((48, 64))
    centre[23, 31] = 1.0
    point = rmp.PointCloud.from_depth(centre, (fx, fy, 31.0, 23.0), pose).points
    np.testing.assert_allclose(point, [[1.1, 0.2, 0.3]], atol=1e-12)


def test_bad_points_are_rejected():
    with pytest.raises(ShapeError):
        rmp.PointCloud(np.zeros((4, 2)))
    with pytest.raises(NonFiniteError):
        rmp.PointCloud(np.array([[0.0, 0.0, np.nan]]))
    empty = rmp.PointCloud(np.zeros((0, 3)))
    assert np.isinf(empty.distances(np.zeros((1, 3)))).all()


def test_point_files(tmp_path):
    points = box_surface_points(500)
    np.save(tmp_path / "p.npy", points)
    ascii_ply = (
        "ply\nformat ascii 1.0\nelement vertex 500\nproperty double x\nproperty double y\n"
        "property double z\nend_header\n"
    )
    (tmp_path / "a.ply").write_text(
        ascii_ply + "\n".join(" ".join(repr(float(x)) for x in row) for row in points) + "\n"
    )
    header = (
        "ply\nformat binary_little_endian 1.0\nelement vertex 500\nproperty float x\nproperty float y\n"
        "property float z\nproperty uchar red\nend_header\n"
    )
    rows = np.zeros(500, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1")])
    rows["x"], rows["y"], rows["z"] = points.T
    (tmp_path / "b.ply").write_bytes(header.encode() + rows.tobytes())
    np.testing.assert_allclose(read_points_file(tmp_path / "p.npy"), points)
    np.testing.assert_allclose(read_points_file(tmp_path / "a.ply"), points)
    np.testing.assert_allclose(read_points_file(tmp_path / "b.ply"), points, atol=1e-6)
    assert len(rmp.PointCloud.from_file(tmp_path / "b.ply")) == 500


@pytest.mark.parametrize(
    ("name", "make", "reason"),
    [
        ("absent.npy", None, "no such file"),
        ("empty.npy", lambda p: p.write_bytes(b""), "empty"),
        ("nan.npy", lambda p: np.save(p, np.array([[0.0, 1.0, np.nan], [0, 0, 0]])), "not finite"),
        ("flat.npy", lambda p: np.save(p, np.zeros((5, 2))), "(N, 3)"),
        ("none.npy", lambda p: np.save(p, np.zeros((0, 3))), "no points"),
        ("scan.xyz", lambda p: p.write_text("0 0 0\n"), "unknown point-cloud extension '.xyz'"),
        ("bad.ply", lambda p: p.write_text("hello\n"), "not a PLY file"),
    ],
)
def test_bad_point_files_name_the_file_and_the_reason(tmp_path, name, make, reason):
    path = tmp_path / name
    if make is not None:
        make(path)
    with pytest.raises(GeometryFileError) as error:
        read_points_file(path)
    assert str(path) in str(error.value) and reason in str(error.value)


def test_update_swaps_the_cloud_and_keeps_the_mesh_grid(panda):
    from scenarios.world_bench import box_mesh

    mesh = box_mesh(3)
    leaf = rmp.leaves.CollisionAvoidance([mesh, rmp.PointCloud(box_surface_points(2000))])
    flow = rmp.Flow(panda, resolver=rmp.Deterministic(), leaves=[leaf])
    flow.step(panda.home, np.zeros(panda.nv))
    grid = mesh.grid
    near = rmp.PointCloud(box_surface_points(2000) + [-0.1, 0.05, 0.1])
    before = leaf.last_min_distance
    leaf.update([mesh, near])
    flow.step(panda.home, np.zeros(panda.nv))
    assert mesh.grid is grid  # not rebuilt
    assert leaf.obstacles[1] is near and leaf.last_min_distance != before
