"""The camera framing of snapshots and recordings: everything in the frustum, the arm in sight."""

import warnings

import mujoco
import numpy as np
import pytest

import rmp
import robots
from tests.robots.arm_urdf import write_arm
from tests.viz.test_world_shapes import _cloud, _shelf
from viz import framing
from viz.framing import View, fit, frame, frame_robot, occluded, sphere_world
from viz.snapshot import TARGET_HALO_SCALE, TARGET_RADIUS_M, camera_scale, snapshot_view

TARGETS = [np.array([0.55, -0.3, 0.35])]


@pytest.fixture(scope="module", params=["ur5", "urdf"])
def other_arm(request, tmp_path_factory):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if request.param == "urdf":
            return robots.load(write_arm(tmp_path_factory.mktemp("arm") / "arm"))
        return robots.load(request.param)


def mujoco_frustum(view: View, width: int, height: int):
    """MuJoCo's own camera for ``view``: position, right, up, forward, and the frustum's half tangents."""
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    model.vis.global_.fovy = view.fovy_deg
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = view.lookat
    camera.distance, camera.azimuth, camera.elevation = view.distance_m, view.azimuth_deg, view.elevation_deg
    scene = mujoco.MjvScene(model, maxgeom=10)
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene)
    eye = scene.camera[0]
    position = 0.5 * (np.array(scene.camera[0].pos) + np.array(scene.camera[1].pos))
    forward, up = np.array(eye.forward), np.array(eye.up)
    tan_v = eye.frustum_top / eye.frustum_near
    return position, np.cross(forward, up), up, forward, tan_v * width / height, tan_v


def assert_in_frustum(view: View, centers, radii, width=640, height=480):
    position, right, up, forward, tan_h, tan_v = mujoco_frustum(view, width, height)
    relative = np.asarray(centers, dtype=float).reshape(-1, 3) - position
    depth = relative @ forward
    assert np.all(depth > np.asarray(radii))  # in front of the camera
    assert np.all(np.abs(relative @ right) + radii <= tan_h * depth + 1e-9)
    assert np.all(np.abs(relative @ up) + radii <= tan_v * depth + 1e-9)


def scene_obstacles():
    return [
        rmp.Box([0.45, -0.1, 0.25], [0.04, 0.04, 0.25]),
        rmp.Sphere([0.3, 0.4, 0.6], 0.1),
        _shelf(),
        _cloud(),
    ]


@pytest.mark.parametrize("arm", ["panda", "other"])
def test_the_auto_camera_sees_every_obstacle_target_and_sphere(arm, panda, other_arm):
    robot = panda if arm == "panda" else other_arm
    obstacles = scene_obstacles()
    ghosts = [robot.home + 0.3 * k for k in (1, 2)]
    trace = np.linspace([0.3, 0.0, 0.5], TARGETS[0], 30)
    for width, height in ((640, 480), (800, 300)):
        view = snapshot_view(
            robot, robot.home, obstacles, targets=TARGETS, trace=trace, ghosts=ghosts, aspect=width / height
        )
        for q in (robot.home, *ghosts):
            assert_in_frustum(view, *sphere_world(robot, q), width, height)
        for obstacle in obstacles:
            assert_in_frustum(view, framing.obstacle_corners(obstacle), 0.0, width, height)
        halo = TARGET_HALO_SCALE * TARGET_RADIUS_M * camera_scale(robot)
        assert_in_frustum(view, np.array(TARGETS), halo, width, height)
        assert_in_frustum(view, trace, 0.0, width, height)
        # and it is not framed wastefully: something touches the margin
        uv = view.project(np.concatenate([framing.obstacle_corners(ob) for ob in obstacles]), width / height)
        assert np.abs(uv).max() > 0.6


def test_project_agrees_with_mujoco():
    view = View(np.array([0.2, -0.1, 0.4]), 1.7, 120.0, -25.0, 45.0)
    points = np.random.default_rng(0).uniform(-0.5, 0.5, (20, 3)) + view.lookat
    position, right, up, forward, tan_h, tan_v = mujoco_frustum(view, 640, 480)
    relative = points - position
    depth = relative @ forward
    expected = np.stack([relative @ right / (depth * tan_h), relative @ up / (depth * tan_v)], axis=1)
    np.testing.assert_allclose(view.project(points, 640 / 480), expected, atol=1e-6)


@pytest.mark.parametrize("height_m", [0.05, 2.0])  # a flat scene fills the width, a tall one the height
def test_fit_is_tight_at_the_margin(height_m):
    centers = np.random.default_rng(1).uniform(-0.4, 0.4, (30, 3)) * [1.0, 1.0, height_m]
    radii = np.full(30, 0.05)
    view = fit(centers, radii, 30.0, -30.0, margin=0.1)
    right, up, forward = view.basis()
    relative = centers - view.position
    depth = relative @ forward
    tan_v = np.tan(np.radians(view.fovy_deg) / 2)
    u = (np.abs(relative @ right) + radii) / (depth * tan_v * 4 / 3)
    v = (np.abs(relative @ up) + radii) / (depth * tan_v)
    assert max(u.max(), v.max()) == pytest.approx(0.9, abs=1e-6)  # one sphere touches the margin
    assert min(u.max(), v.max()) <= 0.9 + 1e-9
    assert (u.max() > v.max()) == (height_m < 1.0)


def test_occluded_by_a_box_between_camera_and_point():
    wall = rmp.Box([1.0, 0.0, 0.0], [0.05, 0.5, 0.5])
    camera = np.zeros(3)
    points = np.array([[2.0, 0.0, 0.0], [2.0, 0.0, 1.5], [0.5, 0.0, 0.0], [2.0, 0.3, 0.3]])
    np.testing.assert_array_equal(occluded(camera, points, [wall]), [True, False, False, True])
    np.testing.assert_array_equal(occluded(camera, points, []), [False] * 4)
    mesh_points = np.array([[1.2, 0.0, 0.3], [0.7, 0.0, 1.4]])  # behind the shelf's back wall, and above
    hidden = occluded(np.array([-1.0, 0.0, 0.3]), mesh_points, [_shelf()])
    assert hidden.tolist() == [True, False]


def test_the_view_looks_past_a_pillar_in_front(panda):
    centers, radii = sphere_world(panda, panda.home)
    free = frame(centers, radii, [])
    preferred = free.view
    # a wide pillar between the preferred camera and the arm
    _, _, forward = preferred.basis()
    middle = preferred.lookat - 0.45 * preferred.distance_m * forward
    pillar = rmp.Box([middle[0], middle[1], 0.5], [0.08, 0.08, 0.5], rotation=_yaw(preferred.azimuth_deg))
    chosen = frame(centers, radii, [pillar])
    hidden = [framing.occlusion(v, centers, radii, np.zeros((0, 3)), [pillar]) for v, _ in chosen.candidates]
    at_chosen = framing.occlusion(chosen.view, centers, radii, np.zeros((0, 3)), [pillar])
    assert hidden[0] > 0.3  # the preferred side is blocked ...
    assert at_chosen < 0.5 * max(hidden)  # ... and the chosen side shows clearly more of the arm
    assert chosen.view.azimuth_deg != pytest.approx(preferred.azimuth_deg)
    # nothing in the way: the preferred side, low
    middle = 0.5 * (centers.min(axis=0) + centers.max(axis=0))
    assert free.view.azimuth_deg == pytest.approx(framing.preferred_azimuth(middle))
    assert free.view.elevation_deg == framing.ELEVATION_DEG


def _yaw(azimuth_deg):
    a = np.radians(azimuth_deg)
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


def test_a_fixed_azimuth_is_kept(panda):
    framed = frame_robot(panda, [panda.home], [], azimuth_deg=75.0)
    assert framed.view.azimuth_deg == 75.0 and len(framed.candidates) == 1
