"""The barycenter's direct LAPACK calls give numpy's results bit for bit; the definiteness probe agrees."""

import warnings

import numpy as np
import pytest

import rmp
from rmp.centroids.inputs import _metric_factors
from rmp.centroids.lapack import cholesky, cholesky_factor, definiteness, eigh, solve
from rmp.errors import InvalidGain, SingularError
from rmp.resolvers.base import Problem
from rmp.resolvers.wasserstein import _mean


def spd(rng, m, rank=None):
    B = rng.normal(size=(m, m if rank is None else rank))
    return B @ B.T


def numpy_factors(M):
    """The factors as numpy's public functions make them (the reference)."""
    try:
        return np.linalg.cholesky(M).transpose(0, 2, 1)
    except np.linalg.LinAlgError:
        lam, V = np.linalg.eigh(M)
        return np.sqrt(np.clip(lam, 0.0, None))[:, :, None] * V.transpose(0, 2, 1)


def same_bits(a, b):
    return (
        a.shape == b.shape and a.strides == b.strides and np.array_equal(a.view(np.int64), b.view(np.int64))
    )


@pytest.mark.parametrize("m", [1, 3, 7])
def test_direct_calls_are_numpys(m):
    rng = np.random.default_rng(m)
    for _ in range(20):
        A = spd(rng, m) + 1e-3 * np.eye(m)
        b = rng.normal(size=m)
        L = np.linalg.cholesky(A)
        assert same_bits(cholesky(A), L)
        assert same_bits(solve(L.T, solve(L, b)), np.linalg.solve(L.T, np.linalg.solve(L, b)))
        lam, V = eigh(A)
        lam_np, V_np = np.linalg.eigh(A)
        assert same_bits(lam, lam_np) and same_bits(V, V_np)


def test_definiteness_probe_agrees_with_numpy():
    """Where the probe is sure it is right, and the factor is numpy's, or ``None`` exactly where numpy raises.

    On finite symmetric matrices (the inputs are checked finite before any factorization); the rank-one
    metrics are the borderline case whose last pivot is round-off, where implementations disagree.
    """
    rng = np.random.default_rng(0)
    cases = [np.zeros((3, 3)), np.diag([1.0, 0.0, 2.0]), np.diag([1.0, -1e-9, 2.0]), -np.eye(3)]
    cases += [spd(rng, 3) for _ in range(20)]
    cases += [3.0 * spd(rng, 3, rank=1) for _ in range(20)]
    cases += [spd(rng, 3, rank=1) + np.diag([0, 0, -1.0]) for _ in range(5)]
    cases += [np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])]  # indefinite, positive diagonal
    sure = {1: 0, -1: 0, 0: 0}
    for M in cases:
        try:
            reference = np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            reference = None
        status = definiteness(M[None])
        sure[status] += 1
        if status:
            assert (status > 0) == (reference is not None), M
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # never a floating-point warning
            factor = cholesky_factor(M)
        assert (factor is None) == (reference is None)
        if factor is not None:
            assert same_bits(factor, reference)
    assert sure[1] >= 20 and sure[-1] >= 3 and sure[0] >= 20  # every branch was taken
    stack = np.stack([spd(rng, 3), -np.eye(3)])
    assert definiteness(stack) == -1 and definiteness(stack[:1]) == 1 and cholesky_factor(stack) is None


def test_metric_factors_match_numpy_in_value_and_layout():
    rng = np.random.default_rng(1)
    definite = np.stack([spd(rng, 4) + np.eye(4) for _ in range(3)])
    n = rng.normal(size=4)
    mixed = definite.copy()
    mixed[1] = 3.0 * np.outer(n, n)  # rank one, as a detour leaf far from its obstacle
    mixed[2, 2:, :] = mixed[2, :, 2:] = 0.0  # a padded leaf with a zero block
    for M in (definite, mixed):
        R = _metric_factors(M)
        assert same_bits(R, numpy_factors(M))
        np.testing.assert_allclose(R.transpose(0, 2, 1) @ R, M, atol=1e-9)


def test_indefinite_metric_is_named():
    M = np.stack([np.eye(3), np.diag([1.0, -1.0, 1.0])])
    with pytest.raises(InvalidGain, match=r"metrics\[1\] must be positive semi-definite"):
        _metric_factors(M)


def test_mean_is_numpys():
    X = np.random.default_rng(2).normal(size=(32, 7)) * 1e3
    assert same_bits(_mean(X), X.mean(axis=0))
    assert same_bits(_mean(X[[3, 7, 9]]), X[[3, 7, 9]].mean(axis=0))


def test_singular_deterministic_metric_still_raises(panda):
    """Without damping or a c-space leaf the deterministic leaves leave joint directions free."""
    leaf = rmp.leaves.Noisy(rmp.leaves.Target(panda.ee_frame, [0.5, 0.2, 0.4]), 1.0)
    flow = rmp.Flow(panda, resolver=rmp.Wasserstein(n_samples=8, ridge=1e-300), leaves=[leaf])
    problem = flow.pullback(panda.home, np.zeros(panda.nv))
    problem = Problem(problem.f, 0.0 * problem.M, problem.q, problem.v, problem.leaves)
    with pytest.raises(SingularError, match="add a Damping leaf"):
        flow.resolver.resolve(problem)
