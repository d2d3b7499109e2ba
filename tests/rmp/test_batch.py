"""Flow.step_batch: B states in one call, equal to B single steps, and clear errors for what cannot batch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmp
import rmp.batch
from rmp.errors import BatchError, InvalidGain, NonFiniteError, ShapeError
from robots.paths import share_dir
from tests.robots.conftest import load_quietly, ur5_urdf


@pytest.fixture(scope="module")
def ur5_by_path():
    """The UR5 loaded by its URDF path (not by its registered name)."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()])


def _flow(robot, resolver, obstacles):
    flow = rmp.Flow(robot, resolver=resolver)
    reach = 0.4 if robot.nv > 6 else 0.3
    flow.add(rmp.leaves.Target(robot.ee_frame, [reach, 0.1, 0.4]))
    flow.add(rmp.leaves.OrientationTarget(robot.ee_frame, axis=[0.0, 0.0, -1.0]))
    flow.add(rmp.leaves.CSpaceTarget())
    flow.add(rmp.leaves.JointLimits())
    flow.add(rmp.leaves.JointVelocityCap())
    flow.add(rmp.leaves.Damping())
    flow.add(rmp.leaves.CollisionAvoidance(obstacles))
    return flow


def _obstacles(seed, count=6):
    rng = np.random.default_rng(seed)
    spheres = [
        rmp.Sphere(rng.uniform([0.1, -0.4, 0.1], [0.6, 0.4, 0.8]), rng.uniform(0.03, 0.1))
        for _ in range(count)
    ]
    return [*spheres, rmp.Box([0.4, -0.2, 0.3], [0.05, 0.1, 0.2]), rmp.Plane([0.0, 0.0, 1.0], -0.05)]


def _states(robot, count, seed, spread=1.0):
    rng = np.random.default_rng(seed)
    q = robot.home + rng.uniform(-spread, spread, (count, robot.nv))
    return np.clip(q, robot.q_min, robot.q_max), rng.uniform(-1.0, 1.0, (count, robot.nv))


def _arm_flow(request, arm: str, resolver: str, seed: int):
    """``(robot, flow)``: the fixture ``arm`` and its flow with the named resolver and seeded obstacles."""
    robot = request.getfixturevalue(arm)
    made = rmp.Deterministic() if resolver == "deterministic" else rmp.Constrained(dt=0.002)
    return robot, _flow(robot, made, _obstacles(seed))


def _assert_batch_equals_steps(flow, Q, V):
    batch = flow.step_batch(Q, V)
    single = np.array([flow.step(q, v) for q, v in zip(Q, V, strict=True)])
    assert batch.shape == single.shape
    np.testing.assert_allclose(batch, single, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("resolver", ["deterministic", "constrained"])
@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_batch_equals_single_steps_on_two_arms(request, arm, resolver):
    robot, flow = _arm_flow(request, arm, resolver, 0)
    Q, V = _states(robot, 40, 1)
    _assert_batch_equals_steps(flow, Q, V)


def test_constrained_batch_hits_the_box_and_still_matches(panda):
    flow = _flow(panda, rmp.Constrained(dt=0.002), _obstacles(1))
    Q, V = _states(panda, 30, 2, spread=2.0)
    V *= 2.0
    batch = flow.step_batch(Q, V)
    free = rmp.Flow(panda, resolver=rmp.Deterministic(max_accel=np.inf), leaves=[])
    for leaf in flow.leaves:
        free.add(leaf)
    clipped = sum(not np.allclose(a, b) for a, b in zip(batch, free.step_batch(Q, V), strict=True))
    assert clipped > 0  # some states needed the QP
    _assert_batch_equals_steps(flow, Q, V)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    count=st.integers(1, 9),
    spread=st.floats(0.05, 2.5),
    obstacles=st.integers(0, 8),
)
def test_batch_equals_single_steps_property(panda, seed, count, spread, obstacles):
    flow = _flow(panda, rmp.Deterministic(), _obstacles(seed, obstacles)[: obstacles + 1])
    Q, V = _states(panda, count, seed, spread)
    _assert_batch_equals_steps(flow, Q, V)


@pytest.mark.parametrize("resolver", ["deterministic", "constrained"])
@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_threads_split_the_states_and_give_the_same_bits(request, monkeypatch, arm, resolver):
    monkeypatch.setattr(rmp.batch, "BLOCK_ROWS", 8)  # blocks of 8 and None splitting from 2 x 16 states:
    monkeypatch.setattr(rmp.batch, "ROWS_PER_THREAD", 16)  # every thread count below takes blocks of its own
    robot, flow = _arm_flow(request, arm, resolver, 6)
    Q, V = _states(robot, 67, 7, spread=1.5)
    one = flow.step_batch(Q, V, threads=1)
    for threads in (2, 3, 5, None):
        np.testing.assert_array_equal(flow.step_batch(Q, V, threads=threads), one)
    np.testing.assert_array_equal(flow.step_batch(Q[:3], V[:3], threads=8), one[:3])  # more threads than rows
    _assert_batch_equals_steps(flow, Q, V)


def test_a_failed_state_is_named_by_its_row_whichever_thread_had_it(panda, monkeypatch):
    monkeypatch.setattr(rmp.batch, "BLOCK_ROWS", 8)
    flow = _flow(panda, rmp.Deterministic(), _obstacles(4))
    Q, V = _states(panda, 40, 8)
    V[30] = 1e200  # finite, but its forces overflow: the second thread's rows hold it
    with pytest.raises(NonFiniteError, match="state 30"):
        flow.step_batch(Q, V, threads=2)
    with pytest.raises(NonFiniteError, match="state 30"):
        flow.step_batch(Q, V, threads=1)


def test_one_thread_per_core_only_for_batches_that_pay_for_the_hand_off(monkeypatch):
    monkeypatch.setattr(rmp.batch, "available_cores", lambda: 4)
    rows = rmp.batch.ROWS_PER_THREAD
    assert [rmp.batch._threads(None, B) for B in (1, 64, 2 * rows - 1)] == [1, 1, 1]
    assert [rmp.batch._threads(None, B) for B in (2 * rows, 3 * rows, 100 * rows)] == [2, 3, 4]
    assert rmp.batch._threads(3, 2) == 2  # never more threads than states


@pytest.mark.parametrize("threads", [0, -1, 1.5, True, "2"])
def test_bad_thread_counts_are_refused(panda, threads):
    flow = _flow(panda, rmp.Deterministic(), _obstacles(2))
    with pytest.raises(InvalidGain, match="positive integer or None"):
        flow.step_batch(*_states(panda, 4, 9), threads=threads)


def test_batch_leaves_the_flow_state_as_it_was(panda):
    flow = _flow(panda, rmp.Deterministic(), _obstacles(3))
    q, v = panda.home, np.zeros(panda.nv)
    qdd = flow.step(q, v)
    distance, x = flow.leaves[-1].last_min_distance, flow.leaves[0].last.task.x.copy()
    flow.step_batch(*_states(panda, 8, 4))
    assert flow.leaves[-1].last_min_distance == distance
    np.testing.assert_array_equal(flow.leaves[0].last.task.x, x)
    np.testing.assert_array_equal(flow.last_qdd, qdd)


def test_empty_batch_and_bad_shapes(panda):
    flow = _flow(panda, rmp.Deterministic(), [])
    assert flow.step_batch(np.zeros((0, 7)), np.zeros((0, 7))).shape == (0, 7)
    with pytest.raises(ShapeError, match=r"Q: expected shape \(B, 7\)"):
        flow.step_batch(np.zeros(7), np.zeros(7))
    with pytest.raises(ShapeError, match="V"):
        flow.step_batch(np.zeros((3, 7)), np.zeros((2, 7)))
    Q, V = _states(panda, 4, 5)
    V[2, 1] = np.nan
    with pytest.raises(NonFiniteError, match=r"row\(s\) \[2\]"):
        flow.step_batch(Q, V)


def test_leaves_that_cannot_batch_are_named_with_the_ones_that_can(panda):
    class Lift(rmp.leaves.Leaf):
        name = "lift"

        def policy(self, x, xd):
            return -xd, np.eye(3)

    flow = _flow(panda, rmp.Deterministic(), [])
    flow.add(Lift(rmp.maps.FramePosition("panda_link5")))
    flow.add(rmp.leaves.Noisy(rmp.leaves.Target(panda.ee_frame, [0.4, 0.0, 0.4]), 0.5))
    with pytest.raises(BatchError) as error:
        flow.step_batch(*_states(panda, 2, 6))
    message = str(error.value)
    assert "'lift' (Lift on FramePosition)" in message and "Noisy" in message
    for name in ("Target", "JointLimits", "Damping", "CollisionAvoidance", "OrientationTarget"):
        assert name in message.split("leaves that batch:")[1]


def test_resolvers_that_cannot_batch_are_named(panda):
    flow = _flow(panda, rmp.Wasserstein(n_samples=4, seed=0), [])
    with pytest.raises(
        BatchError, match="Wasserstein cannot batch; resolvers that batch: Deterministic, Constrained"
    ):
        flow.step_batch(*_states(panda, 2, 7))
