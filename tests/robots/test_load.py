"""``robots.load``: the registry, the models and their limits."""

import numpy as np
import pinocchio as pin
import pytest

import robots

NV = {"panda": 7, "ur5": 6, "xarm7": 7, "ur3": 6, "ur10": 6, "z1": 6, "kinova": 6, "so100": 5, "so101": 5}


@pytest.fixture(scope="module", params=sorted(NV))
def robot(request):
    return robots.load(request.param)


def test_names():
    assert set(robots.names()) >= set(NV)
    assert robots.names() == sorted(robots.names())


def test_unknown_robot_lists_the_valid_names():
    with pytest.raises(robots.UnknownRobot) as info:
        robots.load("no_such_arm")
    message = str(info.value)
    assert "no_such_arm" in message
    for name in NV:
        assert name in message
    assert isinstance(info.value, KeyError)


def test_degrees_of_freedom(robot):
    assert robot.nv == NV[robot.name]
    assert robot.nq == robot.nv
    assert len(robot.joint_names) == robot.nv


def test_ee_frame_exists(robot):
    assert robot.model.existFrame(robot.ee_frame)
    frame_id = robot.model.getFrameId(robot.ee_frame)
    assert robot.model.frames[frame_id].parentJoint > 0


def test_home_within_limits(robot):
    assert robot.home.shape == (robot.nq,)
    assert np.all(robot.home >= robot.q_min)
    assert np.all(robot.home <= robot.q_max)


def test_limit_shapes(robot):
    for limits in (robot.q_min, robot.q_max, robot.v_max, robot.a_max, robot.tau_max):
        assert limits.shape == (robot.nv,)
        assert np.all(np.isfinite(limits))
    assert np.all(robot.q_min < robot.q_max)
    assert np.all(robot.v_max > 0) and np.all(robot.a_max > 0) and np.all(robot.tau_max > 0)


def test_collision_geometry_is_convex_or_primitive(robot):
    import coal

    allowed = (coal.ConvexBase, coal.Box, coal.Sphere, coal.Cylinder, coal.Capsule)
    assert robot.collision_model.ngeoms > 0
    for geometry in robot.collision_model.geometryObjects:
        assert isinstance(geometry.geometry, allowed), (geometry.name, type(geometry.geometry).__name__)


def test_self_collision_pairs(robot):
    pairs = robot.self_collision_pairs
    assert len(pairs) == len(robot.collision_model.collisionPairs) > 0
    names = {g.name for g in robot.collision_model.geometryObjects}
    assert all(a in names and b in names and a != b for a, b in pairs)
    if robot.name == "panda":
        assert len(pairs) == 44


def test_load_is_cached(robot):
    assert robots.load(robot.name) is robot


def test_locked_joints_are_removed():
    panda = robots.load("panda")
    assert set(panda.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert not any("finger" in name for name in panda.joint_names)
    # the fingers stay, welded to the hand
    for finger in ("panda_leftfinger", "panda_rightfinger"):
        assert panda.model.existFrame(finger)


def test_forward_kinematics_at_home_is_finite(robot):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    placement = data.oMf[robot.model.getFrameId(robot.ee_frame)]
    assert np.all(np.isfinite(placement.translation))
