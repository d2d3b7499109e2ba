"""The compiled program of built-in leaves (rmp.fused) against each leaf's own pullback; the kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import rmp
from rmp.algebra import Pullback
from rmp.fused import fusible
from rmp.kernels import fused as kernel


def _flow(robot, obstacles=5, **gains):
    flow = rmp.Flow(robot, resolver=rmp.Deterministic())
    flow.add(rmp.leaves.Target(robot.ee_frame, [0.4, 0.1, 0.4], weight=1.5, accel_p_gain=70.0))
    flow.add(rmp.leaves.OrientationTarget(robot.ee_frame, axis=[0.0, 0.0, -1.0], metric_scalar=40.0))
    flow.add(rmp.leaves.OrientationTarget(robot.ee_frame, rotation=np.eye(3), weight=0.5))
    flow.add(rmp.leaves.CSpaceTarget(position_gain=20.0))
    flow.add(rmp.leaves.JointLimits(metric_scalar=900.0))
    flow.add(rmp.leaves.JointVelocityCap(max_velocity_ratio=0.3))
    flow.add(rmp.leaves.Damping(accel_d_gain=15.0))
    rng = np.random.default_rng(3)
    spheres = [rmp.Sphere(rng.uniform([0.1, -0.4, 0.1], [0.6, 0.4, 0.8]), 0.05) for _ in range(obstacles)]
    others = [rmp.Box([0.4, 0.0, 0.3], [0.05, 0.1, 0.2]), rmp.Capsule([0.3, 0.3, 0.2], [0.3, 0.3, 0.6], 0.04)]
    flow.add(rmp.leaves.CollisionAvoidance(spheres + others, **gains))
    return flow


def _general(flow, q, v):
    """The root RMP of the leaves' own pullbacks, one leaf after the other (the reference path)."""
    flow.kinematics.compute(q, v)
    total = Pullback(np.zeros(flow.kinematics.nv), np.zeros((flow.kinematics.nv,) * 2))
    for leaf in flow.leaves:
        leaf.pullback(flow.kinematics, total)
    return total


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(np.maximum(robot.q_min, -3.0), np.minimum(robot.q_max, 3.0), (count, robot.nv))
    return q, rng.uniform(-1.5, 1.5, (count, robot.nv))


def test_every_builtin_leaf_of_the_flow_fuses(panda):
    flow = _flow(panda)
    assert all(fusible(leaf) for leaf in flow.leaves)
    assert flow.plan().complete


def test_fused_pullback_equals_the_leaves_own_bit_for_bit(any_robot):
    flow = _flow(any_robot, damping_gain=40.0)
    for q, v in zip(*_states(any_robot, 25, 0), strict=True):
        fused = flow.pullback(q, v)
        own = _general(flow, q, v)
        np.testing.assert_array_equal(fused.f, own.f)
        np.testing.assert_array_equal(fused.M, own.M)


def test_a_user_leaf_between_builtins_keeps_the_order_and_the_result(panda):
    class Lift(rmp.leaves.Leaf):
        name = "lift"

        def __init__(self, frame):
            super().__init__(rmp.maps.FramePosition(frame))

        def policy(self, x, xd):
            return np.array([0.0, 0.0, 1.0]) - xd, np.eye(3) * 3.0

    flow = rmp.Flow(panda)
    flow.add(rmp.leaves.Target(panda.ee_frame, [0.5, 0.0, 0.4]))
    flow.add(Lift("panda_link5"))
    flow.add(rmp.leaves.JointLimits())
    flow.add(rmp.leaves.Damping())
    assert [run[0] for run in flow.plan().runs] == ["fused", "leaf", "fused"]
    for q, v in zip(*_states(panda, 10, 1), strict=True):
        fused, own = flow.pullback(q, v), _general(flow, q, v)
        np.testing.assert_array_equal(fused.f, own.f)
        np.testing.assert_array_equal(fused.M, own.M)


def test_edits_after_add_reach_the_compiled_program(panda):
    flow = _flow(panda)
    q, v = _states(panda, 1, 2)
    flow.step(q[0], v[0])
    target, collision = flow.leaves[0], flow.leaves[-1]
    target.set_target([0.3, -0.2, 0.6])
    target.accel_d_gain = 10.0
    flow.leaves[3].posture = panda.home + 0.2
    collision.update([rmp.Sphere([0.35, 0.0, 0.5], 0.1, velocity=[0.1, 0.0, 0.0])])  # fewer obstacles
    fused, own = flow.pullback(q[0], v[0]), _general(flow, q[0], v[0])
    np.testing.assert_array_equal(fused.f, own.f)
    np.testing.assert_array_equal(fused.M, own.M)
    collision.update([rmp.Sphere([0.35, 0.0, 0.5], 0.1, velocity=[0.0, 0.2, 0.0])])  # same count, moved
    fused, own = flow.pullback(q[0], v[0]), _general(flow, q[0], v[0])
    np.testing.assert_array_equal(fused.f, own.f)


def test_a_mesh_obstacle_changes_the_collision_entry_and_stays_in_the_program(panda):
    flow = _flow(panda)
    collision = flow.leaves[-1]
    assert fusible(collision) and kernel.COLLISION in flow.plan().program[:, 0]
    vertices = np.array([[0.4, -0.1, 0.2], [0.4, 0.1, 0.2], [0.4, 0.0, 0.5], [0.5, 0.0, 0.3]])
    faces = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    collision.update([*collision.obstacles[:3], rmp.Mesh(vertices, faces)])
    q, v = _states(panda, 1, 4)
    fused = flow.pullback(q[0], v[0])
    assert flow.plan().complete and list(flow.plan().program[:, 0]).count(kernel.FIELD_COLLISION) == 1
    assert kernel.COLLISION not in flow.plan().program[:, 0]
    np.testing.assert_array_equal(fused.f, _general(flow, q[0], v[0]).f)


def test_clearance_results_and_lazy_terms_match_the_own_path(panda):
    flow = _flow(panda)
    reference = _flow(panda)
    for q, v in zip(*_states(panda, 5, 5), strict=True):
        flow.step(q, v)
        collision = flow.leaves[-1]
        distance, pairs, closest = (
            collision.last_min_distance,
            collision.map.pairs,
            collision.closest_obstacle,
        )
        _general(reference, q, v)
        own = reference.leaves[-1]
        assert distance == own.last_min_distance and closest == own.closest_obstacle
        np.testing.assert_array_equal(pairs, own.map.pairs)
        for leaf, other in zip(flow.leaves, reference.leaves, strict=True):
            np.testing.assert_array_equal(leaf.last.task.x, other.last.task.x)
            np.testing.assert_array_equal(leaf.last.M, other.last.M)


def test_one_call_step_equals_the_pullback_and_the_resolve(any_robot, monkeypatch):
    """A complete plan with the deterministic resolver steps in one compiled call, to the same bits as the
    general path (the pullback, then the resolver); its errors are the resolver's."""
    flow = _flow(any_robot, damping_gain=40.0)
    flow.add(rmp.leaves.SelfCollisionAvoidance())
    calls = []
    step = rmp.fused.Plan.step
    monkeypatch.setattr(rmp.fused.Plan, "step", lambda *a: calls.append(1) or step(*a))
    for q, v in zip(*_states(any_robot, 20, 6), strict=True):
        fast = flow.step(q, v)
        distance, x = flow.leaves[-2].last_min_distance, flow.leaves[0].last.task.x.copy()
        general = flow.resolver.resolve(flow.pullback(q, v))
        np.testing.assert_array_equal(fast, general)
        assert distance == flow.leaves[-2].last_min_distance
        np.testing.assert_array_equal(x, flow.leaves[0].last.task.x)
    assert len(calls) == 20
    far = rmp.Flow(any_robot, leaves=[rmp.leaves.Target(any_robot.ee_frame, [1e308, 0.0, 0.0])])
    with pytest.raises(rmp.errors.NonFiniteError, match="the pulled-back metric or force is not finite"):
        far.step(any_robot.home, np.zeros(any_robot.nv))
    with pytest.raises(rmp.errors.NonFiniteError, match="state must be finite"):
        far.step(np.full(any_robot.nq, np.nan), np.zeros(any_robot.nv))
    assert len(calls) == 22 and far.last_qdd is None  # both errors come from the one-call step


def test_compiled_kinematics_equal_pinocchio(any_robot):
    kinematics = rmp.Kinematics(any_robot.model)
    assert kinematics._chain is not None
    data = any_robot.model.createData()
    for q, v in zip(*_states(any_robot, 10, 6), strict=True):
        kinematics.compute(q, v)
        pin.computeJointJacobiansTimeVariation(any_robot.model, data, q, v)
        np.testing.assert_allclose(kinematics.J, data.J, rtol=0.0, atol=1e-13)
        np.testing.assert_allclose(kinematics.dJ, data.dJ, rtol=0.0, atol=1e-12)
        placements = np.array([m.homogeneous for m in data.oMi])
        np.testing.assert_allclose(kinematics.joint_placements(), placements, rtol=0.0, atol=1e-13)
        # Pinocchio's own data is computed on demand, at the same state
        np.testing.assert_allclose(kinematics.data.J, data.J, atol=0.0)


@pytest.mark.parametrize("make", [lambda: rmp.Wasserstein(n_samples=8, seed=0), lambda: rmp.Sampled(seed=0)])
def test_stochastic_resolvers_run_the_program_and_read_only_the_other_leaves(panda, make, monkeypatch):
    from rmp.leaves.base import Leaf
    from rmp.resolvers.base import Problem

    flow = _flow(panda)
    flow.add(rmp.leaves.Noisy(rmp.leaves.Target("panda_link6", [0.4, 0.1, 0.5]), 0.5))
    flow.resolver = make()
    flow.resolver.bind(panda)
    reference = make()
    evaluated = []
    original = Leaf.evaluate
    monkeypatch.setattr(Leaf, "evaluate", lambda leaf, *a: evaluated.append(leaf) or original(leaf, *a))
    for q, v in zip(*_states(panda, 4, 8), strict=True):
        evaluated.clear()
        qdd = flow.step(q, v)
        assert flow._plan is not None and evaluated == [flow.leaves[-1]]  # the noisy leaf alone
        # the reference: every leaf's own pullback, and the resolver looking at every leaf's terms
        f, M = _general(flow, q, v)
        expected = reference.resolve(Problem(f, M, q, v, flow.leaves))
        np.testing.assert_array_equal(qdd, expected)
