"""Robots loaded by path cover their collision geometry, agree with MuJoCo, and reach past obstacles."""

from __future__ import annotations

import coal
import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

from robots.mujoco_model import EE_SITE, build_model
from robots.paths import share_dir
from scenarios.runner import run_scenario
from scenarios.schema import load_scenario
from tests.robots.conftest import UR5_HOME, ur5_urdf

TOLERANCE_M = 0.005


def _on_triangles(vertices, triangles, rng, count):
    """``count`` uniform random points on the triangles (rows of vertex indices), area-weighted."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    pick = rng.choice(len(area), size=count, p=area / area.sum())
    u, v = rng.random((2, count))
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    return a[pick] + u[:, None] * (b - a)[pick] + v[:, None] * (c - a)[pick]


def _unit(rng, count):
    x = rng.normal(size=(count, 3))
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def surface_points(geometry, rng, count=4000):
    """Random points on a collision object's true surface, in its own coordinates [m] (not the fit's)."""
    shape = geometry.geometry
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide)
        p = rng.uniform(-h, h, size=(count, 3))
        axis = rng.integers(0, 3, count)
        p[np.arange(count), axis] = np.where(rng.random(count) < 0.5, -1, 1) * h[axis]
        return np.vstack([p, np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h])
    if isinstance(shape, coal.Cylinder):
        r, h = shape.radius, shape.halfLength
        angle = rng.uniform(0, 2 * np.pi, count)
        radius = np.where(rng.random(count) < 0.5, r, r * np.sqrt(rng.random(count)))
        z = np.where(radius == r, rng.uniform(-h, h, count), np.where(rng.random(count) < 0.5, -h, h))
        return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), z])
    if isinstance(shape, coal.Sphere):
        return shape.radius * _unit(rng, count)
    if isinstance(shape, coal.Capsule):
        p = shape.radius * _unit(rng, count)
        return p + np.column_stack([np.zeros((count, 2)), np.where(p[:, 2] >= 0, 1, -1) * shape.halfLength])
    points = np.array(shape.points(), dtype=float) * np.asarray(geometry.meshScale)
    hull = ConvexHull(points)
    return np.vstack([points, _on_triangles(points, hull.simplices, rng, count)])


def coverage_error(robot, rng):
    """Largest distance [m] of a collision-surface point outside the union of its link's spheres."""
    model, spheres, worst = robot.model, robot.spheres, -np.inf
    frames = np.array(spheres.frames)
    for geometry in robot.collision_model.geometryObjects:
        frame = model.frames[geometry.parentFrame]
        if frame.parentJoint == 0:
            continue  # fixed to the world: no spheres needed
        mask = frames == frame.name
        assert mask.any(), f"{robot.name}: link {frame.name} has no spheres"
        points = surface_points(geometry, rng)
        in_joint = points @ geometry.placement.rotation.T + geometry.placement.translation
        centers = np.array([frame.placement.act(c) for c in spheres.centers[mask]])
        gaps = np.linalg.norm(in_joint[:, None] - centers[None], axis=2) - spheres.radii[mask][None]
        worst = max(worst, float(gaps.min(axis=1).max()))
    return worst


def test_spheres_cover_every_collision_geometry_within_5_mm(path_robot):
    assert path_robot.spheres_origin in ("fitted", "cached")
    assert coverage_error(path_robot, np.random.default_rng(0)) <= TOLERANCE_M


def test_the_arm_has_box_cylinder_and_sphere_geometry(arm):
    kinds = {type(g.geometry) for g in arm.collision_model.geometryObjects}
    assert {coal.Box, coal.Cylinder, coal.Sphere} <= kinds


def test_the_coverage_check_can_fail(arm):
    # shrink every sphere by 6 mm: some surface point is then more than 5 mm out
    shrunk = type(arm.spheres)(
        arm.spheres.frames, arm.spheres.frame_ids, arm.spheres.centers, arm.spheres.radii - 0.006
    )
    from dataclasses import replace

    assert coverage_error(replace(arm, spheres=shrunk), np.random.default_rng(0)) > TOLERANCE_M


def _mass_matrix(model, data):
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    return mass


def test_mujoco_agrees_with_pinocchio(path_robot):
    robot = path_robot
    model = build_model(robot)
    data = mujoco.MjData(model)
    assert model.nq == robot.nq and model.nv == robot.nv
    pdata = robot.model.createData()
    rng = np.random.default_rng(1)
    ee = robot.model.getFrameId(robot.ee_frame)
    for _ in range(5):
        q = rng.uniform(np.maximum(robot.q_min, -np.pi), np.minimum(robot.q_max, np.pi))
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mass = pin.crba(robot.model, pdata, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        np.testing.assert_allclose(_mass_matrix(model, data), mass, atol=1e-9)
        pin.framesForwardKinematics(robot.model, pdata, q)
        np.testing.assert_allclose(
            data.site_xpos[model.site(EE_SITE).id], pdata.oMf[ee].translation, atol=1e-9
        )


ARM_SCENARIO = """
name = "arm_past_a_ball"
robot = "arm.urdf"
duration_s = 3.0

[[targets]]
position = [0.35, 0.25, 0.45]

[[obstacles]]
type = "sphere"
center = [0.3, 0.08, 0.6]
radius = 0.05
"""

UR5_SCENARIO = f"""
name = "ur5_by_path_past_a_ball"
duration_s = 4.0

[robot]
urdf = "{ur5_urdf()}"
ee_frame = "tool0"
package_dirs = ["{share_dir()}"]
home = {list(UR5_HOME)}

[[targets]]
position = [0.30, 0.45, 0.30]

[[obstacles]]
type = "sphere"
center = [0.45, 0.33, 0.40]
radius = 0.06
"""


@pytest.mark.slow
@pytest.mark.parametrize("text", [ARM_SCENARIO, UR5_SCENARIO], ids=["arm", "ur5_by_path"])
def test_closed_loop_reach_past_an_obstacle(text, arm_path, tmp_path):
    import warnings

    (tmp_path / "arm.urdf").write_text(arm_path.read_text())
    file = tmp_path / "scenario.toml"
    file.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scenario = load_scenario(file)
        result = run_scenario(scenario)
    assert result.error is None
    assert result.metrics["success"], result.metrics
    assert result.metrics["collisions"] == 0
    assert result.metrics["min_clearance_m"] > 0.0
