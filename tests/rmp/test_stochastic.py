"""Stochastic leaves (Noisy, Detour), the Sampled baseline, and the Wasserstein resolver inside a flow."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from rmp.distributions import Gaussian, Samples
from rmp.errors import InvalidGain, ShapeError

WALL = rmp.Box([0.50, 0.0, 0.40], [0.015, 0.12, 0.20])
BEHIND = np.array([0.65, 0.0, 0.40])


def flow_with(robot, resolver, *stochastic, obstacles=(WALL,), target=BEHIND):
    leaves = [
        rmp.leaves.Target(robot.ee_frame, target),
        *stochastic,
        rmp.leaves.JointLimits(),
        rmp.leaves.CSpaceTarget(),
        rmp.leaves.Damping(),
        rmp.leaves.CollisionAvoidance(list(obstacles)),
    ]
    return rmp.Flow(robot, resolver=resolver, leaves=leaves)


def test_stochastic_leaf_is_its_mean_to_the_deterministic_resolver(panda):
    target = [0.4, 0.2, 0.5]
    plain = rmp.Flow(panda, leaves=[rmp.leaves.Target(panda.ee_frame, target), rmp.leaves.Damping()])
    noisy = rmp.Flow(
        panda, leaves=[rmp.leaves.Noisy(rmp.leaves.Target(panda.ee_frame, target), 0.5), rmp.leaves.Damping()]
    )
    q, v = panda.home, np.full(panda.nv, 0.1)
    np.testing.assert_allclose(noisy.step(q, v), plain.step(q, v), rtol=1e-12)
    terms = noisy.leaves[0].last
    assert isinstance(terms.distribution, Gaussian)
    np.testing.assert_allclose(terms.distribution.covariance, 0.25 * np.eye(3))


def test_wasserstein_mean_output_equals_deterministic_resolve_of_the_sample_means(panda):
    """With permutation plans the support mean is the deterministic resolve of the sample means.

    See DESIGN §5.
    """
    q, v = panda.home, np.full(panda.nv, 0.05)
    resolver = rmp.Wasserstein(n_samples=16, output="mean", seed=3, ridge=1e-9)
    noisy = rmp.leaves.Noisy(rmp.leaves.Target(panda.ee_frame, [0.4, 0.2, 0.5]), 2.0)
    flow = rmp.Flow(panda, resolver=resolver, leaves=[noisy, rmp.leaves.Damping(), rmp.leaves.JointLimits()])
    qdd = flow.step(q, v)
    # the same samples the resolver drew, as the deterministic target of that leaf
    drawn = resolver.support  # (K, n)
    assert drawn.shape == (16, panda.nv)
    terms = noisy.last
    rng = np.random.default_rng(3)
    samples = terms.distribution.draw(16, rng).y
    problem = flow.pullback(q, v)
    J, M, c = terms.task.J[0], terms.M[0], terms.task.Jdv[0]
    f = problem.f + J.T @ M @ (samples.mean(axis=0) - terms.a[0])
    A = problem.M + 1e-9 * np.eye(panda.nv)
    np.testing.assert_allclose(qdd, np.linalg.solve(A, f), rtol=1e-6, atol=1e-8)
    del c


def test_wasserstein_without_stochastic_leaves_is_deterministic(panda):
    q, v = panda.home + 0.1, np.full(panda.nv, 0.2)
    a = flow_with(panda, rmp.Deterministic()).step(q, v)
    b = flow_with(panda, rmp.Wasserstein()).step(q, v)
    np.testing.assert_allclose(a, b, rtol=1e-12)


def test_detour_proposes_two_modes_and_switches_off_when_the_way_is_free(panda):
    detour = rmp.leaves.Detour(panda.ee_frame, BEHIND, [WALL])
    flow = flow_with(panda, rmp.Deterministic(), detour)
    q = panda.home.copy()
    # walk toward the wall until the detour is active
    v = np.zeros(panda.nv)
    for _ in range(600):
        qdd = flow.step(q, v)
        v += qdd * 1e-3
        q += v * 1e-3
        if detour.last.distribution is not None:
            break
    dist = detour.last.distribution
    assert isinstance(dist, Samples) and set(np.unique(dist.labels)) == {0, 1}
    t_axis = detour.last.M[0] / np.trace(detour.last.M[0])  # t t^T
    along = dist.y @ np.linalg.eigh(t_axis)[1][:, -1]
    assert (along[dist.labels == 0] * along[dist.labels == 1].mean() < 0).all()  # opposite sides
    free = rmp.leaves.Detour(panda.ee_frame, BEHIND, [rmp.Sphere([2.0, 2.0, 2.0], 0.1)])
    flow_with(panda, rmp.Deterministic(), free).step(panda.home, np.zeros(panda.nv))
    assert free.last.task.count == 0


def test_detour_parameters_are_validated():
    with pytest.raises(InvalidGain, match="side"):
        rmp.leaves.Detour("panda_hand_tcp", BEHIND, [WALL], side=2)
    with pytest.raises(ShapeError):
        rmp.leaves.Detour("panda_hand_tcp", [0.1, 0.2], [WALL])


def escape(robot, resolver, detour_params, seconds=4.0):
    """Integrate at 1 kHz; return (reached the target within 1 cm, minimum clearance)."""
    detour = (
        rmp.leaves.Detour(robot.ee_frame, BEHIND, [WALL], **detour_params)
        if detour_params is not None
        else None
    )
    flow = flow_with(robot, resolver, *([detour] if detour else []))
    q, v, lowest = robot.home.copy(), np.zeros(robot.nv), np.inf
    for _ in range(int(seconds * 1000)):
        qdd = flow.step(q, v)
        v += qdd * 1e-3
        q += v * 1e-3
        lowest = min(lowest, flow.leaves[-1].last_min_distance)
        if np.linalg.norm(flow.leaves[0].last.task.x[0] - BEHIND) < 0.01:
            return True, lowest
    return False, lowest


@pytest.mark.slow
def test_symmetric_trap_deterministic_and_mean_stall_but_mode_escapes(panda):
    reached, _ = escape(panda, rmp.Deterministic(), None)
    assert not reached
    reached, _ = escape(panda, rmp.Wasserstein(output="mean", seed=0), {})
    assert not reached
    for seed in (0, 1):
        reached, clearance = escape(panda, rmp.Wasserstein(output="mode", seed=seed), {"seed": seed})
        assert reached and clearance > 0.0


def test_wasserstein_runs_are_reproducible(panda):
    def run(seed):
        detour = rmp.leaves.Detour(panda.ee_frame, BEHIND, [WALL], seed=seed)
        flow = flow_with(panda, rmp.Wasserstein(seed=seed), detour)
        q, v, out = panda.home.copy(), np.zeros(panda.nv), []
        for _ in range(300):
            qdd = flow.step(q, v)
            v += qdd * 1e-3
            q += v * 1e-3
            out.append(qdd)
        return np.array(out)

    np.testing.assert_array_equal(run(4), run(4))


def test_mode_output_keeps_its_mode(panda):
    """Once a mode is chosen, the resolver keeps it while the detour proposes both sides."""
    detour = rmp.leaves.Detour(panda.ee_frame, BEHIND, [WALL], seed=2)
    resolver = rmp.Wasserstein(output="mode", seed=2)
    flow = flow_with(panda, resolver, detour)
    q, v, modes = panda.home.copy(), np.zeros(panda.nv), []
    for _ in range(800):
        qdd = flow.step(q, v)
        v += qdd * 1e-3
        q += v * 1e-3
        if resolver.mode is not None and len(detour.open_sides) == 2:
            modes.append(resolver.mode)
    assert modes and len(set(modes)) == 1


def test_sampled_resolver_draws_one_sample_per_stochastic_leaf(panda):
    q, v = panda.home, np.zeros(panda.nv)
    noisy = rmp.leaves.Noisy(rmp.leaves.Target(panda.ee_frame, [0.4, 0.2, 0.5]), 1.0)
    flow = rmp.Flow(panda, resolver=rmp.Sampled(seed=0), leaves=[noisy, rmp.leaves.Damping()])
    commands = np.array([flow.step(q, v) for _ in range(200)])
    mean = rmp.Flow(panda, leaves=[rmp.leaves.Target(panda.ee_frame, [0.4, 0.2, 0.5]), rmp.leaves.Damping()])
    assert commands.std(axis=0).max() > 0  # noisy
    # the average command approaches the deterministic one (the map from sample to command is affine)
    np.testing.assert_allclose(commands.mean(axis=0), mean.step(q, v), rtol=0.2, atol=2.0)


def test_wasserstein_resolver_fast_path_equals_the_public_barycenter(panda, monkeypatch):
    """The resolver calls the unchecked barycenter entry; the public, validating one gives the same bits."""
    import rmp.resolvers.wasserstein as module
    from rmp.centroids import wasserstein_barycenter

    def run(seed):
        leaves = [
            rmp.leaves.Noisy(rmp.leaves.Target(panda.ee_frame, [0.5, 0.2, 0.4]), 1.0),
            rmp.leaves.Noisy(rmp.leaves.Target("panda_link6", [0.4, 0.1, 0.5], max_metric_scalar=100.0), 1.0),
            rmp.leaves.Detour(panda.ee_frame, BEHIND, [WALL], seed=seed),
            rmp.leaves.JointLimits(),
            rmp.leaves.Damping(),
        ]
        flow = rmp.Flow(panda, resolver=rmp.Wasserstein(n_samples=16, seed=seed), leaves=leaves)
        rng = np.random.default_rng(seed)
        return np.array(
            [
                flow.step(panda.home + rng.uniform(-0.3, 0.3, panda.nv), rng.uniform(-0.5, 0.5, panda.nv))
                for _ in range(40)
            ]
        )

    fast = run(3)

    def public(samples, maps, metrics, weights, offsets, n_support, rng, restarts=1, max_iter=50, **options):
        return wasserstein_barycenter(
            samples,
            maps,
            metrics,
            weights=weights,
            offsets=offsets,
            n_support=n_support,
            rng=rng,
            restarts=restarts,
            max_iter=max_iter,
            **options,
        )

    monkeypatch.setattr(module, "barycenter_trusted", public)
    np.testing.assert_array_equal(run(3), fast)
