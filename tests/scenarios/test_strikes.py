"""Obstacle strikes: which contact episodes a moving obstacle made, and the moving generator's sweeps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from rmp.geometry import Sphere
from scenarios.moving import AMPLITUDE_M, TARGET_CLEARANCE_M
from scenarios.obstacles import build_primitive, point_distance
from scenarios.robot_source import load_robot
from scenarios.strikes import _nearest, contact_onsets, obstacle_strikes
from scenarios.suite import aggregate, generate, workspace_scale

DT = 0.001


def test_contact_onsets_are_rising_edges():
    flags = np.array([1, 1, 0, 0, 1, 0, 1, 1, 1], dtype=bool)
    np.testing.assert_array_equal(contact_onsets(flags), [0, 4, 6])
    assert contact_onsets(np.zeros(0, dtype=bool)).size == 0


def _wrist(robot, q):
    """The origin of the last joint [m] (on the links, where the tool frame may lie between fingers)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    return data.oMi[robot.model.njoints - 1].translation.copy()


def _wrist_jacobian(robot, q):
    """The world-frame linear Jacobian (3, nv) of the last joint's origin."""
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    return pin.getJointJacobian(robot.model, data, robot.model.njoints - 1, world)[:3]


def _outward(point):
    """The horizontal unit vector from the base axis through ``point``."""
    return np.array([point[0], point[1], 0.0]) / np.hypot(point[0], point[1])


def _series(robot, qs, centers, radius):
    """The per-step series a run would record: contact where coal finds the sphere inside a link."""
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    contact = [
        _nearest(robot, data, gdata, q, [Sphere(c, radius)])[0] < 0.0
        for q, c in zip(qs, centers, strict=True)
    ]
    return {
        "q": np.array(qs),
        "obstacle_positions": np.array(centers)[:, None, :],
        "contact": np.array(contact),
    }


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_an_obstacle_that_flies_into_an_arm_at_rest_is_a_strike(name):
    robot = load_robot(name)
    tool = _wrist(robot, robot.home)
    out = _outward(tool)  # it comes at the tool from outside, at 1 m/s
    centers = [tool + (0.3 - 1.0 * k * DT) * out for k in range(400)]
    series = _series(robot, [robot.home] * 400, centers, 0.03)
    assert contact_onsets(series["contact"]).size == 1 and not series["contact"][0]
    sphere = Sphere(centers[0], 0.03)
    assert obstacle_strikes(robot, [sphere], [0], series, DT) == 1
    assert obstacle_strikes(robot, [sphere], [], series, DT) == 0  # a static obstacle never strikes


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_an_arm_that_drives_into_a_slower_obstacle_is_not_a_strike(name):
    robot = load_robot(name)
    tool = _wrist(robot, robot.home)
    out = _outward(tool)
    qs = [robot.home]
    for _ in range(399):  # resolved rate: the wrist moves outward at 0.5 m/s
        qs.append(qs[-1] + DT * np.linalg.pinv(_wrist_jacobian(robot, qs[-1])) @ (0.5 * out))
    centers = [tool + (0.15 + 0.05 * k * DT) * out for k in range(400)]  # it recedes at 0.05 m/s
    series = _series(robot, qs, centers, 0.03)
    assert contact_onsets(series["contact"]).size == 1 and not series["contact"][0]
    assert obstacle_strikes(robot, [Sphere(centers[0], 0.03)], [0], series, DT) == 0


def test_aggregate_sums_the_strikes():
    row = {"success": False, "time_to_target_s": None, "min_clearance_m": 0.0, "collisions": 3,
           "joint_limit_violations": 0, "max_velocity_ratio": 0.5, "control_step_us_median": 1.0}  # fmt: skip
    numbers = aggregate([{**row, "obstacle_strikes": 2}, {**row, "obstacle_strikes": 1}, row])
    assert numbers["collisions"] == 9 and numbers["obstacle_strikes"] == 3


@pytest.mark.parametrize("name", ["panda", "so100"])
def test_whole_sweeps_stay_clear_of_the_target_at_the_arms_scale(name):
    scale = workspace_scale(name)
    swept = 0
    for scenario in generate("reach-avoid", 8, seed=3, robot=name, obstacle_speed_mps=1.0):
        target = np.array(scenario.targets[0].position)
        for spec in scenario.obstacles:
            if spec.motion is None:
                continue
            swept += 1
            a, b = (np.array(w) for w in spec.motion.waypoints)
            assert np.linalg.norm(a - b) == pytest.approx(2.0 * scale * AMPLITUDE_M, abs=2e-4)
            for s in np.linspace(0.0, 1.0, 41):
                primitive = build_primitive(spec.model_copy(update={"center": list(a + s * (b - a))}))
                assert point_distance(primitive, target) >= scale * TARGET_CLEARANCE_M - 2e-3
    assert swept >= 8
