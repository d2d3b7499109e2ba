"""Nodes of the RMP tree: finite-difference checks of chained Jacobians and curvatures on every built-in
parent map, nodes of nodes, the default ``J_dot x_dot``, and property tests of the chain rule."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import rmp
from rmp.kinematics import Kinematics
from rmp.maps import FrameAxes, FramePosition, GeometryPairDistance, JointLimitDistance, JointSpace, Node
from rmp.maps.node import directional_curvature
from rmp.maps.sphere_distance import SphereObstacleDistance
from tests.conftest import random_state
from tests.rmp.test_maps import OBSTACLE_SETS, _spheres, fd_check


def smooth(m_in: int, seed: int):
    """A nonlinear ``psi: R^m_in -> R^2`` with its exact ``J`` and ``J_dot``.

    ``psi(x) = [sin(a.x), (b.x)^2 + 0.5 a.x]``.
    """
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=m_in), rng.normal(size=m_in)

    def psi(x):
        return np.array([np.sin(a @ x), (b @ x) ** 2 + 0.5 * (a @ x)])

    def J(x):
        return np.stack([np.cos(a @ x) * a, 2.0 * (b @ x) * b + 0.5 * a])

    def J_dot(x, xd):
        return np.stack([-np.sin(a @ x) * (a @ xd) * a, 2.0 * (b @ xd) * b])

    return psi, J, J_dot


def node_on(parent, m_in: int, seed: int, with_jdot: bool = True, name: str = "smooth") -> Node:
    psi, J, J_dot = smooth(m_in, seed)
    return Node(parent, psi, J, J_dot if with_jdot else None, name=name)


def two_levels(parent, m_in: int, seed: int, with_jdot: bool = True) -> Node:
    """A node (2-D output) on a node (2-D output) on ``parent``."""
    return node_on(node_on(parent, m_in, seed, with_jdot, "first"), 2, seed + 1, with_jdot, "second")


PARENTS = {
    "frame_position": (lambda robot, rng: FramePosition(robot.ee_frame, offset=[0.01, -0.02, 0.03]), 3),
    "frame_axes": (lambda robot, rng: FrameAxes(robot.ee_frame, "xz"), 3),
    "joint_space": (lambda robot, rng: JointSpace(robot.joint_names[1:4]), 3),
    "joint_limits": (lambda robot, rng: JointLimitDistance(), 1),
    "sphere_distance": (
        lambda robot, rng: SphereObstacleDistance(_spheres(robot, rng, 4), OBSTACLE_SETS["box"]),
        1,
    ),
}


@pytest.mark.parametrize("kind", sorted(PARENTS))
@pytest.mark.parametrize("with_jdot", [True, False], ids=["J_dot", "default"])
@pytest.mark.parametrize("seed", range(2))
def test_chained_jacobian_and_curvature(any_robot, kind, with_jdot, seed):
    make, m_in = PARENTS[kind]
    rng = np.random.default_rng(seed)
    fd_check(any_robot, node_on(make(any_robot, rng), m_in, seed, with_jdot), seed)


@pytest.mark.parametrize("kind", sorted(PARENTS))
@pytest.mark.parametrize("with_jdot", [True, False], ids=["J_dot", "default"])
def test_node_of_node(any_robot, kind, with_jdot):
    make, m_in = PARENTS[kind]
    rng = np.random.default_rng(5)
    fd_check(any_robot, two_levels(make(any_robot, rng), m_in, 5, with_jdot), 5)


@pytest.mark.parametrize("seed", range(2))
def test_node_on_link_pair_distances(any_robot, seed):
    """On coal distances (an approximate curvature, see GeometryPairDistance): the chain rule holds exactly
    against the parent's own terms, and the Jacobian agrees with differences along random directions."""
    q, v = random_state(any_robot, np.random.default_rng(seed))
    kin = Kinematics(any_robot.model)
    parent = GeometryPairDistance(any_robot.collision_model, any_robot.self_collision_pairs)
    psi, J, J_dot = smooth(1, seed)
    node = Node(parent, psi, J, J_dot, name="pairs")
    node.bind(kin)
    kin.compute(q, v)
    s, p = node.compute(kin), parent.compute(kin)
    assert s.x.shape == (p.count, 2) and s.J.shape == (p.count, 2, any_robot.nv)
    for k in range(p.count):
        x, xd = p.x[k], p.xd[k]
        np.testing.assert_allclose(s.x[k], psi(x), atol=1e-15)
        np.testing.assert_allclose(s.J[k], J(x) @ p.J[k], atol=1e-12)
        np.testing.assert_allclose(s.xd[k], J(x) @ xd, atol=1e-12)
        np.testing.assert_allclose(s.Jdv[k], J(x) @ p.Jdv[k] + J_dot(x, xd) @ xd, atol=1e-12)

    def outputs(qq):
        kin.compute(qq, v)
        return node.compute(kin).x.copy()

    dq = np.random.default_rng(seed).normal(size=any_robot.nv)
    dq /= np.linalg.norm(dq)
    h = 1e-6
    fd = (outputs(q + h * dq) - outputs(q - h * dq)) / (2 * h)
    err = np.abs(fd - np.einsum("pmn,n->pm", s.J, dq)).max(axis=1)
    positive = p.x[:, 0] > 1e-3
    assert np.median(err[positive]) < 1e-6


@pytest.mark.parametrize("kind", sorted(PARENTS))
def test_default_curvature_agrees_with_the_given_one(any_robot, kind):
    make, m_in = PARENTS[kind]
    rng = np.random.default_rng(11)
    q, v = random_state(any_robot, rng)
    kin = Kinematics(any_robot.model)
    given_, default = two_levels(make(any_robot, rng), m_in, 11), None
    default = two_levels(given_.chain[-1], m_in, 11, with_jdot=False)
    given_.bind(kin)
    default.bind(kin)
    kin.compute(q, v)
    a, b = given_.compute(kin), default.compute(kin)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.J, b.J)
    scale = max(1.0, np.abs(a.Jdv).max(initial=0.0))
    assert np.abs(a.Jdv - b.Jdv).max(initial=0.0) <= 1e-6 * scale


def test_stacked_parent_maps_task_by_task(panda):
    """A parent with P tasks gives P tasks, each the image of its own parent task."""
    kin = Kinematics(panda.model)
    parent = FrameAxes(panda.ee_frame, "xyz")
    node = node_on(parent, 3, 0)
    node.bind(kin)
    q, v = random_state(panda, np.random.default_rng(0))
    kin.compute(q, v)
    s, p = node.compute(kin), parent.compute(kin)
    psi, J, J_dot = smooth(3, 0)
    assert s.count == 3
    for k in range(3):
        np.testing.assert_allclose(s.x[k], psi(p.x[k]))
        np.testing.assert_allclose(s.J[k], J(p.x[k]) @ p.J[k], atol=1e-12)
        np.testing.assert_allclose(
            s.Jdv[k], J(p.x[k]) @ p.Jdv[k] + J_dot(p.x[k], p.xd[k]) @ p.xd[k], atol=1e-12
        )


def test_empty_parent_gives_no_task(panda):
    kin = Kinematics(panda.model)
    far = SphereObstacleDistance(_spheres(panda, np.random.default_rng(0)), [rmp.Sphere([3, 3, 3], 0.1)], 0.5)
    node = node_on(far, 1, 0)
    node.bind(kin)
    kin.compute(panda.home, np.zeros(panda.nv))
    assert node.compute(kin).count == 0


# ---- property tests: the chain rule and the default curvature on random states -----------------------


@st.composite
def parent_states(draw):
    """A random parent task state ``(x, x_dot, J, Jdot_v)`` of P tasks of dimension k over nv joints."""
    P, k, nv = draw(st.integers(1, 4)), draw(st.integers(1, 4)), draw(st.integers(1, 8))
    floats = st.floats(-2.0, 2.0, allow_nan=False, width=64)
    x = draw(hnp.arrays(float, (P, k), elements=floats))
    xd = draw(hnp.arrays(float, (P, k), elements=floats))
    J = draw(hnp.arrays(float, (P, k, nv), elements=floats))
    jdv = draw(hnp.arrays(float, (P, k), elements=floats))
    return rmp.maps.TaskState(x, xd, J, jdv), draw(st.integers(0, 2**16))


@settings(max_examples=60, deadline=None, derandomize=True)
@given(parent_states())
def test_chain_rule_property(case):
    state, seed = case
    P, k = state.x.shape
    psi, J, J_dot = smooth(k, seed)
    out = Node(FramePosition("unused"), psi, J, J_dot).evaluate(state)
    for p in range(P):
        Jp = J(state.x[p])
        np.testing.assert_allclose(out.x[p], psi(state.x[p]), atol=1e-14)
        np.testing.assert_allclose(out.xd[p], Jp @ state.xd[p], atol=1e-12)
        np.testing.assert_allclose(out.J[p], Jp @ state.J[p], atol=1e-12)
        expected = Jp @ state.Jdv[p] + J_dot(state.x[p], state.xd[p]) @ state.xd[p]
        np.testing.assert_allclose(out.Jdv[p], expected, atol=1e-11)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    st.integers(1, 6),
    st.integers(0, 2**16),
    st.floats(1e-3, 10.0),
    st.floats(1e-2, 20.0),
)
def test_default_curvature_is_accurate_to_1e_6(m_in, seed, speed, size):
    """The documented accuracy: 1e-6 relative to the largest of the exact entries (absolute below 1)."""
    rng = np.random.default_rng(seed)
    psi, J, J_dot = smooth(m_in, seed)
    x = size * rng.normal(size=m_in) / np.sqrt(m_in)
    xd = speed * rng.normal(size=m_in) / np.sqrt(m_in)
    exact = J_dot(x, xd) @ xd
    error = np.abs(directional_curvature(J, x, xd) - exact).max()
    assert error <= 1e-6 * max(1.0, np.abs(exact).max())


def test_default_curvature_is_exact_for_constant_jacobians_and_at_rest():
    Jc = np.array([[1.0, 2.0, -3.0]])
    x = np.array([0.3, -0.2, 0.9])
    assert np.all(directional_curvature(lambda x: Jc, x, np.array([4.0, -1.0, 2.0])) == 0.0)
    assert np.all(directional_curvature(lambda x: np.outer([1.0], x), x, np.zeros(3)) == 0.0)
