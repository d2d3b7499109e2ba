"""Snapshots that show the motion: the tool's trace, the target, ghosted poses (real MuJoCo rendering)."""

import numpy as np
import pytest

import rmp
from viz.framing import sphere_world
from viz.overlay import motion
from viz.snapshot import render_array, snapshot_view

W, H = 320, 240


def _pixels(view, points):
    uv = view.project(points, W / H)
    return np.stack([(1 - uv[:, 1]) * H / 2, (1 + uv[:, 0]) * W / 2], axis=1)  # (row, col)


def _near(mask, pixels, radius):
    rows, cols = np.nonzero(mask)
    d = np.hypot(rows[:, None] - pixels[None, :, 0], cols[:, None] - pixels[None, :, 1]).min(axis=1)
    return d <= radius


@pytest.fixture(scope="module")
def scene(panda):
    obstacles = [rmp.Box([0.45, -0.15, 0.2], [0.03, 0.03, 0.2])]
    trace = np.array([[0.3 + 0.3 * np.cos(s), -0.3 * np.sin(s), 0.55] for s in np.linspace(0, 1.2, 60)])
    ghosts = [panda.home + np.array([0.9, 0.3, 0, -0.2, 0, 0.3, 0])]
    view = snapshot_view(panda, panda.home, obstacles, trace=trace, ghosts=ghosts, aspect=W / H)
    plain = render_array(panda, panda.home, obstacles, width=W, height=H, view=view).astype(int)
    return obstacles, trace, ghosts, view, plain


def test_the_trace_is_drawn_along_the_path(panda, scene):
    obstacles, trace, _, view, plain = scene
    drawn = render_array(panda, panda.home, obstacles, width=W, height=H, view=view, trace=trace).astype(int)
    changed = np.abs(drawn - plain).max(axis=2) > 40
    assert changed.sum() > 150  # a visible line
    assert _near(changed, _pixels(view, trace), 6.0).mean() > 0.95  # where the path projects
    purple = (drawn[..., 0] > drawn[..., 1] + 60) & (drawn[..., 2] > drawn[..., 1] + 60)
    assert purple[changed].mean() > 0.6


def test_ghosts_are_translucent_poses_where_the_arm_was(panda, scene):
    obstacles, _, ghosts, view, plain = scene
    drawn = render_array(panda, panda.home, obstacles, width=W, height=H, view=view, ghosts=ghosts).astype(
        int
    )
    changed = np.abs(drawn - plain).max(axis=2) > 25
    assert changed.sum() > 800
    centers, radii = sphere_world(panda, ghosts[0])
    assert _near(changed, _pixels(view, centers), 4.0 * W * radii.max() / view.distance_m + 4).mean() > 0.9
    bluish = drawn[..., 2] - drawn[..., 0] > 15
    assert bluish[changed].mean() > 0.6
    # translucent: the floor pattern still shows through, so the ghost is not one flat colour
    assert drawn[changed].std(axis=0).max() > 8.0


def test_the_target_is_a_green_ball_in_a_halo(panda, scene):
    obstacles, _, _, view, plain = scene
    target = np.array([0.5, 0.25, 0.3])
    drawn = render_array(panda, panda.home, obstacles, width=W, height=H, view=view, targets=[target]).astype(
        int
    )

    def green(image):
        return (image[..., 1] > image[..., 0] + 60) & (image[..., 1] > image[..., 2] + 30)

    new = green(drawn) & ~green(plain)  # (the tool-centre site is a small green ball too)
    assert new.sum() > 20
    assert _near(new, _pixels(view, target[None]), 12.0).all()


def test_motion_picks_ghosts_along_the_path():
    t = np.linspace(0.0, 1.0, 101)
    q = np.stack([t, -t], axis=1)
    ee = np.stack([np.minimum(t, 0.5), np.zeros_like(t), np.zeros_like(t)], axis=1)  # stops at 0.5 s
    shown = motion(t, q, ee, until_s=0.8, ghosts=4)
    assert len(shown.trace) == 81
    np.testing.assert_allclose([g[0] for g in shown.ghosts], [0.0, 0.125, 0.25, 0.375], atol=0.006)
    assert motion(t, q, ee, 0.8, ghosts=0).ghosts == []
    assert motion(t, q, np.zeros((101, 3)), 0.8, ghosts=3).ghosts == []  # the tool never moved


def test_the_picture_is_bright(panda, scene):
    plain = scene[-1]
    assert plain.mean() > 150  # a light sky and floor, not a dark room


@pytest.mark.parametrize("name", ["ur5", "so100"])
def test_ghosts_of_other_arms(name):
    import warnings

    import robots

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robots.load(name)
    ghost = robot.home.copy()
    ghost[0] += 1.0  # swung about the base
    view = snapshot_view(robot, robot.home, [], ghosts=[ghost], aspect=W / H)
    plain = render_array(robot, robot.home, [], width=W, height=H, view=view).astype(int)
    drawn = render_array(robot, robot.home, [], width=W, height=H, view=view, ghosts=[ghost]).astype(int)
    changed = np.abs(drawn - plain).max(axis=2) > 25
    assert changed.sum() > 300
    assert (drawn[..., 2] - drawn[..., 0] > 15)[changed].mean() > 0.6  # translucent blue
    centers, _ = sphere_world(robot, ghost)
    rows, cols = np.nonzero(changed)
    pixels = _pixels(view, centers)
    assert pixels[:, 0].min() - 30 < rows.mean() < pixels[:, 0].max() + 30
    assert pixels[:, 1].min() - 30 < cols.mean() < pixels[:, 1].max() + 30
