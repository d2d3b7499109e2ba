"""The self-collision map with a capsule broad phase: conservative bounds, coal's tasks, derivatives."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import rmp
from rmp.kinematics import Kinematics
from rmp.maps import CulledPairDistance, GeometryPairDistance
from rmp.maps.capsule_bounds import bounding_capsule, segment_point_distances
from tests.conftest import random_state
from tests.robots.conftest import arm, arm_path, path_robot, ur5_path_robot  # noqa: F401 (fixtures)

CUTOFF = 0.05
H = 1e-6


def _maps(robot, cutoff=CUTOFF):
    kin = Kinematics(robot.model)
    culled = CulledPairDistance(robot.collision_model, robot.self_collision_pairs, cutoff=cutoff)
    reference = GeometryPairDistance(robot.collision_model, robot.self_collision_pairs, cutoff=cutoff)
    culled.bind(kin)
    reference.bind(kin)
    return kin, culled, reference


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    return [random_state(robot, rng, margin=0.05) for _ in range(count)]


def test_capsules_hold_the_shapes():
    """Each fitted capsule holds its shape: hull vertices, box corners and round primitives' surfaces."""
    rng = np.random.default_rng(0)
    points = rng.normal(size=(200, 3)) * [0.1, 0.03, 0.02] + [0.2, -0.1, 0.05]
    shapes = {
        "convex": (coal.Convex.convexHull(list(points), False, None), points),
        "box": (
            coal.Box(0.3, 0.1, 0.05),
            np.array([[x, y, z] for x in (-0.15, 0.15) for y in (-0.05, 0.05) for z in (-0.025, 0.025)]),
        ),
    }
    for name, (shape, vertices) in shapes.items():
        a, b, r = bounding_capsule(shape)
        assert segment_point_distances(a, b, vertices).max() <= r, name
    a, b, r = bounding_capsule(coal.Cylinder(0.04, 0.3))
    angle = rng.uniform(0, 2 * np.pi, 100)
    rim = np.column_stack([0.04 * np.cos(angle), 0.04 * np.sin(angle), rng.choice([-0.15, 0.15], 100)])
    assert segment_point_distances(a, b, rim).max() <= r
    assert r == pytest.approx(0.04, abs=1e-8) and np.linalg.norm(b - a) == pytest.approx(0.3)


def test_a_long_hull_gets_a_long_thin_capsule():
    """The fit follows the shape: a 40 cm rod of 2 cm thickness is not bounded by one 20 cm sphere."""
    rng = np.random.default_rng(1)
    rod = np.column_stack([rng.uniform(-0.2, 0.2, 300), rng.uniform(-0.01, 0.01, (300, 2))])
    a, b, r = bounding_capsule(coal.Convex.convexHull(list(rod), False, None))
    assert r < 0.02 and np.linalg.norm(b - a) > 0.35


def test_bounds_never_exceed_coal_distances(every_robot):
    """Over random states of every arm, no pair's capsule bound is above coal's distance of the hulls."""
    kin = Kinematics(every_robot.model)
    culled = CulledPairDistance(every_robot.collision_model, every_robot.self_collision_pairs)
    every = GeometryPairDistance(every_robot.collision_model, every_robot.self_collision_pairs)
    culled.bind(kin)
    every.bind(kin)
    for q, v in _states(every_robot, 40, seed=0):
        kin.compute(q, v)
        culled.compute(kin)
        every.compute(kin)
        distances = np.array([r.min_distance for r in every.geometry_data.distanceResults])
        assert np.all(culled.bounds <= distances + 1e-9)


def _agree(culled, got, reference, want):
    """Same pairs, distances within 1e-8 m, normals, ``n . (w_b - w_a) = x``; ``J`` and ``Jdot v`` equal
    where the witness points are coal's (they are not unique on parallel faces).

    Returns the largest distance error [m].
    """
    np.testing.assert_array_equal(culled.pairs, reference.pairs)
    if not len(culled.pairs):
        return 0.0
    np.testing.assert_allclose(got.x, want.x, rtol=0, atol=1e-8)
    results = reference.geometry_data.distanceResults
    chosen = [results[k] for k in reference.pairs.tolist()]
    theirs = np.array([[r.getNearestPoint1(), r.getNearestPoint2(), r.normal] for r in chosen])
    ours = culled.witnesses
    gap = np.einsum("ai,ai->a", ours[:, 2], ours[:, 1] - ours[:, 0])
    np.testing.assert_allclose(gap, got.x[:, 0], rtol=0, atol=1e-12)
    separated = want.x[:, 0] > 1e-6  # coal's normal at its 1e-9 m tolerance: to ~1e-6 at millimetres
    np.testing.assert_allclose(ours[separated, 2], theirs[separated, 2], atol=1e-5)
    same = np.abs(ours - theirs).max(axis=(1, 2)) < 1e-9
    np.testing.assert_allclose(got.J[same], want.J[same], rtol=0, atol=1e-7)
    np.testing.assert_allclose(got.Jdv[same], want.Jdv[same], rtol=0, atol=1e-7)
    np.testing.assert_allclose(got.xd[same], want.xd[same], rtol=0, atol=1e-7)
    return float(np.abs(got.x - want.x).max())


def test_same_tasks_as_coal_on_every_pair(every_robot):
    """From the same (cold) start: coal's pairs, distances to 1e-8 m, and the same minimum."""
    active = 0
    for q, v in _states(every_robot, 25, seed=1):
        kin, culled, reference = _maps(every_robot)
        kin.compute(q, v)
        got, want = culled.compute(kin), reference.compute(kin)
        _agree(culled, got, reference, want)
        assert culled.min_distance == pytest.approx(reference.min_distance, abs=1e-8)
        assert set(culled.pairs.tolist()) <= set(culled.candidates.tolist())
        active += len(culled.pairs) > 0
    assert active > 0  # the check saw tasks, not only empty states


@pytest.mark.parametrize("which", ["panda", "ur5_path_robot"])
def test_compiled_narrow_phase_near_self_contact(which, request):
    """Seeded states with pairs within the cutoff, one map stepped through them: coal's tasks every step;
    the polytope pairs measured by the compiled GJK, overlapping ones by the compiled EPA; no separated
    polytope pair goes to coal."""
    robot = request.getfixturevalue(which)
    kin, culled, reference = _maps(robot)
    compiled = overlaps = 0
    for q, v in _states(robot, 150, seed=7):
        kin.compute(q, v)
        got, want = culled.compute(kin), reference.compute(kin)
        _agree(culled, got, reference, want)
        count = len(culled.candidates)
        left = culled._index[1, :count].astype(bool)
        polytopes = culled.hulls.count[culled._first[culled.candidates]] > 0
        polytopes &= culled.hulls.count[culled._second[culled.candidates]] > 0
        results = reference.geometry_data.distanceResults
        distances = np.array([results[k].min_distance for k in culled.candidates.tolist()])
        assert not np.any(left[polytopes & (distances > 1e-6)])  # separated polytopes: compiled GJK
        compiled += int(np.sum(polytopes & ~left & (distances < CUTOFF)))
        overlaps += int(np.sum(polytopes & ~left & (distances < -1e-6)))
    assert compiled > 20 and overlaps > 0


def test_overlapping_pair_is_measured_by_epa(panda):
    """Two links pushed into each other: the compiled EPA's penetration depth (negative), coal's to 1e-9 m,
    with coal's normal and terms."""
    kin, culled, reference = _maps(panda)
    for q, v in _states(panda, 300, seed=8):
        kin.compute(q, v)
        got, want = culled.compute(kin), reference.compute(kin)
        if len(culled.pairs) and want.x.min() < -1e-3:
            break
    else:
        pytest.fail("no random state with overlapping links")
    inside = want.x[:, 0] < 0.0
    left = culled._index[1, : len(culled.candidates)]
    assert not np.any(left[np.isin(culled.candidates, culled.pairs[inside])])
    np.testing.assert_allclose(got.x[inside], want.x[inside], rtol=0, atol=1e-9)
    theirs = reference.geometry_data.distanceResults
    normals = np.array([theirs[k].normal for k in reference.pairs[inside].tolist()])
    np.testing.assert_allclose(culled.witnesses[inside, 2], normals, atol=1e-6)
    _agree(culled, got, reference, want)


def test_far_states_skip_coal_and_still_know_the_minimum(panda):
    """At home no pair is a candidate; ``min_distance`` is then computed on demand, exactly."""
    kin, culled, reference = _maps(panda)
    kin.compute(panda.home, np.zeros(panda.nv))
    assert culled.compute(kin).count == 0 and culled.candidates.size == 0
    reference.compute(kin)
    assert CUTOFF < culled.min_bound <= culled.min_distance == reference.min_distance


def test_reading_the_minimum_does_not_change_the_next_step(panda):
    """``min_distance`` runs coal on its own data: the next step's tasks are the same whether it was read."""
    states = _states(panda, 30, seed=2)
    runs = []
    for read in (False, True):
        kin, culled, _ = _maps(panda)
        out = []
        for q, v in states:
            kin.compute(q, v)
            out.append([a.copy() for a in culled.compute(kin)])
            if read:
                culled.min_distance  # noqa: B018
        runs.append(out)
    for a, b in zip(*runs, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


def _active_state(robot, seed):
    for q, v in _states(robot, 200, seed):
        kin, culled, _ = _maps(robot)
        kin.compute(q, v)
        state = culled.compute(kin)
        if np.any(state.x[:, 0] > 1e-3):
            return q, v
    pytest.fail("no random state with a pair inside the cutoff")


@pytest.mark.parametrize("seed", range(2))
def test_jacobian_by_finite_differences(path_robot, seed):  # noqa: F811
    """``J`` is the derivative of the distances (separated pairs; robots loaded by URDF path)."""
    q, v = _active_state(path_robot, seed)
    kin, culled, _ = _maps(path_robot)

    def distances(qq):
        kin.compute(qq, v)
        state = culled.compute(kin)
        return dict(zip(culled.pairs.tolist(), state.x[:, 0].tolist(), strict=True))

    kin.compute(q, v)
    state = culled.compute(kin)
    pairs, x, J = culled.pairs.copy(), state.x[:, 0].copy(), state.J[:, 0, :].copy()
    objects = path_robot.collision_model.geometryObjects
    round_shapes = (coal.Cylinder, coal.Sphere, coal.Capsule)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        dq = rng.normal(size=path_robot.nv)
        dq /= np.linalg.norm(dq)
        for i, k in enumerate(pairs.tolist()):
            if x[i] <= 1e-3:
                continue
            pair = culled.geometry_model.collisionPairs[k]
            round_pair = isinstance(objects[pair.first].geometry, round_shapes) or isinstance(
                objects[pair.second].geometry, round_shapes
            )
            step = 1e-4 if round_pair else H  # GJK on round shapes is accurate to its tolerance only
            plus, minus = distances(q + step * dq), distances(q - step * dq)
            if k in plus and k in minus:
                fd = (plus[k] - minus[k]) / (2 * step)
                assert fd == pytest.approx(J[i] @ dq, abs=1e-5 if round_pair else 1e-6)


@pytest.mark.parametrize("seed", range(2))
def test_curvature_is_the_material_point_term(path_robot, seed):  # noqa: F811
    """``Jdot v`` is ``n^T (a_b - a_a)`` for the witness points moving with their links, by differences."""
    q, v = _active_state(path_robot, seed)
    kin, culled, _ = _maps(path_robot)
    kin.compute(q, v)
    state = culled.compute(kin)
    witnesses = culled.witnesses.copy()
    data, model = path_robot.model.createData(), path_robot.model
    for i, k in enumerate(culled.pairs.tolist()):
        wa, wb, normal = witnesses[i]
        pair = culled.geometry_model.collisionPairs[k]
        joints = [culled.geometry_model.geometryObjects[g].parentJoint for g in (pair.first, pair.second)]
        pin.forwardKinematics(model, data, q)
        local = [data.oMi[j].actInv(p) for j, p in zip(joints, (wa, wb), strict=True)]

        def velocities(t, joints=joints, local=local):
            qq = q + t * v
            pin.forwardKinematics(model, data, qq, v)
            out = []
            for j, p in zip(joints, local, strict=True):
                twist = pin.getVelocity(model, data, j, pin.LOCAL)
                out.append(data.oMi[j].rotation @ (twist.linear + np.cross(twist.angular, p)))
            return out

        (pa, pb), (ma, mb) = velocities(H), velocities(-H)
        accel_a, accel_b = (pa - ma) / (2 * H), (pb - mb) / (2 * H)
        assert state.Jdv[i, 0] == pytest.approx(normal @ (accel_b - accel_a), abs=1e-5)


def test_leaf_uses_the_culled_map_and_takes_the_reference_map(panda):
    """The default leaf and the leaf on the all-pairs map give the same acceleration (to the round-off of
    the distances, where the witness points are the same), state by state."""

    def flows():
        default = rmp.leaves.SelfCollisionAvoidance()
        explicit = rmp.leaves.SelfCollisionAvoidance(
            task_map=GeometryPairDistance(panda.collision_model, panda.self_collision_pairs, cutoff=CUTOFF)
        )
        return [rmp.Flow(panda, leaves=[leaf, rmp.leaves.Damping()]) for leaf in (default, explicit)]

    culled, every = flows()
    assert isinstance(culled.leaves[0].map, CulledPairDistance)
    assert isinstance(every.leaves[0].map, GeometryPairDistance)
    active = compared = 0
    for q, v in _states(panda, 40, seed=3):
        culled, every = flows()
        a, b = culled.step(q, v), every.step(q, v)
        ours, theirs = culled.leaves[0].map, every.leaves[0].map
        results = [theirs.geometry_data.distanceResults[k] for k in theirs.pairs.tolist()]
        unique = all(
            np.allclose(w[:2], [r.getNearestPoint1(), r.getNearestPoint2()], atol=1e-9)
            for w, r in zip(ours.witnesses, results, strict=True)
        )
        if unique:
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6)
            compared += 1
        closest = every.leaves[0].last_min_distance
        assert culled.leaves[0].last_min_distance == pytest.approx(closest, abs=1e-8)
        active += culled.leaves[0].last.task.count > 0
    assert active > 0 and compared > 0


def test_no_pairs_no_tasks(panda):
    kin = Kinematics(panda.model)
    empty = CulledPairDistance(panda.collision_model, [])
    empty.bind(kin)
    kin.compute(panda.home, np.zeros(panda.nv))
    assert empty.compute(kin).count == 0 and empty.min_distance == np.inf


def test_unknown_geometry_is_a_typed_error(panda):
    with pytest.raises(rmp.errors.InvalidGain, match="valid geometries"):
        CulledPairDistance(panda.collision_model, [("panda_link0_0", "nope")])


def _numpy_pair_state(kin, witnesses, active, x, joint_a, joint_b):
    """The task terms in numpy (point terms, differences, ``einsum``): the compiled terms' reference."""
    wa, wb, n = witnesses[:, 0], witnesses[:, 1], witnesses[:, 2]
    p_dot, J, jdv = kin.point_terms(
        np.concatenate([joint_a[active], joint_b[active]]), np.concatenate([wa, wb])
    )
    A = active.size
    J_x = np.einsum("ai,ain->an", n, J[A:] - J[:A])
    xd = np.einsum("ai,ai->a", n, p_dot[A:] - p_dot[:A])
    c = np.einsum("ai,ai->a", n, jdv[A:] - jdv[:A])
    return x[:, None], xd[:, None], J_x[:, None, :], c[:, None]


def test_compiled_pair_terms_are_the_numpy_terms(every_robot):
    """The pairs' task terms equal the numpy form bit for bit (the same sums in the same order)."""
    active = 0
    for q, v in _states(every_robot, 25, seed=2):
        kin, culled, reference = _maps(every_robot, cutoff=0.2)
        kin.compute(q, v)
        got = culled.compute(kin)
        if not len(culled.pairs):
            continue
        want = _numpy_pair_state(
            kin, culled.witnesses, culled.pairs, got.x[:, 0].copy(), culled._joint_a, culled._joint_b
        )
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a, b)
        active += 1
    assert active > 0


@pytest.mark.parametrize("which", ["panda", "ur5_path_robot"])
def test_chain_jacobian_by_the_node_check(which, request):
    """``rmp.maps.check`` on a node over the culled map: the chained Jacobian of the compiled distances
    agrees with 5-point differences in ``q`` (1e-6) wherever it does for coal's map (at a few states the
    closest features change within the stencil: the error is then coal's too)."""
    robot = request.getfixturevalue(which)
    checked = 0
    for q, v in _states(robot, 200, seed=9):
        kin, culled, _ = _maps(robot)
        kin.compute(q, v)
        state = culled.compute(kin)
        if not state.count or state.x.min() < 1e-3:
            continue
        errors = []
        for task_map in (
            culled,
            GeometryPairDistance(robot.collision_model, robot.self_collision_pairs, CUTOFF),
        ):
            node = rmp.maps.Node(task_map, lambda x: x, lambda x: np.eye(1), name="pairs")
            errors.append(rmp.maps.check(node, q, v, robot=robot).chain_jacobian)
        ours, coals = errors
        if np.isnan(coals):  # a pair crossed the cutoff within the stencil
            continue
        assert ours < max(1e-6, 1.001 * coals), (ours, coals)
        checked += ours < 1e-6
        if checked == 4:
            break
    assert checked > 0
