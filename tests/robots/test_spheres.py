"""The shipped control spheres cover each link's collision geometry, and the fit reproduces them."""

import json

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots import fit_spheres, sphere_geometry
from robots.load import spheres_file

NAMES = ["panda", "ur5", "xarm7"]
TOLERANCE = 0.005


@pytest.fixture(scope="module", params=NAMES)
def robot_links(request):
    robot = robots.load(request.param)
    return robot, fit_spheres.link_geometry(robot, TOLERANCE)


def _errors(points, centers, radii):
    """min_s (|v - c_s| - r_s) for each point, computed directly."""
    gaps = np.linalg.norm(points[:, None, :] - centers[None], axis=2) - radii[None]
    return gaps.min(axis=1)


def test_shipped_spheres_cover_every_mesh_vertex(robot_links):
    robot, links = robot_links
    spheres = robot.spheres
    assert len(spheres) > 0
    for name, link in links.items():
        mask = np.array(spheres.frames) == name
        assert mask.any(), f"{robot.name}: link {name} has no spheres"
        errors = _errors(link.vertices, spheres.centers[mask], spheres.radii[mask])
        assert errors.max() <= TOLERANCE, f"{robot.name}/{name}: vertex outside by {errors.max():.4f} m"


def test_shipped_spheres_cover_the_hull_surface_grid(robot_links):
    robot, links = robot_links
    errors = fit_spheres.coverage_errors(links, robot.spheres)
    assert set(errors) == set(links)
    assert max(errors.values()) <= TOLERANCE


def test_vertices_match_the_collision_model_hulls(robot_links):
    # the vertices read from the mesh files, placed in the link frame, are those of the loaded hulls
    robot, links = robot_links
    model = robot.model
    for geometry in robot.collision_model.geometryObjects:
        frame = model.frames[geometry.parentFrame]
        if frame.parentJoint == 0 or not hasattr(geometry.geometry, "points"):
            continue
        hull = np.array(geometry.geometry.points()) * np.asarray(geometry.meshScale)
        transform = frame.placement.inverse() * geometry.placement
        hull = hull @ transform.rotation.T + transform.translation
        vertices = links[frame.name].vertices
        nearest = np.linalg.norm(hull[:, None, :] - vertices[None], axis=2).min(axis=1)
        assert nearest.max() < 1e-6


def test_spheres_sit_on_movable_body_frames(robot_links):
    robot, links = robot_links
    spheres = robot.spheres
    model = robot.model
    assert set(spheres.frames) == set(links)
    for name, frame_id in zip(spheres.frames, spheres.frame_ids, strict=True):
        frame = model.frames[int(frame_id)]
        assert frame.name == name
        assert frame.type == pin.FrameType.BODY
        assert frame.parentJoint != 0, "no spheres on a base fixed to the world"
    assert spheres.centers.shape == (len(spheres), 3)
    assert np.all(spheres.radii > 0)


def test_spheres_are_few_and_not_bloated(robot_links):
    robot, links = robot_links
    spheres = robot.spheres
    frames = np.array(spheres.frames)
    assert len(spheres) <= 60
    for name, link in links.items():
        mask = frames == name
        assert 1 <= mask.sum() <= fit_spheres.MAX_SPHERES
        # every sphere point lies within 5 cm of the link's solid
        assert fit_spheres.bloat_bound(link, spheres.centers[mask], spheres.radii[mask]) <= 0.05


def test_panda_has_hand_and_finger_spheres():
    frames = set(robots.load("panda").spheres.frames)
    assert {"panda_hand", "panda_leftfinger", "panda_rightfinger"} <= frames
    assert "panda_link0" not in frames


def test_shipped_files_are_rounded():
    for name in NAMES:
        rows = json.loads(spheres_file(name).read_text())["spheres"]
        values = np.array([[*row["center"], row["radius"]] for row in rows])
        np.testing.assert_allclose(values, np.round(values, 4), atol=1e-12)


def test_fit_reproduces_the_shipped_file():
    robot = robots.load("panda")
    document = fit_spheres.fit(robot, TOLERANCE)
    text = spheres_file("panda").read_text()
    assert document == json.loads(text)
    assert fit_spheres.dumps(document) == text


def test_check_detects_uncovered_links(robot_links):
    robot, links = robot_links
    spheres = robot.spheres
    shrunk = robots.Spheres(spheres.frames, spheres.frame_ids, spheres.centers, spheres.radii - 2 * TOLERANCE)
    errors = fit_spheres.coverage_errors(links, shrunk)
    assert min(errors.values()) > TOLERANCE
    missing = spheres.select(np.array(spheres.frames) != spheres.frames[0])
    assert fit_spheres.coverage_errors(links, missing)[spheres.frames[0]] == np.inf


def test_check_command_passes_on_shipped_data(capsys):
    assert fit_spheres.main(["ur5", "--check"]) == 0
    assert "ok" in capsys.readouterr().out


def _box_link(half):
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * half
    grid, planes = sphere_geometry._surface_grid(corners, 0.5 * TOLERANCE)
    return fit_spheres.LinkGeometry("box", corners, np.vstack([corners, grid]), (planes,))


def test_depth_of_a_box_is_the_distance_to_its_nearest_face():
    half = np.array([0.05, 0.02, 0.03])
    link = _box_link(half)
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(200, 3)) * half
    expected = np.min(half - np.abs(x), axis=1)
    np.testing.assert_allclose(link.depth(x), expected, atol=1e-12)


def test_fit_link_covers_a_box_and_bounds_its_bloat():
    half = np.array([0.08, 0.02, 0.02])
    link = _box_link(half)
    centers, radii, bloat = fit_spheres.fit_link(link, TOLERANCE)
    assert _errors(link.points, centers, radii).max() <= 1e-12
    # sample the spheres' surfaces: no point farther from the box than the bound
    rng = np.random.default_rng(1)
    u = rng.normal(size=(500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    surface = (centers[:, None, :] + radii[:, None, None] * u[None]).reshape(-1, 3)
    outside = np.linalg.norm(np.maximum(np.abs(surface) - half, 0.0), axis=1)
    assert outside.max() <= bloat + 1e-9
    assert 1 <= len(radii) <= fit_spheres.MAX_SPHERES
