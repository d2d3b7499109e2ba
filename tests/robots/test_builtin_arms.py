"""Every built-in arm: registered, a sensible home (free, well conditioned, in front), grippers locked."""

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

import robots
from robots.mesh_convert import mujoco_readable
from robots.mujoco_model import build_spec
from tests.conftest import ALL_ROBOTS, load_robot

REQUIRED = {"panda", "ur3", "ur5", "ur10", "xarm7", "z1", "kinova", "so100", "so101"}
GRIPPERS = {"panda": "finger", "z1": "Gripper", "so100": "gripper", "so101": "gripper"}


@pytest.fixture(scope="module", params=ALL_ROBOTS)
def arm(request):
    robot = load_robot(request.param)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    return robot, data


def test_the_arms_of_example_robot_data_are_registered():
    assert REQUIRED <= set(robots.names())


def test_home_keeps_away_from_the_joint_limits(arm):
    robot, _ = arm
    span = robot.q_max - robot.q_min
    margin = np.minimum(robot.home - robot.q_min, robot.q_max - robot.home) / span
    assert np.all(margin >= 0.05), dict(zip(robot.joint_names, margin.round(3), strict=True))


def test_home_is_free_of_self_contact(arm):
    robot, _ = arm
    model, geometry = robot.model, robot.collision_model
    data, gdata = model.createData(), pin.GeometryData(geometry)
    pin.updateGeometryPlacements(model, data, geometry, gdata, robot.home)
    for pair in geometry.collisionPairs:
        a, b = geometry.geometryObjects[pair.first], geometry.geometryObjects[pair.second]
        distance = coal.distance(
            a.geometry,
            gdata.oMg[pair.first],
            b.geometry,
            gdata.oMg[pair.second],
            coal.DistanceRequest(),
            coal.DistanceResult(),
        )
        assert distance > 0.005, (a.name, b.name, distance)


def test_home_tool_is_in_front_and_above_the_floor(arm):
    robot, data = arm
    tool = data.oMf[robot.model.getFrameId(robot.ee_frame)].translation
    assert tool[0] > 0.05 and tool[2] > 0.05, tool


def test_home_is_not_singular(arm):
    """The tool position moves at least 5 cm/rad along every direction at home."""
    robot, _ = arm
    data = robot.model.createData()
    jacobian = pin.computeFrameJacobian(
        robot.model, data, robot.home, robot.model.getFrameId(robot.ee_frame), pin.LOCAL_WORLD_ALIGNED
    )
    assert np.linalg.svd(jacobian[:3], compute_uv=False).min() > 0.05


def test_acceleration_limits(arm):
    robot, _ = arm
    assert robot.a_max.shape == (robot.nv,) and np.all(robot.a_max > 0.0)
    assert robot.nq == robot.nv  # continuous joints are loaded bounded


@pytest.mark.parametrize("name", sorted(GRIPPERS))
def test_grippers_are_locked(name):
    robot = load_robot(name)
    assert robot.locked and not any(GRIPPERS[name] in joint for joint in robot.joint_names)


def test_every_arm_has_control_spheres_on_its_moving_links(arm):
    robot, _ = arm
    moving = {
        robot.model.frames[g.parentFrame].name
        for g in robot.collision_model.geometryObjects
        if robot.model.frames[g.parentFrame].parentJoint > 0
    }
    assert set(robot.spheres.frames) == moving


def test_kinova_collada_meshes_reach_mujoco_as_stl(mesh_cache):
    spec = build_spec(load_robot("kinova"))
    files = [Path(mesh.file) for mesh in spec.meshes]
    assert files and all(mujoco_readable(f) and f.is_file() for f in files)
    assert all(f.parent == mesh_cache for f in files)
    spec.compile()
