"""Leaf policies: metrics symmetric PSD and outputs finite over random states and parameters; typed errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmp
from rmp.errors import FrameNotFound, InvalidGain, NonFiniteError, ShapeError
from rmp.leaves import LEAVES

OBSTACLES = [
    rmp.Sphere([0.45, 0.0, 0.45], 0.08),
    rmp.Box([0.5, -0.3, 0.2], [0.1, 0.1, 0.2]),
    rmp.Capsule([0.3, 0.4, 0.0], [0.3, 0.4, 0.8], 0.05),
    rmp.Plane([0, 0, 1], 0.0),
]


def make_leaves(robot, scale: float):
    """Every built-in leaf, with every parameter scaled by ``scale``."""

    def p(cls):
        return {k: v * scale for k, v in cls.defaults.items() if k != "min_metric_alpha"}

    return [
        rmp.leaves.Target(robot.ee_frame, [0.4, 0.1, 0.5], **p(rmp.leaves.Target)),
        rmp.leaves.OrientationTarget(robot.ee_frame, rotation=np.eye(3), **p(rmp.leaves.OrientationTarget)),
        rmp.leaves.CSpaceTarget(**p(rmp.leaves.CSpaceTarget)),
        rmp.leaves.JointLimits(**p(rmp.leaves.JointLimits)),
        rmp.leaves.JointVelocityCap(**{**p(rmp.leaves.JointVelocityCap), "max_velocity_ratio": 0.9}),
        rmp.leaves.Damping(**p(rmp.leaves.Damping)),
        rmp.leaves.CollisionAvoidance(OBSTACLES, **p(rmp.leaves.CollisionAvoidance)),
        rmp.leaves.SelfCollisionAvoidance(**p(rmp.leaves.SelfCollisionAvoidance)),
    ]


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    scale=st.floats(0.1, 10.0),
    speed=st.floats(0.0, 3.0),
)
def test_metrics_are_symmetric_psd_and_resolve_is_finite_or_typed(panda, seed, scale, speed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(panda.q_min - 0.05, panda.q_max + 0.05)  # also slightly outside the limits
    v = rng.uniform(-speed, speed, panda.nv)
    flow = rmp.Flow(panda, leaves=make_leaves(panda, scale))
    try:
        qdd = flow.step(q, v)
    except rmp.errors.SingularError:
        return
    assert np.isfinite(qdd).all()
    for leaf in flow.leaves:
        M = leaf.last.M
        np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), atol=1e-9 * (1 + np.abs(M).max(initial=0)))
        if M.size:
            eig = np.linalg.eigvalsh(M)
            assert eig.min() >= -1e-9 * max(1.0, eig.max()), leaf.name


def test_leaf_registry_uses_production_names():
    assert set(LEAVES) == {
        "target_rmp",
        "axis_target_rmp",
        "cspace_target_rmp",
        "joint_limit_rmp",
        "joint_velocity_cap_rmp",
        "damping_rmp",
        "collision_rmp",
        "self_collision_rmp",
        "detour_rmp",
        "body_detour_rmp",
        "posture_rmp",
    }


def test_unknown_parameter_lists_valid_ones():
    with pytest.raises(InvalidGain, match="valid parameters: .*accel_d_gain"):
        rmp.leaves.Damping(gain=3.0)
    with pytest.raises(InvalidGain, match="finite"):
        rmp.leaves.Damping(accel_d_gain=float("nan"))
    with pytest.raises(InvalidGain, match="weight"):
        rmp.leaves.Damping(weight=-1.0)


def test_unknown_frame_lists_valid_frames(panda):
    flow = rmp.Flow(panda)
    with pytest.raises(FrameNotFound, match="valid frames: .*panda_hand_tcp"):
        flow.add(rmp.leaves.Target("gripper", [0.3, 0.0, 0.5]))


def test_wrong_shapes_and_nonfinite_state(panda):
    flow = rmp.Flow(panda, leaves=[rmp.leaves.Damping()])
    with pytest.raises(ShapeError, match=r"expected shape \(7,\)"):
        flow.step(np.zeros(6), np.zeros(7))
    with pytest.raises(NonFiniteError):
        flow.step(np.full(7, np.nan), np.zeros(7))
    with pytest.raises(ShapeError):
        rmp.leaves.Target(panda.ee_frame, [0.1, 0.2])


def test_custom_leaf_with_bad_output_raises(panda):
    class Broken(rmp.leaves.Leaf):
        name = "broken"

        def __init__(self):
            super().__init__(rmp.maps.FramePosition(panda.ee_frame))

        def policy(self, x, xd):
            return np.full(3, np.nan), np.eye(3)

    flow = rmp.Flow(panda, leaves=[Broken(), rmp.leaves.Damping()])
    with pytest.raises(NonFiniteError, match="broken"):
        flow.step(panda.home, np.zeros(7))


def test_evaluate_prints_a_table_and_names_the_dominant_leaf(panda):
    flow = rmp.Flow(panda, leaves=make_leaves(panda, 1.0))
    report = flow.evaluate(panda.home, np.zeros(7))
    text = str(report)
    for leaf in flow.leaves:
        assert leaf.name in text
    assert report.dominant in LEAVES
    np.testing.assert_allclose(sum(r.f for r in report.leaves), report.f)
    np.testing.assert_allclose(report.qdd, flow.step(panda.home, np.zeros(7)))


def test_collision_leaf_update_moves_obstacles(panda):
    leaf = rmp.leaves.CollisionAvoidance([rmp.Sphere([5, 5, 5], 0.1)])
    flow = rmp.Flow(panda, leaves=[leaf, rmp.leaves.Damping()])
    flow.step(panda.home, np.zeros(7))
    far = leaf.last_min_distance
    leaf.update([rmp.Sphere([0.3, 0.0, 0.6], 0.05), rmp.Sphere([5, 5, 5], 0.1)])
    flow.step(panda.home, np.zeros(7))
    assert leaf.last_min_distance < far
    assert leaf.closest_obstacle == 0
