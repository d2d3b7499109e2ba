"""Proposal leaves (tool and body detours): never into an obstacle, and never without effect."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
import robots
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.leaves.proposals import PROBE_POINTS, open_ways, ways_around


def random_obstacles(rng: np.random.Generator):
    out = []
    for _ in range(int(rng.integers(1, 5))):
        center = rng.uniform([0.2, -0.4, 0.1], [0.8, 0.4, 0.8])
        if rng.uniform() < 0.5:
            out.append(rmp.Sphere(center, float(rng.uniform(0.03, 0.15))))
        else:
            out.append(rmp.Box(center, rng.uniform(0.01, 0.2, 3)))
    return out


@pytest.mark.parametrize("seed", range(20))
def test_ways_never_point_into_the_nearest_obstacle_and_open_ways_are_clear(seed):
    rng = np.random.default_rng(seed)
    obstacles = ObstacleSet(random_obstacles(rng))
    x = rng.uniform([0.1, -0.5, 0.05], [0.9, 0.5, 0.9], (64, 3))
    x = x[obstacles.distances(x).min(axis=1) > 0.005]  # points outside every obstacle
    g = rng.normal(size=x.shape)
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    T, ok = ways_around(x, g, obstacles, np.array([0.0, 0.0, 1.0]), 0.3)
    nearest = np.argmin(obstacles.distances(x), axis=1)
    normal = obstacles.terms(x, nearest, np.zeros_like(x))[0]
    into = np.einsum("pwk,pk->pw", T, normal)
    assert (into[ok] >= -1e-9).all()  # a takeable way never has a component into the nearest surface
    np.testing.assert_allclose(np.linalg.norm(T[ok], axis=1), 1.0, rtol=1e-12)
    opened = open_ways(x, T, ok, obstacles, 0.3, 0.5, 0.0)
    assert opened.any()
    here = obstacles.distances(x).min(axis=1)
    stations = np.linspace(0.0, 1.0, PROBE_POINTS + 1)[1:, None]
    for p, w in zip(*np.nonzero(opened), strict=True):  # the probe stations along an open way stay clear
        step = x[p] + 0.3 * stations * T[p, w]
        assert obstacles.distances(step).min() >= 0.5 * here[p] - 1e-9
        assert (step[:, 2] >= 0.0).all()


WALL = rmp.Box([0.50, 0.0, 0.40], [0.015, 0.15, 0.20])


def engaged_state(robot, leaf_factory):
    """Walk the arm toward a target behind WALL until the proposal leaf is active; return (q, v, target)."""
    target = np.array([0.66, 0.0, 0.40])
    leaf = leaf_factory(target)
    flow = rmp.Flow(
        robot,
        resolver=rmp.Deterministic(),
        leaves=[
            rmp.leaves.Target(robot.ee_frame, target),
            rmp.leaves.JointLimits(),
            rmp.leaves.Damping(),
            rmp.leaves.CollisionAvoidance([WALL]),
            leaf,
        ],
    )
    q, v = robot.home.copy(), np.zeros(robot.nv)
    for _ in range(3000):
        qdd = flow.step(q, v)
        if leaf.last is not None and leaf.last.distribution is not None:
            return q, v, target
        v = v + qdd * 1e-3
        q = q + v * 1e-3
    pytest.fail(f"{leaf.name} never became active")


FACTORIES = {
    "detour_rmp": lambda robot: lambda target: rmp.leaves.Detour(robot.ee_frame, target, [WALL], ways=4),
    "body_detour_rmp": lambda robot: (
        lambda target: rmp.leaves.BodyDetour(target, [WALL], engage_distance=0.3)
    ),
}


@pytest.mark.parametrize("arm", ["panda", "ur5"])
@pytest.mark.parametrize("name", list(FACTORIES))
def test_no_stochastic_leaf_leaves_the_deterministic_result_unchanged(arm, name):
    """Where the proposal is active, the Wasserstein resolve with it differs from the resolve without it."""
    robot = robots.load(arm)
    q, v, target = engaged_state(robot, FACTORIES[name](robot))

    def flow(with_leaf: bool, resolver):
        leaves = [
            rmp.leaves.Target(robot.ee_frame, target),
            rmp.leaves.JointLimits(),
            rmp.leaves.Damping(),
            rmp.leaves.CollisionAvoidance([WALL]),
        ]
        if with_leaf:
            leaves.append(FACTORIES[name](robot)(target))
        return rmp.Flow(robot, resolver=resolver, leaves=leaves)

    base = flow(False, rmp.Deterministic()).step(q, v)
    stochastic = flow(True, rmp.Wasserstein(n_samples=32, output="sample", seed=0))
    command = stochastic.step(q, v)
    assert stochastic.leaves[-1].last.distribution is not None
    assert np.linalg.norm(command - base) > 1e-3 * max(np.linalg.norm(base), 1.0)
    # without a stochastic leaf the Wasserstein resolver is the deterministic one
    np.testing.assert_allclose(flow(False, rmp.Wasserstein()).step(q, v), base, rtol=1e-9, atol=1e-9)


def test_body_points_come_from_the_sphere_model_of_every_arm():
    for arm in ("panda", "ur5", "xarm7"):
        robot = robots.load(arm)
        leaf = rmp.leaves.BodyDetour([0.5, 0.0, 0.4], [WALL])
        rmp.Flow(robot, leaves=[leaf, rmp.leaves.Damping()])
        P = len(leaf.radii)
        assert 3 <= P < len(robot.spheres)
        assert leaf.map.joints.min() >= 3


def test_proposal_parameters_are_validated():
    with pytest.raises(rmp.errors.InvalidGain, match="ways"):
        rmp.leaves.Detour("panda_hand_tcp", [0.6, 0.0, 0.4], [WALL], ways=3)
    with pytest.raises(rmp.errors.InvalidGain, match="ways"):
        rmp.leaves.BodyDetour([0.6, 0.0, 0.4], [WALL], ways=1)
    with pytest.raises(rmp.errors.ShapeError):
        rmp.leaves.BodyDetour([0.6, 0.0], [WALL])


def engaged_body(arm: str):
    """``(robot, body detour factory, q, v, target)`` of an arm at a state where its body detour is on."""
    robot = robots.load(arm)
    factory = FACTORIES["body_detour_rmp"](robot)
    return (robot, factory, *engaged_state(robot, factory))


def flow_at(robot, leaf, q, v, samples: int = 8):
    """A Wasserstein flow of ``leaf`` and damping, its kinematics computed at ``(q, v)``."""
    flow = rmp.Flow(
        robot, resolver=rmp.Wasserstein(n_samples=samples, seed=0), leaves=[leaf, rmp.leaves.Damping()]
    )
    flow.kinematics.compute(q, v)
    return flow


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_body_detour_keeps_only_the_engaged_points_and_pulls_back_the_same(arm):
    """The leaf's task holds only the engaged points' rows, with the pullback of the full-dimension policy."""
    robot, factory, q, v, target = engaged_body(arm)
    leaf = factory(target)
    flow = flow_at(robot, leaf, q, v, samples=32)
    terms = leaf.evaluate(flow.kinematics)
    P = len(leaf.radii)
    E = int(leaf.engaged.sum())
    assert 0 < E < P and terms.task.x.shape == (1, 3 * E) and terms.distribution.y.shape == (32, 3 * E)
    full = leaf.map.compute(flow.kinematics)  # every body point, as the policy sees them
    twin = factory(target)
    flow_at(robot, twin, q, v)
    y, M = twin.policy(full.x[0], full.xd[0])
    assert y.y.shape == (32, 3 * P)
    J = full.J[0]
    np.testing.assert_allclose(J.T @ M @ J, terms.task.J[0].T @ terms.M[0] @ terms.task.J[0], atol=1e-8)
    mean_force = J.T @ M @ (y.y.mean(axis=0) - full.Jdv[0])
    reduced = terms.task.J[0].T @ terms.M[0] @ (terms.distribution.y.mean(axis=0) - terms.task.Jdv[0])
    np.testing.assert_allclose(mean_force, reduced, rtol=1e-9, atol=1e-8)


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_body_detour_is_off_once_a_body_point_is_within_the_release_distance_of_the_target(arm):
    robot, factory, q, v, target = engaged_body(arm)
    probe = factory(target)
    kinematics = flow_at(robot, probe, q, v).kinematics  # binding gives the leaf its map of body points
    points = probe.map.compute(kinematics).x[0].reshape(-1, 3)
    nearest = float(np.linalg.norm(points - np.asarray(target), axis=1).min())
    for release, on in ((nearest - 0.01, True), (nearest + 0.01, False)):
        leaf = rmp.leaves.BodyDetour(target, [WALL], engage_distance=0.3, release_distance=release)
        flow_at(robot, leaf, q, v).step(q, v)
        assert (leaf.last.distribution is not None) == on, (release, nearest)
        assert leaf.engaged.any() == on


def test_way_counts_read_from_a_file_as_floats_are_accepted():
    detour = rmp.leaves.Detour("panda_hand_tcp", [0.6, 0.0, 0.4], [WALL], ways=4.0)
    body = rmp.leaves.BodyDetour([0.6, 0.0, 0.4], [WALL], ways=2.0)
    assert type(detour.ways) is int and detour.ways == 4 and type(body.ways) is int and body.ways == 2
