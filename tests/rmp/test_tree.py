"""The RMP tree in a flow: shared parents computed once, leaves on nodes in closed loop, checks of malformed
nodes at ``flow.add``, the printed tree, and ``rmp.maps.check``."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from rmp.errors import InvalidGain, InvalidNode, NonFiniteError, RmpError, ShapeError
from rmp.maps import FramePosition, Node
from tests.conftest import load_robot, random_state

DT = 0.001


@pytest.fixture(scope="module", params=["panda", "ur5"])
def arm(request):
    return load_robot(request.param)


class Counted(FramePosition):
    """A frame position that counts its computations."""

    def __init__(self, frame):
        super().__init__(frame)
        self.calls = 0

    def compute(self, kinematics):
        self.calls += 1
        return super().compute(kinematics)


class Spring(rmp.leaves.Leaf):
    """``a = -k (x - goal) - d x_dot``, ``M = I``, in any dimension (one task at a time)."""

    defaults = {"k": 20.0, "d": 10.0}

    def __init__(self, task_map, goal, **params):
        super().__init__(task_map, **params)
        self.goal = np.asarray(goal, dtype=float)

    def policy(self, x, xd):
        return -self.k * (x - self.goal) - self.d * xd, np.eye(x.shape[0])


def counted_psi(calls: list, fn):
    def psi(x):
        calls.append(1)
        return fn(x)

    return psi


def test_shared_parents_are_computed_once_per_step(arm):
    tool = Counted(arm.ee_frame)
    psi_calls: list = []
    planar = Node(tool, counted_psi(psi_calls, lambda p: p[:2]), lambda p: np.eye(2, 3), name="planar")
    radius = Node(planar, np.linalg.norm, lambda r: r[None] / np.linalg.norm(r), name="radius")
    height = Node(tool, lambda p: p[2:], lambda p: np.eye(3)[2:], name="height")
    leaves = [
        Spring(tool, [0.4, 0.0, 0.4], name="on_tool"),  # the parent itself, directly
        Spring(planar, [0.4, 0.1], name="on_planar"),
        Spring(radius, [0.3], name="on_radius"),  # planar again, through radius
        rmp.leaves.Target(radius, [0.35], name="radius_target"),  # radius again
        rmp.leaves.Target(height, [0.4], name="height_target"),
        rmp.leaves.Damping(),
    ]
    flow = rmp.Flow(arm, leaves=leaves)
    q, v = random_state(arm, np.random.default_rng(0))
    tool.calls, psi_calls[:] = 0, []
    for step in range(1, 4):
        flow.step(q, v)
        assert tool.calls == step
        assert len(psi_calls) == step
    flow.evaluate(q, v)
    assert tool.calls == 4 and len(psi_calls) == 4


def test_identity_not_equality_decides_sharing(arm):
    """Two equal but distinct parent maps are two maps: each is computed once per step."""
    a, b = Counted(arm.ee_frame), Counted(arm.ee_frame)
    flow = rmp.Flow(
        arm,
        leaves=[
            Spring(Node(a, lambda p: p[:1], lambda p: np.eye(1, 3)), [0.3]),
            Spring(Node(b, lambda p: p[1:2], lambda p: np.eye(3)[1:2]), [0.0]),
            Spring(a, [0.3, 0.0, 0.4]),
            rmp.leaves.Damping(),
        ],
    )
    a.calls = b.calls = 0
    flow.step(arm.home, np.zeros(arm.nv))
    assert (a.calls, b.calls) == (1, 1)


def test_a_shared_built_in_map_gives_the_same_pullback_as_separate_maps(arm):
    """Sharing is only a saving: the command is the same with one shared parent or two equal ones."""
    q, v = random_state(arm, np.random.default_rng(3))

    def flow(shared: bool):
        first = FramePosition(arm.ee_frame)
        second = first if shared else FramePosition(arm.ee_frame)
        return rmp.Flow(
            arm,
            leaves=[
                Spring(first, [0.4, 0.1, 0.3]),
                rmp.leaves.Target(Node(second, lambda p: p[2:], lambda p: np.eye(3)[2:]), [0.5]),
                rmp.leaves.Damping(),
            ],
        )

    np.testing.assert_array_equal(flow(True).step(q, v), flow(False).step(q, v))


def angle_and_radius(arm, pole):
    tool = FramePosition(arm.ee_frame)
    offset = Node(tool, lambda p: p[:2] - pole, lambda p: np.eye(2, 3), name="offset")
    radius = Node(offset, np.linalg.norm, lambda r: r[None] / np.linalg.norm(r), name="radius")
    return tool, offset, radius


@pytest.mark.slow
def test_closed_loop_leaf_on_a_two_level_node_reaches_its_target(arm):
    """Target on the radius around a pole (node of a node of the tool position) converges to it."""
    q, v = arm.home.copy(), np.zeros(arm.nv)
    kin = rmp.Kinematics(arm.model)
    tool = FramePosition(arm.ee_frame)
    tool.bind(kin)
    kin.compute(q, v)
    start = tool.compute(kin).x[0]
    pole = start[:2] + np.array([0.1, 0.05])  # the tool starts about 11 cm from the pole
    _, _, radius = angle_and_radius(arm, pole)
    goal = 0.2
    flow = rmp.Flow(
        arm,
        leaves=[
            rmp.leaves.Target(radius, [goal], name="radius"),
            rmp.leaves.JointLimits(),
            rmp.leaves.Damping(),
        ],
    )
    for _ in range(2000):
        qdd = flow.step(q, v)
        v += qdd * DT
        q += v * DT
    final = float(flow.leaves[0].last.task.x[0, 0])
    assert abs(final - goal) < 1e-3
    # the node's value is the true distance of the tool to the pole
    kin.compute(q, v)
    assert abs(np.linalg.norm(tool.compute(kin).x[0, :2] - pole) - final) < 1e-12


# ---- malformed nodes are typed errors naming the node, and the flow keeps what it had -----------------


def good_psi(p):
    return p[2:]


def good_J(p):
    return np.eye(3)[2:]


MALFORMED = {
    "psi shape": (dict(psi=lambda p: np.ones((2, 2))), ShapeError, "psi"),
    "psi empty": (dict(psi=lambda p: np.zeros(0)), ShapeError, "psi"),
    "J shape": (dict(J=lambda p: np.ones(3)), ShapeError, "J(x)"),
    "J transposed": (dict(J=lambda p: np.ones((3, 1))), ShapeError, "J(x)"),
    "J_dot shape": (dict(J_dot=lambda p, pd: np.ones((3, 3))), ShapeError, "J_dot"),
    "psi nan": (dict(psi=lambda p: np.array([np.nan])), NonFiniteError, "psi"),
    "J inf": (dict(J=lambda p: np.array([[0.0, np.inf, 1.0]])), NonFiniteError, "J(x)"),
    "J_dot nan": (dict(J_dot=lambda p, pd: np.full((1, 3), np.nan)), NonFiniteError, "J_dot"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_node_is_a_typed_error_at_add(panda, case):
    change, error, part = MALFORMED[case]
    functions = {"psi": good_psi, "J": good_J, "J_dot": None, **change}
    node = Node(FramePosition(panda.ee_frame), name="my_height", **functions)
    flow = rmp.Flow(panda, leaves=[rmp.leaves.Damping()])
    with pytest.raises(error, match="my_height") as info:
        flow.add(rmp.leaves.Target(node, [0.4], name="hover"))
    assert part in str(info.value)
    assert any("hover" in note for note in info.value.__notes__)
    assert [leaf.name for leaf in flow.leaves] == ["damping_rmp"]  # nothing half-added
    flow.step(panda.home, np.zeros(panda.nv))


def test_a_node_that_goes_bad_later_is_named_at_that_step(panda):
    state = {"bad": False}

    def psi(p):
        return np.array([np.nan if state["bad"] else p[2]])

    flow = rmp.Flow(
        panda, leaves=[rmp.leaves.Target(Node(FramePosition(panda.ee_frame), psi, good_J, name="z"), [0.4])]
    )
    flow.step(panda.home, np.zeros(panda.nv))
    state["bad"] = True
    with pytest.raises(NonFiniteError, match="node 'z': psi"):
        flow.step(panda.home, np.zeros(panda.nv))


def test_output_dimension_must_stay_the_same(panda):
    size = {"m": 1}
    node = Node(
        FramePosition(panda.ee_frame), lambda p: p[: size["m"]], lambda p: np.eye(3)[: size["m"]], name="grow"
    )
    flow = rmp.Flow(panda, leaves=[Spring(node, [0.3])])
    flow.step(panda.home, np.zeros(panda.nv))
    size["m"] = 2
    with pytest.raises(ShapeError, match="node 'grow': psi"):
        flow.step(panda.home, np.zeros(panda.nv))


def test_built_in_leaves_on_nodes_check_dimensions(panda):
    tool = FramePosition(panda.ee_frame)
    planar = Node(tool, lambda p: p[:2], lambda p: np.eye(2, 3), name="planar")
    flow = rmp.Flow(panda)
    with pytest.raises(ShapeError, match="target_rmp"):
        flow.add(rmp.leaves.Target(planar, [0.4]))  # a 1-D goal for a 2-D node
    with pytest.raises(ShapeError, match="Target.position"):
        rmp.leaves.Target(planar, np.zeros((2, 2)))
    target = flow.add(rmp.leaves.Target(planar, [0.4, 0.1]))
    with pytest.raises(ShapeError, match="Target.position"):
        target.set_target([0.1, 0.2, 0.3])
    with pytest.raises(ShapeError, match="target_rmp"):  # also through a wrapper
        flow.add(rmp.leaves.Noisy(rmp.leaves.Target(planar, [0.4]), 0.1))
    # a 1-D barrier policy on a 2-D node: its output shapes are checked at each step, naming the leaf
    flow.add(rmp.leaves.DistancePolicy(planar, name="barrier"))
    with pytest.raises(ShapeError, match="barrier: policy acceleration"):
        flow.step(panda.home, np.zeros(panda.nv))


def test_node_arguments_are_checked():
    for kwargs, part in (
        (dict(parent=FramePosition("tool"), psi=1.0, J=good_J), "psi"),
        (dict(parent="tool", psi=good_psi, J=good_J), "parent"),
        (dict(parent=FramePosition("tool"), psi=good_psi, J=good_J, J_dot=np.zeros((1, 3))), "J_dot"),
    ):
        with pytest.raises(InvalidNode, match=part) as info:
            Node(**kwargs)
        assert isinstance(info.value, RmpError) and isinstance(info.value, TypeError)


def test_check_leaves_the_flow_as_it_was(panda):
    node = Node(FramePosition(panda.ee_frame), good_psi, good_J, name="z")
    flow = rmp.Flow(panda, leaves=[rmp.leaves.Target(node, [0.4]), rmp.leaves.Damping()])
    q, v = random_state(panda, np.random.default_rng(6))
    qdd = flow.step(q, v)
    before = flow.leaves[0].last.task.x.copy()
    assert rmp.maps.check(node, panda.home, np.ones(panda.nv)).ok
    np.testing.assert_array_equal(flow.leaves[0].last.task.x, before)
    np.testing.assert_array_equal(flow.step(q, v), qdd)


# ---- the printed tree ---------------------------------------------------------------------------------


def test_evaluate_prints_the_tree(arm):
    tool, offset, radius = angle_and_radius(arm, np.array([0.45, 0.0]))
    angle = Node(
        offset, lambda r: np.arctan2(r[1], r[0]), lambda r: np.array([[-r[1], r[0]]]) / (r @ r), name="angle"
    )
    flow = rmp.Flow(
        arm,
        leaves=[
            rmp.leaves.Target(arm.ee_frame, [0.4, 0.0, 0.4]),
            Spring(angle, [0.5], name="spin"),
            rmp.leaves.Target(radius, [0.15], name="on_circle"),
            Spring(tool, [0.4, 0.0, 0.4], name="tool_spring"),
            rmp.leaves.JointLimits(),
            rmp.leaves.Damping(),
        ],
    )
    q, v = random_state(arm, np.random.default_rng(1))
    report = flow.evaluate(q, v)
    labels = [label for label, _ in report.rows()]
    frame = f"FramePosition({arm.ee_frame})"
    assert labels == [
        "target_rmp",
        frame,
        "├─ offset (node, 2-D)",
        "│  ├─ angle (node, 1-D)",
        "│  │  └─ spin",
        "│  └─ radius (node, 1-D)",
        "│     └─ on_circle",
        "└─ tool_spring",
        "joint_limit_rmp",
        "damping_rmp",
    ]
    text = str(report)
    assert text.splitlines()[0].startswith("tree")
    for label in labels:
        assert label in text
    # each map row sums the leaves under it; the shares of the top rows add up to one
    rows = dict(report.rows())
    offset_row = rows["├─ offset (node, 2-D)"]
    by_name = {leaf.name: leaf for leaf in report.leaves}
    np.testing.assert_allclose(offset_row.f, by_name["spin"].f + by_name["on_circle"].f)
    assert offset_row.metric_trace == pytest.approx(
        by_name["spin"].metric_trace + by_name["on_circle"].metric_trace
    )
    assert sum(entry.metric_trace for entry in report.tree) == pytest.approx(np.trace(report.M))
    assert offset_row.tasks == 1
    # the existing API is untouched: one report per leaf in order, the dominant leaf, the summed RMP
    assert [leaf.name for leaf in report.leaves] == [leaf.name for leaf in flow.leaves]
    np.testing.assert_allclose(sum(leaf.f for leaf in report.leaves), report.f, atol=1e-9)
    assert report.dominant in by_name


def test_a_flat_flow_still_prints_a_table(panda):
    flow = rmp.Flow(panda, leaves=[rmp.leaves.Target(panda.ee_frame, [0.4, 0, 0.4]), rmp.leaves.Damping()])
    text = str(flow.evaluate(panda.home, np.zeros(panda.nv)))
    lines = text.splitlines()
    assert lines[0].split() == ["leaf", "tasks", "|f|", "tr(M)", "share"]
    assert lines[1].startswith("target_rmp") and lines[2].startswith("damping_rmp")


# ---- rmp.maps.check ---------------------------------------------------------------------------------


def test_check_passes_a_correct_node_and_catches_wrong_derivatives(arm):
    tool = FramePosition(arm.ee_frame)
    pole = np.array([0.45, 0.0])

    def psi(p):
        r = p[:2] - pole
        return np.array([np.arctan2(r[1], r[0]), r @ r])

    def J(p):
        r = p[:2] - pole
        return np.array([[-r[1], r[0], 0.0], [2 * r[0], 2 * r[1], 0.0]]) / np.array([[r @ r], [1.0]])

    def J_dot(p, pd):
        r, rd = p[:2] - pole, pd[:2]
        s, sd = r @ r, 2 * r @ rd
        row = (np.array([-rd[1], rd[0]]) * s - np.array([-r[1], r[0]]) * sd) / s**2
        return np.array([[row[0], row[1], 0.0], [2 * rd[0], 2 * rd[1], 0.0]])

    q, v = random_state(arm, np.random.default_rng(2))
    good = Node(tool, psi, J, J_dot, name="polar")
    result = rmp.maps.check(good, q, v, robot=arm)
    assert result.ok and result.worst < 1e-7 and result.tasks == 1
    assert result.chain_jacobian < 1e-6 and result.chain_curvature < 1e-5
    assert "polar" in repr(result) and repr(result).endswith("ok)")
    assert rmp.maps.check(Node(tool, psi, J, name="polar_default"), q, v, robot=arm).ok

    wrong_J = Node(tool, psi, lambda p: J(p) * np.array([[1.0], [1.01]]), J_dot, name="wrong_J")
    result = rmp.maps.check(wrong_J, q, v, robot=arm)
    assert not result.ok and result.jacobian > 1e-4 and "FAILED" in repr(result)
    wrong_Jdot = Node(tool, psi, J, lambda p, pd: 0.5 * J_dot(p, pd), name="wrong_J_dot")
    result = rmp.maps.check(wrong_Jdot, q, v, robot=arm)
    assert not result.ok and result.curvature > 1e-4 and result.jacobian < 1e-7


def test_check_uses_the_flow_the_node_is_in(panda):
    node = Node(FramePosition(panda.ee_frame), good_psi, good_J, name="z")
    with pytest.raises(InvalidGain, match="not bound"):
        rmp.maps.check(node, panda.home, np.zeros(panda.nv))
    flow = rmp.Flow(panda, leaves=[rmp.leaves.Target(node, [0.4]), rmp.leaves.Damping()])
    q, v = random_state(panda, np.random.default_rng(4))
    assert rmp.maps.check(node, q, v).ok
    with pytest.raises(InvalidGain, match="Node"):
        rmp.maps.check(FramePosition(panda.ee_frame), q, v)
    flow.step(q, v)  # the flow still steps after the check


def test_node_repr_names_it(panda):
    node = Node(FramePosition(panda.ee_frame), good_psi, good_J)
    assert node.name == "good_psi" and "good_psi" in repr(node)
    assert Node(FramePosition(panda.ee_frame), lambda p: p[2:], good_J).name == "node"
