"""Snapshots of a robot loaded by path, and of its control spheres (``rmp robot spheres --snapshot``)."""

import warnings

import numpy as np
from PIL import Image

import robots
from scenarios.cli import main
from tests.robots.arm_urdf import write_arm
from viz.snapshot import SPHERE_RGBA, render_array, sphere_world


def _blue(image):
    r, g, b = (image[..., k].astype(int) for k in range(3))
    return (b > r + 40) & (b > g + 20)


def test_spheres_are_drawn_where_the_robot_is(panda):
    plain = render_array(panda, panda.home, width=320, height=240)
    drawn = render_array(panda, panda.home, width=320, height=240, spheres=True)
    assert _blue(drawn).sum() > 20 * max(1, _blue(plain).sum())
    assert SPHERE_RGBA[2] > SPHERE_RGBA[0]


def test_sphere_world_follows_the_links(panda):
    centers, radii = sphere_world(panda, panda.home)
    assert centers.shape == (len(panda.spheres), 3) and np.all(radii > 0)
    moved = panda.home.copy()
    moved[0] += 1.0
    turned, _ = sphere_world(panda, moved)
    np.testing.assert_allclose(np.linalg.norm(turned[:, :2], axis=1), np.linalg.norm(centers[:, :2], axis=1))


def test_rmp_robot_spheres_snapshot_of_a_urdf(tmp_path, capsys):
    path = write_arm(tmp_path / "arm")
    shot = tmp_path / "arm.png"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["robot", "spheres", str(path), "--snapshot", str(shot)]) == 0
        robot = robots.load(path)
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape == (480, 640, 3) and _blue(image).sum() > 500
    assert len(robot.spheres) > 0


def test_a_urdf_without_visuals_is_drawn_from_its_collision_primitives(tmp_path):
    from viz.scene import _drawable

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robots.load(write_arm(tmp_path / "arm"))
    assert len(robot.visual_model.geometryObjects) == 0
    drawn = _drawable(robot.collision_model)
    assert [g.name for g in drawn.geometryObjects] == [g.name for g in robot.collision_model.geometryObjects]
