"""The posture proposal leaf: collision-free IK postures, off until the arm is stuck, then a pull to one."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
import robots
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.leaves.postures import (
    PostureModel,
    clearances,
    distinct,
    nearest_turns,
    path_clearance,
    solve_ik,
    via_point,
)

WALL = rmp.Box([0.50, 0.0, 0.40], [0.015, 0.15, 0.20])
TARGET = np.array([0.66, 0.0, 0.40])


def trap(arm: str, i: int = 0):
    """The obstacles and target of generated trap ``i`` (seed 4242) for ``arm``."""
    from scenarios.obstacles import rpy_matrix
    from scenarios.traps import trap_geometry

    boxes, target, _, _ = trap_geometry(4242, i, arm)
    return [rmp.Box(c, e, rotation=rpy_matrix((0.0, 0.0, yaw))) for c, e, yaw in boxes], target


def flow_with(robot, obstacles, target, extra=()):
    leaves = [
        rmp.leaves.Target(robot.ee_frame, target),
        rmp.leaves.JointLimits(),
        rmp.leaves.Damping(),
        rmp.leaves.CollisionAvoidance(obstacles),
        *extra,
    ]
    return rmp.Flow(robot, resolver=rmp.Deterministic(), leaves=leaves)


def load(arm: str):
    """A registered arm by name, or ``"ur5-by-path"``: the UR5 loaded from its URDF file."""
    if arm != "ur5-by-path":
        return robots.load(arm)
    from robots.paths import share_dir
    from tests.robots.conftest import UR5_HOME, load_quietly, ur5_urdf

    return load_quietly(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()], home=UR5_HOME)


@pytest.mark.parametrize("arm", ["panda", "ur5", "ur5-by-path"])
def test_postures_reach_the_target_clear_of_every_obstacle(arm):
    robot = load(arm)
    obstacles, target = trap(arm.removesuffix("-by-path"))
    leaf = rmp.leaves.PostureProposal(target, obstacles, seed=3)
    flow_with(robot, obstacles, target, [leaf])
    postures = leaf.solve(robot.home)
    assert 1 <= len(postures) <= leaf.max_postures
    model, wall = PostureModel(robot), ObstacleSet(obstacles)
    for q in postures:
        assert np.linalg.norm(model.tool(q) - target) < leaf.ik_tolerance
        assert (q >= robot.q_min).all() and (q <= robot.q_max).all()
    assert (clearances(model, postures, wall) >= leaf.posture_clearance).all()
    for i in range(len(postures)):  # distinct postures
        for j in range(i):
            assert np.linalg.norm(postures[i] - postures[j]) >= leaf.separation


@pytest.mark.parametrize("arm", ["panda", "ur5-by-path"])
def test_postures_fall_back_to_the_smaller_clearance_only_when_none_clears_the_larger(arm):
    robot = load(arm)
    obstacles, target = trap(arm.removesuffix("-by-path"))
    model, wall = PostureModel(robot), ObstacleSet(obstacles)

    def postures(**params):
        leaf = rmp.leaves.PostureProposal(target, obstacles, seed=3, **params)
        flow_with(robot, obstacles, target, [leaf])
        return leaf.solve(robot.home)

    usual = postures()
    assert len(usual) and (clearances(model, usual, wall) >= 0.015).all()
    np.testing.assert_array_equal(postures(min_clearance=-1.0), usual)  # some clear 1.5 cm: no fallback
    # none clears 1 m: those that clear min_clearance, filtered as the usual ones are
    np.testing.assert_array_equal(postures(posture_clearance=1.0, min_clearance=0.015), usual)
    fallback = postures(posture_clearance=1.0)
    assert len(fallback) and (clearances(model, fallback, wall) >= 0.005).all()
    assert len(postures(posture_clearance=1.0, min_clearance=1.0)) == 0


@pytest.mark.parametrize("arm", ["panda", "ur5-by-path"])
def test_compiled_ik_is_the_pinocchio_loop(arm):
    """The compiled IK and clearances give the Pinocchio loops' results to round-off, with every kind."""
    robot = load(arm)
    boxes, target = trap(arm.removesuffix("-by-path"), 1)
    obstacles = ObstacleSet(
        [
            *boxes,
            rmp.Sphere(target + [0.0, 0.0, 0.12], 0.05),
            rmp.Capsule(target + [-0.1, -0.15, -0.1], target + [-0.1, 0.15, -0.1], 0.03),
            rmp.Plane([0.0, 0.0, 1.0], -0.02),
        ]
    )
    compiled, reference = PostureModel(robot), PostureModel(robot)
    assert compiled.chain is not None
    reference.chain = None  # the Pinocchio loops
    rng = np.random.default_rng(5)
    starts = np.vstack([robot.home, rng.uniform(compiled.low, compiled.high, (15, robot.nq))])
    Q, errors = solve_ik(compiled, target, starts, obstacles, 0.06)
    Q_ref, errors_ref = solve_ik(reference, target, starts, obstacles, 0.06)
    np.testing.assert_allclose(Q, Q_ref, rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(errors, errors_ref, rtol=0.0, atol=1e-12)
    assert (errors < 0.005).sum() >= 8  # most starts reach the target (the leaf's ik_tolerance)
    free, _ = solve_ik(compiled, target, starts)  # the clearance push moved the solutions
    assert np.abs(free - Q).max() > 0.1
    np.testing.assert_allclose(free, solve_ik(reference, target, starts)[0], rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(
        clearances(compiled, Q, obstacles), clearances(reference, Q, obstacles), rtol=0.0, atol=1e-12
    )


def test_path_clearance_sees_the_wall_on_a_straight_joint_path():
    robot = robots.load("panda")
    model, wall = PostureModel(robot), ObstacleSet([WALL])
    q0 = robot.home.copy()
    q1 = q0.copy()
    q1[0] += 0.8  # turning the base sweeps the arm sideways, clear of a wall ahead ...
    assert path_clearance(model, q0, q1, ObstacleSet([rmp.Box([1.5, 0.0, 0.4], [0.015, 0.15, 0.2])])) > 0.3
    reach = q0.copy()
    reach[1], reach[3] = 0.6, -1.2  # ... stretching it forward passes through the wall
    assert path_clearance(model, q0, reach, wall) < 0.0
    assert clearances(model, q0[None], wall)[0] > 0.0


@pytest.mark.parametrize("arm", ["panda", "ur5-by-path"])
def test_via_point_joins_a_blocked_straight_path_clear_of_the_wall(arm):
    """From home to a posture behind the trap's wall: the straight path crosses it, the via path clears it."""
    robot = load(arm)
    obstacles, target = trap(arm.removesuffix("-by-path"), 2)
    leaf = rmp.leaves.PostureProposal(target, obstacles, seed=3)
    flow_with(robot, obstacles, target, [leaf])
    model, wall = PostureModel(robot), ObstacleSet(obstacles)
    home = robot.home
    blocked = [p for p in leaf.solve(home) if path_clearance(model, home, p, wall) < 0.0]
    assert blocked
    found = 0
    for posture in blocked:
        via, clear = via_point(model, home, posture, wall, np.random.default_rng(0), needed=0.0)
        assert (via >= model.low).all() and (via <= model.high).all()
        legs = [path_clearance(model, home, via, wall, 200), path_clearance(model, via, posture, wall, 200)]
        dense = min(legs)
        assert dense == pytest.approx(clear, abs=0.005)  # the legs' own check is fine enough
        found += clear >= 0.0
    assert found >= 1


def test_distinct_keeps_the_nearest_of_each_cluster():
    Q = np.array([[0.0, 0.0], [0.1, 0.0], [2.0, 0.0], [2.05, 0.1], [5.0, 0.0]])
    assert distinct(Q, np.zeros(2), 1.0, 10).tolist() == [0, 2, 4]
    assert distinct(Q, np.array([5.0, 0.0]), 1.0, 2).tolist() == [4, 3]


@pytest.mark.parametrize("arm", ["panda", "xarm7", "ur5-by-path"])
def test_nearest_turns_give_the_same_placements_a_whole_turn_nearer(arm):
    """Whole turns of the revolute joints: same tool and spheres, each joint at its nearest allowed turn."""
    robot = load(arm)
    model = PostureModel(robot)
    rng = np.random.default_rng(11)
    Q = rng.uniform(model.low, model.high, (200, robot.nq))
    reference = rng.uniform(model.low, model.high)
    turned = nearest_turns(model, Q, reference)
    turns = (turned - Q) / (2.0 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
    assert (turned >= model.low).all() and (turned <= model.high).all()
    for q, t in zip(Q[:20], turned[:20], strict=True):
        np.testing.assert_allclose(model.tool(t), model.tool(q), atol=1e-12)
        np.testing.assert_allclose(model.sphere_centres(t), model.sphere_centres(q), atol=1e-12)
    for k in (-1.0, 1.0):  # no other turn within the limits is nearer the reference
        other = turned + 2.0 * np.pi * k
        allowed = (other >= model.low) & (other <= model.high)
        assert (np.abs(other - reference)[allowed] >= np.abs(turned - reference)[allowed]).all()
    full = (model.high - model.low) > 2.0 * np.pi
    assert full.any() == (arm != "panda")  # the Panda's joints turn less than a turn: nothing changes
    np.testing.assert_array_equal(turned[:, ~full], Q[:, ~full])
    assert (np.abs(turned - Q) > 1.0).any() == full.any()  # some were turned where a turn fits


def test_postures_from_far_starts_are_the_turn_nearest_the_arm():
    """The UR5 (loaded by path): no posture is a whole turn of a joint away from a nearer equivalent."""
    robot = load("ur5-by-path")
    obstacles, target = trap("ur5")
    leaf = rmp.leaves.PostureProposal(target, obstacles, seed=3, n_starts=64)
    flow_with(robot, obstacles, target, [leaf])
    q = np.asarray(robot.home, dtype=float)
    postures = leaf.solve(q)
    model = PostureModel(robot)
    assert len(postures)
    np.testing.assert_array_equal(nearest_turns(model, postures, q), postures)
    assert (np.abs(postures - q) <= np.pi + 1e-12).all()


@pytest.mark.parametrize("arm", ["panda", "ur5-by-path"])
def test_leaf_is_off_until_the_arm_is_stuck_then_pulls_toward_open_postures(arm):
    """Deterministic runs with and without the leaf agree until the arm stalls at the wall; then samples."""
    robot = load(arm)
    obstacles, target = trap(arm.removesuffix("-by-path"))
    leaf = rmp.leaves.PostureProposal(target, obstacles, seed=1, stuck_steps=150)
    with_leaf, without = flow_with(robot, obstacles, target, [leaf]), flow_with(robot, obstacles, target)
    q, v = robot.home.copy(), np.zeros(robot.nv)
    steps = 0
    while leaf.last is None or leaf.last.distribution is None:
        if steps == 4000:
            pytest.fail("the posture leaf never became active")
        qdd = with_leaf.step(q, v)
        if leaf.last.distribution is None:
            np.testing.assert_array_equal(qdd, without.step(q, v))
            v = v + qdd * 1e-3
            q = q + v * 1e-3
            steps += 1
    assert steps >= leaf.stuck_steps  # not before the arm made no progress for stuck_steps steps
    tool = PostureModel(robot).tool(q)
    assert np.linalg.norm(tool - target) > leaf.reach_distance  # stalled short of the target
    terms = leaf.last
    samples = terms.distribution
    assert samples.y.shape == (leaf.n_samples, robot.nv)
    assert set(samples.labels.tolist()) == set(leaf.open_postures) and leaf.chosen in leaf.open_postures
    np.testing.assert_allclose(terms.M[0], leaf.metric_scalar * np.eye(robot.nv))
    for m in leaf.open_postures:  # each mode pulls toward its posture
        toward = samples.y[samples.labels == m].mean(axis=0) + leaf.damping_gain * v
        assert toward @ (leaf.postures[m] - q) > 0.0
    # the active leaf changes the resolve
    base = without.step(q, v)
    assert np.linalg.norm(with_leaf.step(q, v) - base) > 1e-3 * max(np.linalg.norm(base), 1.0)


def test_leaf_is_off_far_from_obstacles_and_without_them():
    robot = robots.load("panda")
    far_wall = rmp.Box([1.5, 1.5, 0.4], [0.015, 0.15, 0.2])
    for obstacles in ([far_wall], []):
        leaf = rmp.leaves.PostureProposal(TARGET, obstacles, stuck_steps=1)
        rmp.Flow(robot, leaves=[leaf, rmp.leaves.Damping()])
        for _ in range(5):  # no progress at all, but nothing near: off
            assert leaf.policy(robot.home, np.zeros(robot.nv)) is None


def test_posture_parameters_are_validated():
    with pytest.raises(rmp.errors.InvalidGain, match="n_samples"):
        rmp.leaves.PostureProposal(TARGET, [WALL], n_samples=1)
    with pytest.raises(rmp.errors.InvalidGain, match="via_points"):
        rmp.leaves.PostureProposal(TARGET, [WALL], via_points=-1)
    with pytest.raises(rmp.errors.InvalidGain, match="ik_clear_iterations must be >= 0"):
        rmp.leaves.PostureProposal(TARGET, [WALL], ik_clear_iterations=-1)
    with pytest.raises(rmp.errors.InvalidGain, match="damping_gain must be > 0"):
        rmp.leaves.PostureProposal(TARGET, [WALL], damping_gain=0.0)
    for bad in ({"settle_distance": -0.1}, {"settle_metric_scalar": 0.0}):
        with pytest.raises(rmp.errors.InvalidGain, match="settle_distance must be >= 0"):
            rmp.leaves.PostureProposal(TARGET, [WALL], **bad)
    with pytest.raises(rmp.errors.InvalidGain, match="unknown parameter"):
        rmp.leaves.PostureProposal(TARGET, [WALL], ways=2)
    with pytest.raises(rmp.errors.ShapeError):
        rmp.leaves.PostureProposal([0.6, 0.0], [WALL])


def _settle_loop(arm: str, index: int, steps: int = 4000, **posture):
    """A kinematic loop (1 ms steps, deterministic resolver) of the posture method on clutter scene ``index``.

    Seed 4242; ``posture`` overrides the posture leaf's parameters. Returns the scenario's set-up, the
    posture leaf, the final ``(q, v)``, the tool's final distance to the target [m] and the smallest
    clearance [m] of the control spheres over the run (every tenth step).
    """
    from scenarios.build import build_flow
    from scenarios.suite import generate
    from scenarios.traps import with_method
    from tests.scenarios.test_traps import ur5_by_path

    robot = ur5_by_path() if arm == "ur5-by-path" else arm
    scene = generate("clutter", index + 1, seed=4242, robot=robot)[index]
    scene = with_method(scene, "wasserstein-sample-4way-body-posture")
    leaves = {**scene.leaves, "posture_rmp": posture}
    update = {"resolver": "deterministic", "resolver_params": {}, "leaves": leaves}
    setup = build_flow(scene.model_copy(update=update))
    leaf = next(leaf for leaf in setup.flow.leaves if leaf.name == "posture_rmp")
    model, obstacles = PostureModel(setup.robot), ObstacleSet(setup.obstacles)
    q, v, low = setup.q0.copy(), np.zeros(setup.robot.nv), np.inf
    for k in range(steps):
        v = v + 1e-3 * setup.flow.step(q, v)
        q = q + 1e-3 * v
        if k % 10 == 0:
            low = min(low, float(clearances(model, q[None], obstacles)[0]))
    return setup, leaf, (q, v), float(np.linalg.norm(model.tool(q) - setup.goals[0].position)), low


@pytest.mark.parametrize("arm", ["ur5", "ur5-by-path"])
def test_the_clearance_push_brings_starts_stuck_among_obstacles_clear(arm):
    """The UR5's clutter scene 7 (seed 4242) where the arm stalls: 40 push steps leave only a far posture."""
    setup, leaf, (q, _), _, _ = _settle_loop(arm, 7, steps=1500, stuck_steps=10**9)
    model, obstacles = PostureModel(setup.robot), ObstacleSet(setup.obstacles)
    target = setup.goals[0].position
    postures = {}
    for iterations in (40, leaf.ik_clear_iterations):
        leaf.ik_clear_iterations = iterations
        postures[iterations] = leaf.solve(q)
        assert len(postures[iterations])
        assert (clearances(model, postures[iterations], obstacles) >= leaf.min_clearance).all()
        for p in postures[iterations]:
            assert np.linalg.norm(model.tool(p) - target) < leaf.ik_tolerance
    assert leaf.ik_clear_iterations == 150
    nearest = {k: float(np.linalg.norm(P - q, axis=1).min()) for k, P in postures.items()}
    assert nearest[40] > 4.0 and nearest[150] < 2.5, nearest
    assert (clearances(model, postures[150], obstacles) >= leaf.posture_clearance).all()


#: (arm, clutter scene of seed 4242): goals that leave the control spheres less room than the barrier does
TIGHT_GOALS = [("panda", 2), ("ur5-by-path", 2)]


@pytest.mark.parametrize(("arm", "index"), TIGHT_GOALS, ids=[a for a, _ in TIGHT_GOALS])
def test_settled_posture_overrides_the_barrier_along_a_checked_segment_and_holds(arm, index):
    setup, leaf, _, error, low = _settle_loop(arm, index)
    _, unsettled, _, short, _ = _settle_loop(arm, index, settle_distance=0.0)
    assert not unsettled.settled and short > 0.01  # the barrier holds the tool short of the target
    assert leaf.settled and leaf.active and error < 0.005 and low > 0.0  # on it, and clear all the way
    assert np.linalg.norm(PostureModel(setup.robot).tool(leaf.postures[leaf.chosen]) - leaf.target) < 0.005
    np.testing.assert_array_equal(leaf.last.M[0], leaf.settle_metric_scalar * np.eye(setup.robot.nv))
    assert set(leaf.last.distribution.labels.tolist()) == {leaf.chosen}


def test_the_settled_state_ends_when_an_obstacle_or_the_target_moves():
    setup, leaf, (q, v), _, _ = _settle_loop("panda", 2)
    obstacles = list(setup.obstacles)
    leaf.update(obstacles)
    leaf.set_target(leaf.target.copy())
    assert leaf.settled  # the same obstacles and target: still settled
    moved = [obstacles[0].moved(obstacles[0].position + [0.0, 0.0, 0.001]), *obstacles[1:]]
    leaf.update(moved)
    assert not leaf.settled and leaf.active  # a millimetre: the segment was checked against the old ones
    setup.flow.step(q, v)
    assert leaf.settled  # checked again against the obstacles as they are now
    leaf.set_target(leaf.target + [0.0, 0.0, 0.001])
    assert not leaf.settled and not leaf.active


@pytest.mark.parametrize(("k_p", "k_d"), [(30.0, 10.0), (25.0, 10.0), (10.0, 10.0)])
def test_spring_path_is_the_damped_spring_from_the_present_velocity(k_p, k_d):
    """Under-, critically and over-damped: the closed form against an ODE solver, spaced by PATH_STEP."""
    from scipy.integrate import solve_ivp

    from rmp.leaves.postures import PATH_STEP, spring_path

    rng = np.random.default_rng(5)
    q0, v0, q1 = 0.3 * rng.standard_normal(7), rng.standard_normal(7), rng.standard_normal(7)
    path = spring_path(q0, v0, q1, k_p, k_d)
    slow = max(r.real for r in np.roots([1.0, k_d, k_p]))
    times = np.arange(1, len(path)) * (np.log(1e-3) / slow) / (len(path) - 1)

    def spring(_, x):
        return np.concatenate([x[7:], k_p * (q1 - x[:7]) - k_d * x[7:]])

    start = np.concatenate([q0, v0])
    exact = solve_ivp(spring, (0.0, times[-1]), start, t_eval=times, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(path[:-1], exact.y[:7].T, atol=1e-8)
    np.testing.assert_array_equal(path[-1], q1)
    steps = np.linalg.norm(np.diff(np.vstack([q0, path]), axis=0), axis=1)
    assert steps.max() <= PATH_STEP and len(path) >= 17


def test_the_leaf_settles_only_if_the_path_from_its_velocity_clears_the_obstacles():
    """A ball beside the straight segment, where the spring's swing from a fast start passes: no settling."""
    from rmp.leaves.postures import spring_path

    robot = robots.load("panda")
    leaf = rmp.leaves.PostureProposal(TARGET, [WALL])
    rmp.Flow(robot, leaves=[leaf, rmp.leaves.Damping()])
    model, goal = PostureModel(robot), robot.home.copy()
    q, v = goal + np.array([0.25, 0, 0, 0, 0, 0, 0]), np.array([0, 0, 0, 0, 0, 0, 0.0])
    v[3] = -2.0  # the elbow swings out, then back to the goal
    swing = spring_path(q, v, goal, leaf.position_gain, leaf.damping_gain)
    straight = q + np.linspace(0.0, 1.0, 64)[:, None] * (goal - q)
    centres = np.array([model.sphere_centres(c) for c in swing])  # (N, S, 3)
    line = np.array([model.sphere_centres(c) for c in straight])
    # each swing sphere's distance to every sphere surface on the straight segment, (N, S)
    gaps = np.linalg.norm(centres[:, :, None, None] - line[None, None], axis=-1) - model.radii
    k, s = np.unravel_index(np.argmax(gaps.min(axis=(2, 3))), gaps.shape[:2])
    ball = rmp.Sphere(centres[k, s], 0.01)
    leaf.update([ball])
    assert path_clearance(model, q, goal, leaf.obstacles) >= leaf.settle_clearance  # the segment clears it
    assert clearances(model, swing, leaf.obstacles).min() < 0.0  # the swing does not
    leaf.postures, leaf.chosen, leaf.active = goal[None], 0, True
    leaf._settle(q, v)
    assert not leaf.settled
    leaf._settle(q, np.zeros(robot.nv))  # at rest the pull runs along the segment: it clears the ball
    assert leaf.settled
