"""The compiled joint placements and point terms against Pinocchio's own."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from rmp.kinematics import Kinematics
from tests.conftest import random_state

LWA = pin.LOCAL_WORLD_ALIGNED


@pytest.mark.parametrize("seed", range(5))
def test_joint_placements_match_pinocchio(any_robot, seed):
    q, v = random_state(any_robot, np.random.default_rng(seed))
    kin = Kinematics(any_robot.model)
    assert kin._chain is not None  # the compiled forward pass applies to every registered arm
    kin.compute(q, v)
    expected = np.array([placement.homogeneous for placement in kin.data.oMi])
    np.testing.assert_allclose(kin.joint_placements(), expected, atol=1e-12)


def test_other_joint_types_read_pinocchio_placements():
    model = pin.buildSampleModelHumanoidRandom()  # free flyer and spherical joints
    kin = Kinematics(model)
    assert kin._chain is None
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    kin.compute(q, np.zeros(model.nv))
    pin.forwardKinematics(model, kin.data, q)
    expected = np.array([placement.homogeneous for placement in kin.data.oMi])
    np.testing.assert_allclose(kin.joint_placements(), expected, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_point_terms_match_pinocchio_frame_quantities(any_robot, seed):
    """Position, Jacobian and classical acceleration at zero ``qdd`` of every link frame's origin."""
    q, v = random_state(any_robot, np.random.default_rng(seed))
    model = any_robot.model
    kin = Kinematics(model)
    frames = np.array([i for i, f in enumerate(model.frames) if f.parentJoint > 0])
    joints, offsets = kin.attach(frames, np.zeros((len(frames), 3)))
    kin.compute(q, v)
    p, p_dot, J, jdv = kin.points(joints, offsets)
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for i, frame in enumerate(frames.tolist()):
        np.testing.assert_allclose(p[i], data.oMf[frame].translation, atol=1e-12)
        J_ref = pin.getFrameJacobian(model, data, frame, LWA)[:3]
        np.testing.assert_allclose(J[i], J_ref, atol=1e-12)
        np.testing.assert_allclose(p_dot[i], J_ref @ v, atol=1e-12)
        acc = pin.getFrameClassicalAcceleration(model, data, frame, LWA).linear
        np.testing.assert_allclose(jdv[i], acc, atol=1e-10)
