"""Mesh obstacles: files, distances and normals against coal and brute force, pieces, bad files."""

from __future__ import annotations

import struct

import coal
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmp
from rmp.errors import GeometryFileError
from rmp.geometry import sdf_kernels
from rmp.geometry.distance import all_distances, pack
from scenarios.shelf_mesh import box_triangles, shelf_triangles, stl_bytes
from scenarios.world_bench import box_mesh

CENTER, HALF = np.array([0.5, -0.1, 0.4]), np.array([0.06, 0.1, 0.2])


def _soup(triangles):
    return triangles.reshape(-1, 3), np.arange(3 * len(triangles)).reshape(-1, 3)


@pytest.fixture(scope="module")
def shelf():
    return rmp.Mesh(*_soup(shelf_triangles()), position=[0.7, 0.0, 0.0])


@pytest.fixture(scope="module")
def box():
    return rmp.Mesh(*_soup(box_triangles(CENTER, HALF)))


def _coal_distances(mesh, points):
    """Exact point-to-surface distances by coal (a 1e-9 m sphere against the triangles)."""
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(mesh.faces), len(mesh.vertices))
    bvh.addVertices(mesh.vertices)
    bvh.addTriangles(mesh.faces)
    bvh.endModel()
    ball, out, nearest = coal.Sphere(1e-9), [], []
    for p in points:
        result = coal.DistanceResult()
        d = coal.distance(
            bvh, coal.Transform3s(), ball, coal.Transform3s(np.eye(3), p), coal.DistanceRequest(), result
        )
        out.append(d)
        nearest.append(np.array(result.getNearestPoint1()))
    return np.array(out), np.array(nearest)


def test_box_mesh_matches_the_box_primitive(box):
    rng = np.random.default_rng(0)
    p = rng.uniform(CENTER - HALF - 0.3, CENTER + HALF + 0.3, (3000, 3))
    exact = all_distances(p, *pack([rmp.Box(CENTER, HALF)]))[:, 0]
    phi, n = np.empty(len(p)), np.empty((len(p), 3))
    box.field_query(p, phi, n, np.empty(len(p)))
    band = np.abs(exact) < box.exact_band_m - 0.01
    np.testing.assert_allclose(phi[band], exact[band], atol=1e-9)
    assert np.max(np.abs(phi - exact)) < box.voxel_m  # interpolated farther (and deep inside)
    assert box.closed and np.all(phi[exact < -0.02] < 0)  # signed: inside is negative


def test_non_convex_shelf_against_coal_and_brute_force(shelf):
    rng = np.random.default_rng(1)
    low, high = shelf.bounds
    p = rng.uniform(low - 0.2, high + 0.2, (600, 3))
    brute = sdf_kernels.brute_distances(p, shelf.vertices, shelf.faces)
    by_coal, on_surface = _coal_distances(shelf, p)
    np.testing.assert_allclose(brute[by_coal > 1e-6], by_coal[by_coal > 1e-6], atol=1e-7)
    phi = shelf.distances(p)
    near = brute < shelf.exact_band_m - 0.01
    np.testing.assert_allclose(np.abs(phi[near]), brute[near], atol=1e-9)
    normals = np.empty((len(p), 3))
    shelf.field_query(p, np.empty(len(p)), normals, np.empty(len(p)))
    outside = near & (phi > 1e-3)
    expected = (p - on_surface)[outside] / by_coal[outside, None]
    np.testing.assert_allclose(normals[outside], expected, atol=1e-6)  # unit, from coal's nearest point
    assert np.max(np.abs(np.abs(phi) - brute)) < shelf.voxel_m
    inside_compartment = np.array([[0.7, 0.0, 0.4], [0.66, 0.1, 0.3]])  # free space inside the shelf
    assert np.all(shelf.distances(inside_compartment) > 0.0)
    assert shelf.distances(np.array([[0.7, 0.0, 0.19]]))[0] < 0.0  # inside the bottom board


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.tuples(*[st.floats(-0.15, 0.15)] * 3), st.floats(0.005, 0.1))
def test_normals_point_from_the_closest_point(offset, lift):
    box = _box_fixture()
    direction = np.asarray(offset) + 1e-3
    p = CENTER + HALF * np.sign(direction) + lift * direction / np.linalg.norm(direction)
    phi, n = np.empty(1), np.empty((1, 3))
    box.field_query(p[None], phi, n, np.empty(1))
    step = 1e-6
    grad = [(box.distances(p + step * e)[0] - box.distances(p - step * e)[0]) / (2 * step) for e in np.eye(3)]
    np.testing.assert_allclose(n[0], grad, atol=1e-5)
    assert abs(np.linalg.norm(n[0]) - 1.0) < 1e-9


_BOX = []


def _box_fixture():
    if not _BOX:
        _BOX.append(rmp.Mesh(*_soup(box_triangles(CENTER, HALF))))
    return _BOX[0]


def test_pieces_of_the_shelf(shelf):
    pieces = shelf.components()
    assert len(pieces) == 5 and all(len(faces) == 12 for _, faces in pieces)


def test_subdivided_box_is_closed_and_exact():
    mesh = box_mesh(5)
    assert mesh.closed and len(mesh.faces) == 6 * 2 * 25
    p = np.array([[0.42, -0.16, 0.56], [0.5, -0.1, 0.3]])
    np.testing.assert_allclose(
        mesh.distances(p),
        all_distances(p, *pack([rmp.Box([0.42, -0.16, 0.25], [0.04, 0.04, 0.25])]))[:, 0],
        atol=1e-9,
    )


def _write_formats(folder, triangles):
    vertices, faces = _soup(triangles)
    (folder / "m.stl").write_bytes(stl_bytes(triangles))
    lines = ["solid m"]
    for tri in triangles:
        lines += [
            "facet normal 0 0 0",
            "outer loop",
            *[f"vertex {x} {y} {z}" for x, y, z in tri],
            "endloop",
            "endfacet",
        ]
    (folder / "ascii.stl").write_text("\n".join([*lines, "endsolid m", ""]))
    obj = [f"v {x} {y} {z}" for x, y, z in vertices] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    (folder / "m.obj").write_text("\n".join(obj) + "\n")
    header = (
        f"ply\nformat ascii 1.0\nelement vertex {len(vertices)}\nproperty float x\nproperty float y\n"
        f"property float z\nelement face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    body = [f"{x} {y} {z}" for x, y, z in vertices] + [f"3 {a} {b} {c}" for a, b, c in faces]
    (folder / "m.ply").write_text(header + "\n".join(body) + "\n")
    return ["m.stl", "ascii.stl", "m.obj", "m.ply"]


def test_every_format_reads_the_same_mesh(tmp_path):
    triangles = box_triangles([0.0, 0.0, 0.0], [0.1, 0.2, 0.3])
    p = np.array([[0.3, 0.1, 0.0], [0.0, 0.0, 0.5], [0.05, 0.05, 0.05]])
    expected = None
    for name in _write_formats(tmp_path, triangles):
        mesh = rmp.Mesh.from_file(tmp_path / name, position=[0.5, 0.0, 0.2], scale=2.0)
        assert len(mesh.faces) == 12 and mesh.closed, name
        d = mesh.distances(p + [0.5, 0.0, 0.2])
        expected = d if expected is None else expected
        np.testing.assert_allclose(d, expected, atol=1e-6, err_msg=name)
    np.testing.assert_allclose(expected, [0.1, -0.1, -0.15], atol=1e-6)  # scale 2: half extents 0.2 0.4 0.6


@pytest.mark.parametrize(
    ("name", "content", "reason"),
    [
        ("absent.stl", None, "no such file"),
        ("empty.stl", b"", "empty"),
        ("shape.xyz", b"1 2 3\n", "unknown mesh extension '.xyz'"),
        (
            "points.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            b"end_header\n0 0 0\n1 0 0\n0 1 0\n",
            "no faces",
        ),
        ("garbage.obj", b"this is not a mesh\n", "cannot read it as a mesh"),
    ],
)
def test_bad_mesh_files_name_the_file_and_the_reason(tmp_path, name, content, reason):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(GeometryFileError) as error:
        rmp.Mesh.from_file(path)
    assert str(path) in str(error.value) and reason in str(error.value)


def test_binary_stl_header_and_count():
    data = stl_bytes(box_triangles([0, 0, 0], [1, 1, 1]))
    assert len(data) == 84 + 12 * 50 and struct.unpack("<I", data[80:84])[0] == 12
