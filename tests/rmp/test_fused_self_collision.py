"""The self-collision leaf inside the compiled program (rmp.fused): the same root RMP as its own pullback.

Overlapping link hulls are measured in the program (EPA). States where a candidate pair goes to coal (a link
that is not a polytope, here a capsule put in place of a hull; touching hulls) yield to the leaf's own path.
coal warm-starts its GJK/EPA from its previous calls, so on those states even two calls of the leaf's own
pullback differ in the last bits: there the comparison is to round-off, elsewhere bit for bit.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import rmp
from rmp.fused import fusible
from robots.paths import share_dir
from tests.rmp.test_fused import _general
from tests.robots.conftest import load_quietly, ur5_urdf


@pytest.fixture(scope="module")
def ur5_by_path():
    """The UR5 loaded by its URDF path (not by its registered name)."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()])


RADIUS = 0.08
#: per arm, the link whose hull a capsule replaces (one in many pairs)
CAPSULE_LINK = {"panda": "panda_link5_0", "ur5": "wrist_1_link_0"}


def _flow(robot, task_map=None):
    flow = rmp.Flow(robot, resolver=rmp.Deterministic())
    flow.add(rmp.leaves.Target(robot.ee_frame, [0.4, 0.1, 0.4]))
    flow.add(rmp.leaves.SelfCollisionAvoidance(metric_modulation_radius=RADIUS, task_map=task_map))
    flow.add(rmp.leaves.JointLimits())
    flow.add(rmp.leaves.Damping())
    return flow


def _with_capsule(robot):
    """The culled map on the robot's hulls with one link's hull replaced by a capsule (coal measures it)."""
    model = pin.GeometryModel()
    for g in robot.collision_model.geometryObjects:
        shape = coal.Capsule(0.03, 0.1) if g.name == CAPSULE_LINK[robot.name] else g.geometry
        model.addGeometryObject(pin.GeometryObject(g.name, g.parentJoint, g.placement, shape))
    return rmp.maps.CulledPairDistance(model, robot.self_collision_pairs, cutoff=RADIUS)


def _near_states(robot, flow, count, seed):
    """Seeded states within the limits where some link pair is within the leaf's radius.

    Returns ``(Q, V, yields)``: ``yields[b]`` says whether the program left state ``b`` to the leaf's own
    path (a pair for coal).
    """
    rng = np.random.default_rng(seed)
    leaf = flow.leaves[1]
    low, high = np.maximum(robot.q_min, -np.pi), np.minimum(robot.q_max, np.pi)
    Q, V, yields = [], [], []
    while len(Q) < count:
        q, v = rng.uniform(low, high), rng.uniform(-0.5, 0.5, robot.nv)
        flow.pullback(q, v)
        yielded = leaf.map._fused is None  # a compiled step leaves its result for the map to read
        if leaf.last.task.count:
            Q.append(q)
            V.append(v)
            yields.append(yielded)
    return np.array(Q), np.array(V), np.array(yields)


def _assert_program_equals_own(flow, Q, V, yields):
    leaf = flow.leaves[1]
    for q, v, yielded in zip(Q, V, yields, strict=True):
        fused = flow.pullback(q, v)
        distance, bound, x = leaf.map.min_distance, leaf.map.min_bound, leaf.last.task.x.copy()
        own = _general(flow, q, v)
        if (
            yielded
        ):  # coal's distances agree to its tolerance (1e-9 m): the terms to about 1e-10 of their size
            np.testing.assert_allclose(fused.M, own.M, rtol=0.0, atol=1e-8 * np.abs(own.M).max())
            np.testing.assert_allclose(fused.f, own.f, rtol=0.0, atol=1e-8 * np.abs(own.f).max())
            continue
        np.testing.assert_array_equal(fused.f, own.f)
        np.testing.assert_array_equal(fused.M, own.M)
        assert (distance, bound) == (leaf.map.min_distance, leaf.map.min_bound)
        np.testing.assert_array_equal(x, leaf.last.task.x)


@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_the_program_equals_the_leafs_own_pullback_overlaps_included(request, arm):
    robot = request.getfixturevalue(arm)
    flow = _flow(robot)
    assert fusible(flow.leaves[1]) and flow.plan().complete
    Q, V, yields = _near_states(robot, flow, 30, 1)
    assert not yields.any()  # every pair is a hull or a box: GJK or EPA in the program
    overlaps = 0
    for q, v in zip(Q, V, strict=True):
        flow.pullback(q, v)
        overlaps += flow.leaves[1].map.min_distance < 0.0
    assert overlaps >= 3
    _assert_program_equals_own(flow, Q, V, yields)


@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_a_pair_for_coal_yields_to_the_leafs_own_path(request, arm):
    robot = request.getfixturevalue(arm)
    flow = _flow(robot, _with_capsule(robot))
    assert fusible(flow.leaves[1]) and flow.plan().complete
    Q, V, yields = _near_states(robot, flow, 30, 1)
    assert 2 <= yields.sum() <= len(yields) - 2  # both paths are exercised
    _assert_program_equals_own(flow, Q, V, yields)


def test_far_from_contact_the_map_reports_the_bound_and_the_exact_distance(panda):
    flow = _flow(panda)
    leaf = flow.leaves[1]
    flow.step(panda.home, np.zeros(panda.nv))
    assert leaf.last.task.count == 0
    bound, distance = leaf.map.min_bound, leaf.last_min_distance
    reference = rmp.maps.GeometryPairDistance(panda.collision_model, panda.self_collision_pairs)
    kinematics = rmp.Kinematics(panda.model)
    kinematics.compute(panda.home, np.zeros(panda.nv))
    reference.bind(kinematics)
    reference.compute(kinematics)
    assert RADIUS < bound <= distance
    assert distance == pytest.approx(reference.min_distance, abs=1e-9)


def test_an_edited_gain_reaches_the_program(panda):
    flow = _flow(panda)
    Q, V, yields = _near_states(panda, flow, 6, 2)
    q, v = Q[~yields][0], V[~yields][0]
    before = flow.pullback(q, v).M.copy()
    flow.leaves[1].metric_scalar = 4000.0
    after = flow.pullback(q, v)
    own = _general(flow, q, v)
    assert not np.array_equal(before, after.M)
    np.testing.assert_array_equal(after.M, own.M)
    np.testing.assert_array_equal(after.f, own.f)


@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_batches_equal_single_steps_and_leave_the_flow_as_it_was(request, arm):
    robot = request.getfixturevalue(arm)
    flow = _flow(robot, _with_capsule(robot))
    Q, V, yields = _near_states(robot, flow, 24, 3)
    assert yields.any() and not yields.all()
    qdd = flow.step(robot.home, np.zeros(robot.nv))
    distance, x = flow.leaves[1].last_min_distance, flow.leaves[0].last.task.x.copy()
    batch = flow.step_batch(Q, V)
    assert flow.leaves[1].last_min_distance == distance
    np.testing.assert_array_equal(flow.leaves[0].last.task.x, x)
    np.testing.assert_array_equal(flow.last_qdd, qdd)
    single = np.array([flow.step(q, v) for q, v in zip(Q, V, strict=True)])
    np.testing.assert_allclose(batch[~yields], single[~yields], rtol=0.0, atol=1e-12)
    scale = np.abs(single[yields]).max()
    np.testing.assert_allclose(
        batch[yields], single[yields], rtol=0.0, atol=1e-7 * scale
    )  # coal's warm start
