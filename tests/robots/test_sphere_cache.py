"""Fitted spheres are cached in the user cache folder: reused on the next load, refitted after an edit."""

from __future__ import annotations

import json
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import robots
from robots import sphere_cache
from robots.load import forget_paths
from tests.robots.arm_urdf import ARM_URDF, write_arm


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv(sphere_cache.ENV, str(folder))
    forget_paths()
    yield folder
    forget_paths()


FAST = robots.FitParameters(tolerance=0.02, max_spheres=3)
"""A coarse fit: the cache works the same for every parameter set."""


def load(path, fit=FAST, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robots.load(path, fit=fit, **options)


def test_second_load_reuses_the_cache_and_edits_refit(cache, tmp_path):
    path = write_arm(tmp_path / "arm")
    fits = sphere_cache.fit_count()
    first = load(path)
    assert first.spheres_origin == "fitted" and sphere_cache.fit_count() == fits + 1
    files = list(cache.glob("*.json"))
    assert len(files) == 1 and json.loads(files[0].read_text())["spheres"]

    forget_paths()  # a new process: only the disk cache is left
    second = load(path)
    assert second is not first
    assert second.spheres_origin == "cached" and sphere_cache.fit_count() == fits + 1
    np.testing.assert_array_equal(second.spheres.centers, first.spheres.centers)
    np.testing.assert_array_equal(second.spheres.radii, first.spheres.radii)
    assert second.spheres.frames == first.spheres.frames

    path.write_text(ARM_URDF.replace('<box size="0.07 0.07 0.3"/>', '<box size="0.09 0.07 0.3"/>'))
    edited = load(path)
    assert edited.spheres_origin == "fitted" and sphere_cache.fit_count() == fits + 2
    assert not np.array_equal(edited.spheres.radii, first.spheres.radii)

    other = load(path, fit=robots.FitParameters(tolerance=0.02, max_spheres=3, sphere_cost=0.001))
    assert other.spheres_origin == "fitted" and sphere_cache.fit_count() == fits + 3
    assert len(list(cache.glob("*.json"))) == 3


def test_an_edited_mesh_refits(cache, tmp_path):
    from tests.robots.test_urdf_load import _copy_wrist_mesh, _mesh_arm

    mesh = _copy_wrist_mesh(tmp_path / "meshes" / "wrist.stl")
    path = _mesh_arm(tmp_path, "meshes/wrist.stl")
    assert load(path).spheres_origin == "fitted"
    forget_paths()
    assert load(path).spheres_origin == "cached"
    forget_paths()
    other = mesh.parent.parent / "other.stl"
    _copy_wrist_mesh(other, "wrist2.stl")
    mesh.write_bytes(other.read_bytes())  # the same file name, another mesh
    assert load(path).spheres_origin == "fitted"


def test_nothing_is_written_inside_the_package(cache, tmp_path):
    package = Path(str(resources.files("robots")))
    before = sorted(p.name for p in (package / "data").iterdir())
    load(write_arm(tmp_path / "arm"))
    assert sorted(p.name for p in (package / "data").iterdir()) == before
    assert list(cache.glob("*.json"))


def test_cache_folder_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv(sphere_cache.ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert sphere_cache.cache_dir() == tmp_path / "rmp-centroids"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert sphere_cache.cache_dir() == Path.home() / ".cache" / "rmp-centroids"


def test_a_corrupt_cache_file_is_refitted(cache, tmp_path):
    path = write_arm(tmp_path / "arm")
    load(path)
    (file,) = cache.glob("*.json")
    file.write_text("{not json")
    forget_paths()
    robot = load(path)
    assert robot.spheres_origin == "fitted" and len(robot.spheres) > 0
