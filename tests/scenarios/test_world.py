"""Mesh and point-cloud obstacles, depth cameras and the true clearance, in scenario files and closed loop."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from scenarios.build import build_flow
from scenarios.cli import main
from scenarios.runner import run_scenario
from scenarios.schema import load_scenario
from scenarios.shelf_mesh import OUTPUT, box_triangles, shelf_triangles, stl_bytes
from scenarios.world_bench import box_surface_points

#: per robot: a target and a box (centre, half extents) in the way, as in box_reach and ur5_reach_avoid
TASKS = {
    "panda": ([0.40, -0.35, 0.30], [0.42, -0.16, 0.25], [0.04, 0.04, 0.25]),
    "ur5": ([0.30, 0.45, 0.30], [0.45, 0.33, 0.40], [0.05, 0.05, 0.05]),
}


def _scenario(robot: str, obstacle: str, extra: str = "", duration: float = 5.0) -> str:
    target, _, _ = TASKS[robot]
    return (
        f'name = "world_{robot}"\nrobot = "{robot}"\nduration_s = {duration}\n\n'
        f"[[targets]]\nposition = {target}\n\n[[obstacles]]\n{obstacle}\n{extra}"
    )


def _files(tmp_path, robot: str) -> dict[str, str]:
    _, center, half = TASKS[robot]
    (tmp_path / "box.stl").write_bytes(stl_bytes(box_triangles(center, half)))
    np.save(tmp_path / "box.npy", box_surface_points(20000, center=center, half=half))
    box = f'type = "box"\ncenter = {center}\nhalf_extents = {half}'
    return {
        "mesh": 'type = "mesh"\nfile = "box.stl"',
        "points": 'type = "points"\nfile = "box.npy"\nradius = 0.005',
        "box": box,
    }


def test_shelf_file_is_the_generators_output():
    assert OUTPUT.read_bytes() == stl_bytes(shelf_triangles())


def test_mesh_and_points_obstacles_load_relative_to_the_file(tmp_path):
    kinds = _files(tmp_path, "panda")
    for kind in ("mesh", "points"):
        path = tmp_path / f"{kind}.toml"
        path.write_text(_scenario("panda", kinds[kind]))
        setup = build_flow(load_scenario(path))
        obstacle = setup.collision_leaf.obstacles[0]
        assert isinstance(obstacle, rmp.Mesh if kind == "mesh" else rmp.PointCloud)
        inside = np.array([[0.42, -0.16, 0.25]])
        assert obstacle.distances(inside)[0] < 0.0 if kind == "mesh" else obstacle.distances(inside)[0] > 0.03


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["panda", "ur5"])
@pytest.mark.parametrize("kind", ["mesh", "points"])
def test_closed_loop_past_a_mesh_and_a_cloud(tmp_path, robot, kind):
    path = tmp_path / f"{kind}.toml"
    path.write_text(_scenario(robot, _files(tmp_path, robot)[kind]))
    result = run_scenario(load_scenario(path))
    m = result.metrics
    assert result.error is None and m["success"], m
    assert m["min_true_clearance_m"] > 0.0 and m["collisions"] == 0
    assert not result.series["contact"].any()


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_depth_camera_scenario_never_gives_the_flow_the_obstacle(tmp_path, robot):
    if robot == "panda":
        scenario = load_scenario("box_reach_camera")
    else:
        camera = "[[cameras]]\nposition = [1.2, 0.9, 0.9]\nlook_at = [0.45, 0.33, 0.40]\nwidth = 120\n"
        path = tmp_path / "camera.toml"
        path.write_text(_scenario(robot, _files(tmp_path, robot)["box"], camera))
        scenario = load_scenario(path)
    setup = build_flow(scenario)
    assert setup.collision_leaf.obstacles == []
    given = []
    update = setup.collision_leaf.update

    def spy(obstacles):
        given.extend(type(ob) for ob in obstacles)
        update(obstacles)

    setup.collision_leaf.update = spy
    result = run_scenario(scenario, setup=setup)
    m = result.metrics
    assert result.error is None and m["success"], m
    assert result.extra["camera_frames"] >= 5 and set(given) == {rmp.PointCloud}
    assert len(result.extra["camera_cloud"]) > 50
    assert m["min_true_clearance_m"] > 0.0 and not result.series["contact"].any()


@pytest.mark.slow
def test_report_says_which_clearance_is_which(capsys):
    assert main(["run", "shelf_mesh_reach"]) == 0
    out = capsys.readouterr().out
    assert "(control spheres)" in out and "(collision meshes, coal)" in out


def _files_in(root):
    return sorted(p.relative_to(root) for p in root.rglob("*"))


BAD_FILES = [
    ("missing_mesh", 'type = "mesh"\nfile = "absent.stl"', None, "absent.stl", "no such file"),
    ("empty_mesh", 'type = "mesh"\nfile = "empty.stl"', ("empty.stl", b""), "empty.stl", "empty"),
    (
        "mesh_without_faces",
        'type = "mesh"\nfile = "dots.ply"',
        ("dots.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
         b"property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"),
        "dots.ply",
        "no faces",
    ),
    ("mesh_extension", 'type = "mesh"\nfile = "a.3ds"', ("a.3ds", b"x"), "a.3ds", "unknown mesh extension"),
    ("points_extension", 'type = "points"\nfile = "a.txt"', ("a.txt", b"0\n"), "a.txt", "point-cloud ext"),
    ("empty_points", 'type = "points"\nfile = "a.npy"', ("a.npy", np.zeros((0, 3))), "a.npy", "no points"),
    (
        "nonfinite_points",
        'type = "points"\nfile = "nan.npy"',
        ("nan.npy", np.array([[0.4, 0.2, 0.2], [np.nan, 0.0, 0.0]])),
        "nan.npy",
        "not finite",
    ),
]  # fmt: skip


@pytest.mark.parametrize(
    ("case", "obstacle", "content", "name", "reason"), BAD_FILES, ids=[c[0] for c in BAD_FILES]
)
def test_bad_geometry_files_exit_2_and_write_nothing(tmp_path, capsys, case, obstacle, content, name, reason):
    if content is not None:
        file, data = content
        if isinstance(data, bytes):
            (tmp_path / file).write_bytes(data)
        else:
            np.save(tmp_path / file, data)
    path = tmp_path / "bad.toml"
    path.write_text(_scenario("panda", obstacle))
    before = _files_in(tmp_path)
    status = main(["run", str(path), "--out", str(tmp_path / "out"), "--json"])
    err = capsys.readouterr().err
    assert status == 2, err
    assert _files_in(tmp_path) == before
    assert str(path) in err and "obstacles[0].file" in err and name in err and reason in err, err
    assert main(["check", str(path)]) == 2
