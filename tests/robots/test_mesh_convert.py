"""Meshes MuJoCo cannot decode are converted once to STL in the cache folder, from coal's reading of them."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from robots.mesh_convert import CACHE_ENV, MeshError, cache_dir, mujoco_mesh, read_triangles, stl_bytes
from robots.paths import share_dir

KINOVA_MESHES = share_dir() / "example-robot-data" / "robots" / "kinova_description" / "meshes"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache"


def compiled_mesh(path: Path) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    mesh = spec.add_mesh()
    mesh.name, mesh.file = "m", str(path)
    geom = spec.worldbody.add_geom()
    geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, "m"
    return spec.compile()


def test_cache_folder_follows_the_environment(cache):
    assert cache_dir() == cache


def test_readable_meshes_are_not_copied(cache):
    stl = share_dir() / "example-robot-data" / "robots" / "ur_description" / "meshes" / "ur5" / "collision"
    path = next(stl.glob("*.stl"))
    assert mujoco_mesh(path) == path
    assert not cache.exists()


def test_collada_mesh_becomes_an_stl_with_the_same_vertices(cache):
    source = KINOVA_MESHES / "arm.dae"
    converted = mujoco_mesh(source)
    assert converted.parent == cache and converted.suffix == ".stl"
    vertices, triangles = read_triangles(source)
    model = compiled_mesh(converted)
    assert model.nmesh == 1
    # MuJoCo recentres a mesh at its centroid; its extent is the source's, to float32 round-off
    extent = np.ptp(model.mesh_vert, axis=0)
    np.testing.assert_allclose(np.sort(extent), np.sort(np.ptp(vertices, axis=0)), atol=1e-5)
    assert model.mesh_facenum[0] == len(triangles)


def test_second_conversion_reuses_the_file(cache):
    source = KINOVA_MESHES / "shoulder.dae"
    first = mujoco_mesh(source)
    stamp = first.stat().st_mtime_ns
    assert mujoco_mesh(source) == first and first.stat().st_mtime_ns == stamp
    assert len(list(cache.iterdir())) == 1  # no temporary file left behind


def test_an_edited_mesh_gets_a_new_file(cache, tmp_path):
    copy = tmp_path / "part.dae"
    copy.write_bytes((KINOVA_MESHES / "ring_small.dae").read_bytes())
    first = mujoco_mesh(copy)
    copy.write_bytes((KINOVA_MESHES / "ring_big.dae").read_bytes())
    second = mujoco_mesh(copy)
    assert first != second and first.is_file() and second.is_file()


def test_missing_mesh_is_named(cache, tmp_path):
    missing = tmp_path / "gone.dae"
    with pytest.raises(MeshError, match="gone.dae"):
        mujoco_mesh(missing)


def test_unreadable_mesh_is_named(cache, tmp_path):
    bad = tmp_path / "broken.dae"
    bad.write_text("<COLLADA>not a mesh")
    with pytest.raises(MeshError, match="broken.dae"):
        mujoco_mesh(bad)
    assert not cache.exists() or not any(cache.iterdir())


def test_stl_layout():
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    data = stl_bytes(vertices, np.array([[0, 1, 2]]), "tri")
    assert len(data) == 80 + 4 + 50
    assert int.from_bytes(data[80:84], "little") == 1
    np.testing.assert_allclose(np.frombuffer(data[84:96], "<f4"), [0.0, 0.0, 1.0])  # the facet normal
