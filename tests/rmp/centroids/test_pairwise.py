"""The exact two-leaf barycenter (pairwise assignment) against brute force, the descent and POT."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rmp.centroids import wasserstein_barycenter
from rmp.centroids.wasserstein import barycenter_objective
from rmp.errors import InvalidGain


def spd(rng: np.random.Generator, m: int) -> np.ndarray:
    B = rng.normal(size=(m, m))
    return B @ B.T + 0.1 * np.eye(m)


def least_squares(maps, metrics, weights, offsets, targets, ridge) -> np.ndarray:
    """argmin_x sum_i w_i |J_i x + c_i - y_i|^2_M_i + ridge |x|^2, solved directly."""
    n = maps[0].shape[1]
    A = ridge * np.eye(n)
    b = np.zeros(n)
    for J, M, w, c, y in zip(maps, metrics, weights, offsets, targets, strict=True):
        A += w * J.T @ M @ J
        b += w * J.T @ M @ (y - c)
    return np.linalg.solve(A, b)


def objective_of_pairing(problem, rows, cols, ridge) -> float:
    """F of the support made of the least-squares points of pairs (rows[k] of leaf 0, cols[k] of leaf 1)."""
    samples, maps, metrics, weights, offsets = (
        problem[k] for k in ("samples", "maps", "metrics", "weights", "offsets")
    )
    K = len(rows)
    total = 0.0
    for k in range(K):
        targets = [samples[0][rows[k]], samples[1][cols[k]], *[y[0] for y in samples[2:]]]
        x = least_squares(maps, metrics, weights, offsets, targets, ridge)
        total += ridge * x @ x
        for J, M, w, c, y in zip(maps, metrics, weights, offsets, targets, strict=True):
            d = J @ x + c - y
            total += w * d @ M @ d
    return total / K


def brute_force(problem, K: int, ridge: float) -> float:
    """Global minimum: every balanced pairing (leaf 0 fixed to k mod K_0, every order of leaf 1's tiling)."""
    K0, K1 = len(problem["samples"][0]), len(problem["samples"][1])
    rows = np.arange(K) % K0
    tiled = np.arange(K) % K1
    return min(
        objective_of_pairing(problem, rows, tiled[list(p)], ridge) for p in itertools.permutations(range(K))
    )


def random_problem(seed: int, K0: int, K1: int, diracs: int, n: int = 3, dirac_maps: bool = True):
    rng = np.random.default_rng(seed)
    dims = [int(rng.integers(1, 4)) for _ in range(2 + diracs)]
    sizes = [K0, K1] + [1] * diracs
    problem = {
        "samples": [rng.normal(size=(k, m)) * rng.uniform(0.5, 3) for k, m in zip(sizes, dims, strict=True)],
        "maps": [rng.normal(size=(m, n)) for m in dims],
        "metrics": [spd(rng, m) for m in dims],
        "weights": rng.uniform(0.2, 3.0, size=len(dims)),
        "offsets": [rng.normal(size=m) for m in dims],
    }
    if dirac_maps:  # one full-rank Dirac keeps A invertible without ridge
        problem["samples"].append(rng.normal(size=(1, n)))
        problem["maps"].append(rng.normal(size=(n, n)))
        problem["metrics"].append(spd(rng, n))
        problem["weights"] = np.append(problem["weights"], 0.5)
        problem["offsets"].append(rng.normal(size=n))
    return problem


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    diracs=st.integers(0, 2),
    ridge=st.sampled_from([0.0, 0.3]),
    sizes=st.sampled_from([(4, 4), (2, 4), (4, 2), (2, 2)]),
)
def test_two_leaves_are_exact_against_brute_force(seed, diracs, ridge, sizes):
    """Random maps, metrics, offsets, weights, Diracs and ridge: the global optimum over all pairings."""
    K = 4
    problem = random_problem(seed, *sizes, diracs)
    support, info = wasserstein_barycenter(**problem, n_support=K, ridge=ridge, rng=0)
    best = brute_force(problem, K, ridge)
    np.testing.assert_allclose(info.objective, best, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(barycenter_objective(support, **problem, ridge=ridge), best, rtol=1e-9)
    assert info.iterations == 0 and info.converged


@pytest.mark.parametrize("seed", range(3))
def test_exact_solution_is_a_fixed_point_of_the_descent(seed):
    problem = random_problem(seed, 8, 8, 1)
    support, info = wasserstein_barycenter(**problem, n_support=8)
    again, info2 = wasserstein_barycenter(**problem, n_support=8, init=support, method="descent")
    assert info2.objective >= info.objective * (1 - 1e-12)
    np.testing.assert_allclose(again, support, rtol=0, atol=1e-9)


def test_exact_beats_or_ties_the_descent_on_random_problems():
    """The descent with 20 restarts stops at local optima; the exact solution is never above any of them."""
    gaps = []
    for seed in range(30):
        problem = random_problem(100 + seed, 16, 16, 1)
        _, exact = wasserstein_barycenter(**problem, n_support=16)
        _, descent = wasserstein_barycenter(**problem, n_support=16, rng=seed, restarts=20, method="descent")
        assert exact.objective <= descent.objective * (1 + 1e-12)
        gaps.append(descent.objective / exact.objective - 1.0)
    assert max(gaps) > 1e-6  # the descent does get stuck on some of them: the comparison means something


@pytest.mark.parametrize("seed", range(12))
def test_three_leaves_never_worse_than_the_descent(seed):
    rng = np.random.default_rng(seed)
    problem = random_problem(200 + seed, 8, 8, 1)
    problem["samples"].append(rng.normal(size=(8, 2)) * 2.0)
    problem["maps"].append(rng.normal(size=(2, 3)))
    problem["metrics"].append(spd(rng, 2))
    problem["weights"] = np.append(problem["weights"], 1.5)
    problem["offsets"].append(rng.normal(size=2))
    _, auto = wasserstein_barycenter(**problem, n_support=8, rng=seed, restarts=3)
    _, descent = wasserstein_barycenter(**problem, n_support=8, rng=seed, restarts=3, method="descent")
    assert auto.objective <= descent.objective
    assert auto.restart >= 0


def test_unknown_method_lists_the_valid_ones():
    problem = random_problem(0, 4, 4, 0)
    with pytest.raises(InvalidGain, match="auto, descent"):
        wasserstein_barycenter(**problem, n_support=4, method="exact")


@pytest.mark.parametrize("seed", range(10))
def test_textbook_case_never_worse_than_pot(seed):
    """Identity maps and metrics: ours (exact) <= POT's free_support_barycenter, scored by one objective."""
    import ot  # a test dependency (the test extra)

    rng = np.random.default_rng(seed)
    K, d = 12, 2
    measures = [rng.normal(size=(K, d)) + 3.0 * rng.normal(size=d) for _ in range(2)]
    lam = rng.dirichlet([1.0, 1.0])
    eye = [np.eye(d), np.eye(d)]
    uniform = [np.full(K, 1.0 / K)] * 2
    pot = ot.lp.free_support_barycenter(measures, uniform, rng.normal(size=(K, d)), weights=lam)
    ours, info = wasserstein_barycenter(measures, eye, eye, weights=lam, n_support=K)
    f_pot = barycenter_objective(pot, measures, eye, eye, weights=lam)
    f_ours = barycenter_objective(ours, measures, eye, eye, weights=lam)
    np.testing.assert_allclose(f_ours, info.objective, rtol=1e-12)
    assert f_ours <= f_pot * (1 + 1e-12)
