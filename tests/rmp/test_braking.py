"""Braking rows of the constrained resolver: the viability formula, the QP meeting its rows, closed loops."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rmp
from rmp.errors import InvalidGain
from rmp.resolvers.braking import _rows, braking_leaves, violated
from robots.paths import share_dir
from scenarios.runner import run_scenario
from scenarios.suite import generate
from tests.robots.conftest import load_quietly, ur5_urdf


@pytest.fixture(scope="module")
def ur5_by_path():
    """The UR5 loaded by its URDF path (not by its registered name)."""
    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()])


@given(
    x=st.floats(0.0, 0.5),
    xd=st.floats(-3.0, -1e-3),
    brake=st.floats(0.5, 8.0),
    dt=st.sampled_from([0.001, 0.002, 0.007]),
)
@settings(max_examples=200, deadline=None)
def test_a_row_met_with_equality_leaves_exactly_the_braking_distance(x, xd, brake, dt):
    """Oracle: at ``J qdd = b`` the next clearance equals the stopping distance of the next velocity."""
    J, jdv, a_max = np.array([[1.0, 0.0]]), np.array([0.3]), np.array([100.0, 100.0])
    G, b = _rows(np.array([x]), np.array([xd]), J, jdv, a_max, dt, brake)
    alpha = min(brake, 0.5 * 100.0)
    xd_next = xd + (b[0] + jdv[0]) * dt
    x_next = x + xd_next * dt
    if xd_next < 0.0:
        assert xd_next**2 / (2.0 * alpha) == pytest.approx(x_next, abs=1e-12)
    np.testing.assert_array_equal(G, J)


def test_only_approaching_pairs_give_rows_and_the_budget_is_capped_by_the_joints():
    J = np.array([[0.5, -0.2], [1.0, 1.0], [0.1, 0.0]])
    x, xd, jdv = np.array([0.1, 0.1, 0.0]), np.array([-1.0, 0.5, -2.0]), np.zeros(3)
    G, b = _rows(x, xd, J, jdv, np.array([4.0, 4.0]), 0.001, 10.0)
    np.testing.assert_array_equal(G, J[[0, 2]])
    alpha = 0.5 * (0.5 * 4.0 + 0.2 * 4.0)  # the joints give 2.8 m/s^2: half of it is planned
    v_safe = alpha * (math.sqrt(1e-6 + 2 * 0.1 / alpha) - 0.001)
    assert b[0] == pytest.approx((-v_safe + 1.0) / 0.001)
    assert b[1] == pytest.approx(2.0 / 0.001)  # in contact: stop now


@given(seed=st.integers(0, 10_000), rows=st.integers(1, 5))
@settings(max_examples=60, deadline=None)
def test_the_qp_meets_feasible_rows_and_is_the_box_answer_where_they_do_not_bind(seed, rows):
    rng = np.random.default_rng(seed)
    n = 6
    L = rng.normal(size=(n, n))
    M = L @ L.T + 0.1 * np.eye(n)
    f = rng.normal(scale=50.0, size=n)
    lb, ub = -rng.uniform(1.0, 10.0, n), rng.uniform(1.0, 10.0, n)
    inner = rng.uniform(0.5 * lb, 0.5 * ub)  # a point of the box that meets every row
    G = rng.normal(size=(rows, n))
    b = G @ inner - rng.uniform(0.0, 1.0, rows)
    resolver = rmp.Constrained(dt=0.001, brake_mps2=2.0, ridge=0.0)
    qdd = resolver.solve_rows(M, f, lb, ub, G, b)
    assert np.all(qdd >= lb - 1e-9) and np.all(qdd <= ub + 1e-9)
    assert not violated(G, b, qdd, 1e-6)
    box = resolver.solve_box(M, f, lb, ub)
    if not violated(G, b, box, 0.0):  # rows that the box answer meets change nothing
        np.testing.assert_allclose(qdd, box, atol=1e-6)


def test_a_bad_budget_names_the_parameter():
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(InvalidGain, match="brake_mps2"):
            rmp.Constrained(brake_mps2=bad)


def _approach_flow(robot, brake):
    """A flow whose tool comes at 1.5 m/s (or the joints' cap) at an obstacle 8 cm ahead."""
    flow = rmp.Flow(robot, resolver=rmp.Constrained(dt=0.001, brake_mps2=brake))
    q = robot.home.copy()
    data = robot.model.createData()
    frame = robot.model.getFrameId(robot.ee_frame)
    pin.framesForwardKinematics(robot.model, data, q)
    J = pin.computeFrameJacobian(robot.model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    direction = np.array([1.0, 0.0, 0.0])
    v = np.linalg.pinv(J) @ (1.5 * direction)
    v *= min(1.0, 0.9 * float(np.min(robot.v_max / np.maximum(np.abs(v), 1e-9))))
    ahead = data.oMf[frame].translation + 0.13 * direction
    flow.add(rmp.leaves.Damping())
    flow.add(rmp.leaves.CollisionAvoidance([rmp.Sphere(ahead, 0.05)]))
    return flow, q, v


def _fastest_kept(flow, q, fast, rows_of) -> float:
    """Bisect the largest share of ``fast`` at which ``flow`` meets the braking rows ``rows_of(v)``."""
    low, high = 0.0, 1.0
    for _ in range(30):
        mid = 0.5 * (low + high)
        G, b = rows_of(mid * fast)
        if violated(G, b, flow.step(q, mid * fast), 1e-6 * (1.0 + np.abs(b).max())):
            high = mid
        else:
            low = mid
    return low


@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_the_rows_keep_faster_approaches_brakeable_than_the_box_alone(request, arm):
    robot = request.getfixturevalue(arm)
    flow, q, fast = _approach_flow(robot, brake=2.0)
    box_only = _approach_flow(robot, brake=None)[0]

    def rows_of(v):
        flow.step(q, v)  # the clearance terms of this state
        return flow.resolver.braking_rows(flow.leaves, v)

    assert rows_of(fast)[0].shape[0] > 0  # the spheres near the tool approach
    kept_by_rows = _fastest_kept(flow, q, fast, rows_of)
    kept_by_box = _fastest_kept(box_only, q, fast, rows_of)
    assert 0.0 < kept_by_box < kept_by_rows < 1.0
    assert braking_leaves(flow.leaves) == [flow.leaves[1]]


def test_an_obstacle_coming_at_a_resting_arm_gives_no_rows(panda):
    """The rows brake the arm's own approach; an oncoming obstacle is the collision leaf's to answer."""
    flow, q, _ = _approach_flow(panda, brake=2.0)
    leaf = flow.leaves[1]
    ball = leaf.obstacles[0]
    leaf.update([rmp.Sphere(ball.center, ball.radius, velocity=[-1.0, 0.0, 0.0])])  # at the tool, 1 m/s
    rest = np.zeros(panda.nv)
    flow.step(q, rest)
    assert np.any(leaf.last.task.xd < 0.0)  # the clearances shrink
    G, _ = flow.resolver.braking_rows(flow.leaves, rest)
    assert G.shape[0] == 0
    moving = rest.copy()
    moving[0] = 0.5
    assert flow.resolver.braking_rows(flow.leaves, moving)[0].shape[0] > 0  # the arm's own motion counts


@pytest.mark.parametrize("arm", ["panda", "ur5_by_path"])
def test_batch_with_braking_equals_single_steps(request, arm):
    robot = request.getfixturevalue(arm)
    flow, q, v = _approach_flow(robot, brake=2.0)
    rng = np.random.default_rng(3)
    Q = np.clip(q + rng.normal(scale=0.05, size=(12, robot.nv)), robot.q_min, robot.q_max)
    V = v + rng.normal(scale=0.1, size=(12, robot.nv))
    batch = flow.step_batch(Q, V)
    single = np.array([flow.step(a, b) for a, b in zip(Q, V, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=0.0, atol=1e-12)


@pytest.mark.slow
def test_the_ur5_that_came_in_too_fast_now_stops_in_time(monkeypatch):
    """Reach-avoid draw 926 of seed 0: without the rows every joint saturates and the arm hits the sphere."""
    scenario = generate("reach-avoid", 927, seed=0, robot="ur5")[926]
    braked = run_scenario(scenario, resolver="constrained").metrics
    assert braked["collisions"] == 0 and braked["success"]
    assert braked["min_clearance_m"] > 0.01
    monkeypatch.setattr("scenarios.build.BRAKE_MPS2", None)
    clipped = run_scenario(scenario, resolver="constrained").metrics
    assert clipped["collisions"] > 0 and clipped["min_clearance_m"] < 0.0
