"""Tests of the generalized free-support Wasserstein barycenter.

Oracles: the deterministic resolve (means, Diracs), the 1-D quantile closed form, the Gaussian closed form,
an independent textbook Cuturi-Doucet loop, brute force over permutations, and an independent LP for the
transport values.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

import rmp.centroids.problem as barycenter_problem
import rmp.centroids.transport as transport
from rmp.centroids.assignment import assignment_kernel, has_repeated_lines, linear_assignment
from rmp.centroids.wasserstein import (
    BarycenterInfo,
    barycenter_objective,
    barycenter_trusted,
    wasserstein_barycenter,
)
from rmp.errors import InvalidGain, NonFiniteError, ShapeError, SingularError

# ----------------------------------------------------------------------------------------------------
# helpers (independent of the module under test)


def spd(rng: np.random.Generator, m: int, floor: float = 0.2) -> np.ndarray:
    B = rng.normal(size=(m, m))
    return B @ B.T + floor * np.eye(m)


def resolve(maps, metrics, weights, offsets, targets) -> np.ndarray:
    """Deterministic RMP resolve A^-1 sum_i w_i J_i^T M_i (t_i - c_i), by a plain dense solve."""
    A = sum(w * J.T @ M @ J for J, M, w in zip(maps, metrics, weights, strict=True))
    b = sum(
        w * J.T @ M @ (t - c) for J, M, w, c, t in zip(maps, metrics, weights, offsets, targets, strict=True)
    )
    return np.linalg.solve(A, b)


def make_problem(
    seed: int, n: int = 7, K: int = 16, sizes=(16, 16, 1, 1, 1), m: int = 3, bimodal: bool = False
):
    rng = np.random.default_rng(seed)
    samples, maps, metrics, offsets = [], [], [], []
    for Ki in sizes:
        y = rng.normal(size=(Ki, m))
        if bimodal and Ki > 1:
            y[: Ki // 2, 0] += 3.0
            y[Ki // 2 :, 0] -= 3.0
        samples.append(y)
        maps.append(rng.normal(size=(m, n)))
        metrics.append(spd(rng, m))
        offsets.append(rng.normal(size=m))
    weights = rng.uniform(0.5, 2.0, size=len(sizes))
    return dict(samples=samples, maps=maps, metrics=metrics, weights=weights, offsets=offsets), K


def ot_value_lp(C: np.ndarray) -> float:
    """Exact W2^2 between uniform measures for costs C, by the transport LP (independent of the module)."""
    K, Ki = C.shape
    rows = np.kron(np.eye(K), np.ones((1, Ki)))
    cols = np.kron(np.ones((1, K)), np.eye(Ki))
    res = linprog(
        C.ravel(),
        A_eq=np.vstack([rows, cols]),
        b_eq=np.concatenate([np.full(K, 1 / K), np.full(Ki, 1 / Ki)]),
        bounds=(0, None),
        method="highs",
    )
    assert res.status == 0
    return float(res.fun), res.x.reshape(K, Ki)


def objective_lp(X, samples, maps, metrics, weights, offsets) -> float:
    total = 0.0
    for Y, J, M, w, c in zip(samples, maps, metrics, weights, offsets, strict=True):
        Z = X @ J.T + c
        D = Z[:, None, :] - Y[None, :, :]
        C = np.einsum("kja,ab,kjb->kj", D, M, D)
        total += w * ot_value_lp(C)[0]
    return total


# ----------------------------------------------------------------------------------------------------
# structure: means, monotonicity, convergence, Diracs


@pytest.mark.parametrize(
    ("sizes", "K", "force_lp"),
    [
        ((16, 16, 1, 1, 1), 16, False),  # permutation plans
        ((8, 16, 1, 1), 16, False),  # K_i divides K: samples replicated
        ((32, 16, 1, 1), 16, False),  # K divides K_i: support replicated, split plans
        ((12, 10, 1, 1), 8, False),  # general sizes, replicated to lcm
        ((12, 10, 1, 1), 8, True),  # general sizes, transport LP
    ],
)
def test_support_mean_is_resolve_of_sample_means(monkeypatch, sizes, K, force_lp):
    """After every support update the support mean is the resolve of the leaves' sample means.

    mean_k x_k = A^-1 sum_i w_i J_i^T M_i (mean_k ybar_ik - c_i), and mean_k ybar_ik = K sum_kj P_kj y_ij
    = mean_j y_ij for every plan with the exact marginals (permutation plans, replicated permutations and the
    integral LP vertices used here all have them). The random initialization is itself the resolve of
    balanced sample tuples, so it has the same mean when K_i divides K.
    """
    if force_lp:
        monkeypatch.setattr(transport, "REPLICATE_MAX", 1)
    problem, K = make_problem(3, K=K, sizes=sizes)
    expected = resolve(
        problem["maps"],
        problem["metrics"],
        problem["weights"],
        problem["offsets"],
        [y.mean(axis=0) for y in problem["samples"]],
    )
    seen = []
    support, info = wasserstein_barycenter(
        **problem,
        n_support=K,
        rng=1,
        callback=lambda it, X, F: seen.append((it, X)),
        method="descent",
    )
    assert len(seen) == info.iterations + 1 >= 2
    for it, X in seen:
        if it >= 1 or all(K % Ki == 0 for Ki in sizes):
            np.testing.assert_allclose(X.mean(axis=0), expected, rtol=0, atol=1e-10)
    np.testing.assert_allclose(support.mean(axis=0), expected, rtol=0, atol=1e-10)


@pytest.mark.parametrize("seed", range(4))
def test_objective_never_increases_and_converges(seed):
    problem, K = make_problem(seed, K=32, sizes=(32, 32, 1, 1, 1, 1, 1), bimodal=True)
    supports, reported = [], []
    support, info = wasserstein_barycenter(
        **problem,
        n_support=K,
        rng=seed,
        max_iter=50,
        callback=lambda it, X, F: (supports.append(X), reported.append(F)),
        method="descent",
    )
    exact = [barycenter_objective(X, **problem) for X in supports]
    assert np.all(np.diff(exact) <= 1e-12 * exact[0])
    np.testing.assert_allclose(exact, info.objective_history, rtol=1e-12)
    np.testing.assert_allclose(reported, info.objective_history, rtol=0, atol=0)
    assert info.converged and info.iterations < 25
    assert info.objective == info.objective_history[-1]
    np.testing.assert_allclose(barycenter_objective(support, **problem), info.objective, rtol=1e-12)
    np.testing.assert_array_equal(support, supports[-1])
    # converged means a fixed point: restarting from the result changes nothing
    again, info2 = wasserstein_barycenter(**problem, n_support=K, init=support, max_iter=50, method="descent")
    np.testing.assert_allclose(again, support, rtol=0, atol=1e-12)
    assert info2.iterations == 1 and info2.converged


def test_all_dirac_returns_deterministic_resolve():
    problem, K = make_problem(5, K=8, sizes=(1, 1, 1, 1))
    expected = resolve(
        problem["maps"],
        problem["metrics"],
        problem["weights"],
        problem["offsets"],
        [y[0] for y in problem["samples"]],
    )
    support, info = wasserstein_barycenter(**problem, n_support=K, rng=0)
    assert support.shape == (K, 7)
    assert np.all(support == support[0])
    np.testing.assert_allclose(support[0], expected, rtol=1e-12, atol=1e-12)
    assert info.iterations == 0 and info.converged
    np.testing.assert_allclose(info.objective, barycenter_objective(support, **problem), rtol=1e-12)
    assert all(a.shape == (K,) and not a.any() for a in info.assignments)


def test_max_iter_zero_returns_the_initialization():
    problem, K = make_problem(6)
    init = np.random.default_rng(0).normal(size=(K, 7))
    support, info = wasserstein_barycenter(**problem, n_support=K, init=init, max_iter=0, method="descent")
    np.testing.assert_array_equal(support, init)
    assert info.iterations == 0 and not info.converged
    np.testing.assert_allclose(info.objective, barycenter_objective(init, **problem), rtol=1e-12)


def test_restarts_keep_the_lowest_objective():
    problem, K = make_problem(7, K=16, bimodal=True)
    finals = []

    def record(it, X, F):
        if it == 0:
            finals.append(F)
        else:
            finals[-1] = F

    support, info = wasserstein_barycenter(
        **problem, n_support=K, rng=2, restarts=6, callback=record, method="descent"
    )
    assert len(finals) == 6
    assert info.objective == min(finals)
    assert info.restart == int(np.argmin(finals))
    one, info_one = wasserstein_barycenter(**problem, n_support=K, rng=2, restarts=1, method="descent")
    assert info.objective <= info_one.objective


def test_assignments_group_a_bimodal_leaf_into_modes():
    """A 1-D leaf with two modes (+3, -3) and a weak Dirac at 0: support points split by matched mode."""
    rng = np.random.default_rng(11)
    K = 16
    y = np.concatenate([3.0 + 0.1 * rng.normal(size=(K // 2, 1)), -3.0 + 0.1 * rng.normal(size=(K // 2, 1))])
    samples = [y, np.zeros((1, 1))]
    maps = [np.eye(1), np.eye(1)]
    metrics = [np.eye(1), 0.1 * np.eye(1)]
    support, info = wasserstein_barycenter(samples, maps, metrics, n_support=K, rng=0)
    matched = info.assignments[0]
    assert matched.shape == (K,) and matched.dtype.kind == "i"
    assert sorted(matched.tolist()) == list(range(K))  # a permutation
    upper = matched < K // 2
    assert upper.sum() == K // 2
    assert np.all(support[upper, 0] > 2.0) and np.all(support[~upper, 0] < -2.0)
    np.testing.assert_array_equal(info.assignments[1], np.zeros(K, dtype=int))
    # a split plan (K_i = 2K): argmax of the plan row still names a sample of the right mode
    y2 = np.concatenate([y, y + 0.05])
    order = np.r_[0 : K // 2, K : K + K // 2, K // 2 : K, K + K // 2 : 2 * K]
    support2, info2 = wasserstein_barycenter([y2[order], samples[1]], maps, metrics, n_support=K, rng=0)
    upper2 = info2.assignments[0] < K
    assert upper2.sum() == K // 2
    assert np.all(support2[upper2, 0] > 2.0) and np.all(support2[~upper2, 0] < -2.0)


# ----------------------------------------------------------------------------------------------------
# closed forms


def block_quantiles(y: np.ndarray, K: int, reverse: bool) -> np.ndarray:
    """K * integral of the quantile function of the uniform samples y over [k/K, (k+1)/K], k = 0..K-1."""
    q = np.sort(y)[::-1] if reverse else np.sort(y)
    L = K * len(y) // math.gcd(K, len(y))
    return np.repeat(q, L // len(y)).reshape(K, L // K).mean(axis=1)


@pytest.mark.parametrize(
    ("K", "sizes", "force_lp"),
    [
        (6, (6, 6, 6), False),
        (4, (4, 8, 12), False),
        (6, (3, 2, 6), False),
        (4, (6, 10, 5), False),
        (4, (6, 10, 5), True),
    ],
)
def test_one_dimensional_closed_form(monkeypatch, K, sizes, force_lp):
    """n = m_i = 1: the sorted support is sum_i w_i m_i j_i (Qbar_ik - c_i) / sum_i w_i m_i j_i^2.

    In 1-D the monotone (quantile) coupling is optimal for every leaf, so F(x) = const
    + (sum_i w_i m_i j_i^2) int_0^1 (x(t) - x*(t))^2 dt with x(t) the quantile function of nu and
    x*(t) = sum_i w_i m_i j_i (Q_i(t) - c_i) / sum_i w_i m_i j_i^2, where Q_i(t) is leaf i's quantile
    function, read backwards (Q_i(1 - t)) when j_i < 0. With K equal atoms the optimum averages x* over each
    interval [k/K, (k+1)/K]: Qbar_ik is that average of Q_i (the sorted samples when K_i = K).
    """
    if force_lp:
        monkeypatch.setattr(transport, "REPLICATE_MAX", 1)
    rng = np.random.default_rng(K + sum(sizes))
    j = np.array([1.5, -0.7, 0.4])
    mm = np.array([2.0, 0.5, 1.0])
    w = np.array([1.0, 2.0, 0.5])
    c = np.array([0.3, -1.0, 2.0])
    samples = [rng.normal(size=(Ki, 1)) * (i + 1) for i, Ki in enumerate(sizes)]
    support, info = wasserstein_barycenter(
        samples,
        [np.array([[ji]]) for ji in j],
        [np.array([[mi]]) for mi in mm],
        weights=w,
        offsets=[np.array([ci]) for ci in c],
        n_support=K,
        rng=0,
    )
    Qbar = [block_quantiles(y[:, 0], K, reverse=ji < 0) for y, ji in zip(samples, j, strict=True)]
    expected = sum(
        wi * mi * ji * (q - ci) for wi, mi, ji, q, ci in zip(w, mm, j, Qbar, c, strict=True)
    ) / np.sum(w * mm * j**2)
    np.testing.assert_allclose(np.sort(support[:, 0]), expected, rtol=0, atol=1e-12)
    assert info.converged


def bures_barycenter(covs, lam, iters: int = 500) -> np.ndarray:
    """Standard Bures barycenter: fixed point of S = sum_i lam_i (S^1/2 C_i S^1/2)^1/2 (Alvarez-Esteban)."""
    S = sum(lam_i * C for lam_i, C in zip(lam, covs, strict=True))
    for _ in range(iters):
        h = scipy.linalg.sqrtm(S).real
        hi = np.linalg.inv(h)
        T = sum(lam_i * scipy.linalg.sqrtm(h @ C @ h).real for lam_i, C in zip(lam, covs, strict=True))
        S_new = hi @ T @ T @ hi
        if np.abs(S_new - S).max() < 1e-14:
            break
        S = 0.5 * (S_new + S_new.T)
    return S


def generalized_gaussian_barycenter(maps, metrics, weights, offsets, means, covs):
    """Closed form of the generalized barycenter of Gaussian leaves N(m_i, S_i), for A invertible.

    Derivation (Delon, Gozlan and Saint-Dizier 2021, written out). Let W = sum_i w_i, lam_i = w_i / W and
    B_i = W A^-1/2 J_i^T M_i, with A = sum_i w_i J_i^T M_i J_i. For a tuple (y_i - c_i)_i,
        min_x sum_i w_i |J_i x + c_i - y_i|^2_M_i = sum_i w_i |y_i - c_i|^2_M_i - W |sum_i lam_i z_i|^2,
    with z_i = B_i (y_i - c_i) and the minimizer x = A^-1/2 sum_i lam_i z_i. The standard (Euclidean)
    barycenter of the measures nu_i = law(z_i) with weights lam_i has the multi-marginal cost
    sum_i lam_i |z_i|^2 - |sum_i lam_i z_i|^2. Both costs differ by separable terms, which are constant over
    couplings with fixed marginals, so both problems have the same optimal couplings; hence the generalized
    barycenter is A^-1/2 # (standard barycenter of the nu_i). For Gaussian leaves nu_i = N(B_i (m_i - c_i),
    B_i S_i B_i^T), and the standard barycenter is N(sum_i lam_i B_i (m_i - c_i), S') with S' the Bures
    barycenter. Therefore
        mean = A^-1 sum_i w_i J_i^T M_i (m_i - c_i),    covariance = A^-1/2 S' A^-1/2.
    The same follows from the first-order condition sum_i w_i J_i^T M_i^1/2 T_i M_i^1/2 J_i = A (T_i the
    Gaussian transport maps). The tests use square invertible maps, so every B_i S_i B_i^T is definite and
    the Bures fixed point is unique; with fewer task dimensions than joints the targets are singular and the
    statement needs more care, so that case is not tested here.
    """
    A = sum(w * J.T @ M @ J for J, M, w in zip(maps, metrics, weights, strict=True))
    Wt = float(np.sum(weights))
    lam = np.asarray(weights) / Wt
    Ah = np.linalg.inv(scipy.linalg.sqrtm(A).real)
    B = [Wt * Ah @ J.T @ M for J, M in zip(maps, metrics, strict=True)]
    mean = np.linalg.solve(
        A,
        sum(
            w * J.T @ M @ (m - c)
            for J, M, w, m, c in zip(maps, metrics, weights, means, offsets, strict=True)
        ),
    )
    S_prime = bures_barycenter([Bi @ S @ Bi.T for Bi, S in zip(B, covs, strict=True)], lam)
    return mean, Ah @ S_prime @ Ah


def exact_gaussian_samples(rng, K, mean, cov):
    """K samples whose empirical mean and (1/K) covariance equal mean and cov exactly."""
    Z = rng.normal(size=(K, len(mean)))
    Z -= Z.mean(axis=0)
    Z = Z @ np.linalg.inv(np.linalg.cholesky(Z.T @ Z / K)).T
    return mean + Z @ np.linalg.cholesky(cov).T


def gaussian_case():
    maps = [np.eye(2), np.eye(2), np.array([[1.0, 0.5], [-0.3, 1.2]])]
    rot = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    metrics = [np.diag([2.0, 0.5]), rot @ np.diag([0.5, 2.0]) @ rot.T, np.diag([1.0, 2.0])]
    weights = np.array([1.0, 1.5, 0.7])
    offsets = [np.zeros(2), np.array([0.5, -0.2]), np.array([-0.3, 0.1])]
    means = [np.array([1.0, 0.0]), np.array([-1.0, 2.0]), np.array([0.0, -1.0])]
    covs = [np.array([[2.0, 0.6], [0.6, 0.5]]), np.array([[0.4, -0.2], [-0.2, 1.5]]), np.diag([1.0, 0.3])]
    return maps, metrics, weights, offsets, means, covs


def test_gaussian_closed_form_minimizes_the_gaussian_objective():
    """Check the derivation itself: minimize F over Gaussians N(mean, L L^T) numerically.

    For Gaussians, W_2^2 in the metric M is |mean gap|^2_M + Bures^2(R S R^T, R S' R^T) with R = M^1/2,
    Bures^2(P, Q) = tr P + tr Q - 2 tr (P^1/2 Q P^1/2)^1/2.
    """
    maps, metrics, weights, offsets, means, covs = gaussian_case()
    mean, cov = generalized_gaussian_barycenter(maps, metrics, weights, offsets, means, covs)

    def sqrtm(P):
        return scipy.linalg.sqrtm(P).real

    def bures2(P, Q):
        h = sqrtm(P)
        return np.trace(P) + np.trace(Q) - 2 * np.trace(sqrtm(h @ Q @ h))

    def F(p):
        L = np.array([[p[0], 0.0], [p[1], p[2]]])
        S = L @ L.T
        total = 0.0
        for J, M, w, m, c, C in zip(maps, metrics, weights, means, offsets, covs, strict=True):
            R = sqrtm(M)
            d = J @ p[3:] + c - m
            total += w * (d @ M @ d + bures2(R @ J @ S @ J.T @ R, R @ C @ R))
        return total

    res = scipy.optimize.minimize(
        F,
        [1.0, 0.0, 1.0, 0.0, 0.0],
        method="Nelder-Mead",
        options=dict(xatol=1e-10, fatol=1e-14, maxiter=20000),
    )
    L = np.array([[res.x[0], 0.0], [res.x[1], res.x[2]]])
    np.testing.assert_allclose(L @ L.T, cov, atol=1e-6)
    np.testing.assert_allclose(res.x[3:], mean, atol=1e-6)


def test_gaussian_leaves_approach_closed_form():
    """With K = K_i = 256 samples per leaf (exact first two moments) the support matches the closed form.

    The mean identity makes the mean exact; the covariance error is finite-sample (it decreases like
    K^-1/2: about 0.12, 0.08, 0.06 at K = 128, 256, 512 for stronger metric anisotropy).
    """
    maps, metrics, weights, offsets, means, covs = gaussian_case()
    rng = np.random.default_rng(21)
    K = 256
    samples = [exact_gaussian_samples(rng, K, m, S) for m, S in zip(means, covs, strict=True)]
    support, info = wasserstein_barycenter(
        samples, maps, metrics, weights=weights, offsets=offsets, n_support=K, rng=0, max_iter=100
    )
    assert info.converged
    mean, cov = generalized_gaussian_barycenter(maps, metrics, weights, offsets, means, covs)
    np.testing.assert_allclose(support.mean(axis=0), mean, rtol=0, atol=1e-10)  # exact: the mean identity
    emp = np.cov(support.T, bias=True)
    err = np.linalg.norm(emp - cov) / np.linalg.norm(cov)
    assert err < 0.08, (emp, cov)
    # the test discriminates: ignoring the metrics (Bures barycenter of the pulled-back covariances with
    # weights w_i) gives a covariance far outside the tolerance
    pulled = [np.linalg.solve(J, np.linalg.solve(J, S).T).T for J, S in zip(maps, covs, strict=True)]
    naive = bures_barycenter(pulled, weights / weights.sum())
    assert np.linalg.norm(naive - cov) / np.linalg.norm(cov) > 0.3


# ----------------------------------------------------------------------------------------------------
# independent references


def textbook_free_support(samples, init, max_iter=100):
    """Cuturi-Doucet free-support barycenter with identity maps and metrics, equal weights, LP plans."""
    X = init.copy()
    K = len(X)
    for _ in range(max_iter):
        targets = []
        for Y in samples:
            C = ((X[:, None, :] - Y[None, :, :]) ** 2).sum(axis=-1)
            _, P = ot_value_lp(C)
            targets.append(K * P @ Y)
        X_new = np.mean(targets, axis=0)
        if np.allclose(X_new, X, rtol=0, atol=1e-13):
            return X_new
        X = X_new
    return X


@pytest.mark.parametrize("sizes", [(8, 8, 8), (8, 4, 12)])
def test_identity_maps_reduce_to_standard_free_support_barycenter(sizes):
    rng = np.random.default_rng(31)
    K, n = 8, 2
    samples = [rng.normal(size=(Ki, n)) + 2.0 * rng.normal(size=n) for Ki in sizes]
    eye = [np.eye(n)] * len(sizes)
    init = rng.normal(size=(K, n))
    support, info = wasserstein_barycenter(
        samples, eye, eye, n_support=K, init=init, max_iter=100, method="descent"
    )
    reference = textbook_free_support(samples, init)
    np.testing.assert_allclose(support, reference, rtol=0, atol=1e-10)
    # objective of the standard problem: (1/L) sum_i W2^2, i.e. ours with equal weights divided by L
    zeros = [np.zeros(n)] * len(sizes)
    np.testing.assert_allclose(
        info.objective, objective_lp(support, samples, eye, eye, [1.0] * len(sizes), zeros), rtol=1e-8
    )


def brute_force_global(samples, maps, metrics, weights, offsets):
    """Global minimum over all permutation tuples (K_i = K, leaf 0 fixed to the identity)."""
    K = len(samples[0])
    best = np.inf
    for perms in itertools.product(itertools.permutations(range(K)), repeat=len(samples) - 1):
        tuples = [samples[0]] + [Y[list(p)] for Y, p in zip(samples[1:], perms, strict=True)]
        X = np.array([resolve(maps, metrics, weights, offsets, [t[k] for t in tuples]) for k in range(K)])
        F = 0.0
        for t, J, M, w, c in zip(tuples, maps, metrics, weights, offsets, strict=True):
            D = X @ J.T + c - t
            F += w * np.einsum("ka,ab,kb->", D, M, D) / K
        best = min(best, F)
    return best


@pytest.mark.parametrize("generalized", [False, True])
def test_restarts_find_brute_force_global_minimum(generalized):
    rng = np.random.default_rng(41 + generalized)
    K, n = 4, 2
    samples = [rng.normal(size=(K, n)) for _ in range(3)]
    if generalized:
        maps = [rng.normal(size=(n, n)) for _ in range(3)]
        metrics = [spd(rng, n) for _ in range(3)]
        weights = rng.uniform(0.5, 2, size=3)
        offsets = [rng.normal(size=n) for _ in range(3)]
    else:
        maps = metrics = [np.eye(n)] * 3
        weights, offsets = np.ones(3), [np.zeros(n)] * 3
    best = brute_force_global(samples, maps, metrics, weights, offsets)
    kw = dict(weights=weights, offsets=offsets, n_support=K)
    for seed in range(5):
        _, info = wasserstein_barycenter(samples, maps, metrics, rng=seed, **kw)
        assert info.objective >= best - 1e-12
    _, info = wasserstein_barycenter(samples, maps, metrics, rng=0, restarts=30, **kw)
    np.testing.assert_allclose(info.objective, best, rtol=1e-10)


@pytest.mark.parametrize(("K", "Ki"), [(5, 5), (6, 3), (4, 8), (4, 6), (5, 7)])
def test_barycenter_objective_matches_independent_lp(K, Ki):
    problem, _ = make_problem(51 + Ki, n=3, K=K, sizes=(Ki, 1, 3), m=3)
    X = np.random.default_rng(0).normal(size=(K, 3))
    expected = objective_lp(X, **problem)
    np.testing.assert_allclose(barycenter_objective(X, **problem), expected, rtol=1e-8)


@pytest.mark.parametrize(("K", "Ki"), [(6, 4), (6, 9), (4, 10)])
def test_lp_and_replicated_transport_agree(monkeypatch, K, Ki):
    problem, _ = make_problem(61 + Ki, n=3, K=K, sizes=(Ki, K, 1), m=3)
    a, info_a = wasserstein_barycenter(**problem, n_support=K, rng=0)
    monkeypatch.setattr(transport, "REPLICATE_MAX", 1)
    b, info_b = wasserstein_barycenter(**problem, n_support=K, rng=0)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-10)
    np.testing.assert_allclose(info_a.objective, info_b.objective, rtol=1e-12)
    np.testing.assert_array_equal(info_a.assignments[0], info_b.assignments[0])


def test_ridge_equals_an_explicit_dirac_at_zero():
    problem, K = make_problem(71, n=7, K=8, sizes=(8, 8), m=3)  # 6 task rows < 7 joints: A is singular
    with pytest.raises(SingularError, match="ridge"):
        wasserstein_barycenter(**problem, n_support=K)
    support, info = wasserstein_barycenter(**problem, n_support=K, rng=0, ridge=0.3)
    explicit = dict(
        samples=problem["samples"] + [np.zeros((1, 7))],
        maps=problem["maps"] + [np.eye(7)],
        metrics=problem["metrics"] + [0.3 * np.eye(7)],
        weights=np.r_[problem["weights"], 1.0],
        offsets=problem["offsets"] + [np.zeros(7)],
    )
    support2, info2 = wasserstein_barycenter(**explicit, n_support=K, rng=0)
    np.testing.assert_allclose(support, support2, rtol=0, atol=1e-10)
    np.testing.assert_allclose(info.objective, info2.objective, rtol=1e-12)
    np.testing.assert_allclose(
        barycenter_objective(support, **problem, ridge=0.3), info.objective, rtol=1e-12
    )


def test_semidefinite_metrics_and_zero_weights():
    problem, K = make_problem(81, n=3, K=8, sizes=(8, 8, 1), m=3)
    problem["metrics"][0] = np.diag([1.0, 0.0, 2.0])  # rank-deficient metric
    problem["weights"][1] = 0.0  # a leaf that does not count
    problem["maps"][2] = np.eye(3)
    support, info = wasserstein_barycenter(**problem, n_support=K, rng=0)
    assert np.isfinite(support).all()
    np.testing.assert_allclose(barycenter_objective(support, **problem), info.objective, rtol=1e-12)
    assert sorted(info.assignments[1].tolist()) == list(range(K))  # still a real plan


# ----------------------------------------------------------------------------------------------------
# reproducibility and properties


def test_seeded_runs_are_reproducible_bit_for_bit():
    problem, K = make_problem(91, K=16, bimodal=True)
    a, ia = wasserstein_barycenter(**problem, n_support=K, rng=123, restarts=3, method="descent")
    b, ib = wasserstein_barycenter(**problem, n_support=K, rng=123, restarts=3, method="descent")
    c, ic = wasserstein_barycenter(
        **problem, n_support=K, rng=np.random.default_rng(123), restarts=3, method="descent"
    )
    for X, info in ((b, ib), (c, ic)):
        np.testing.assert_array_equal(X, a)
        assert info.objective_history == ia.objective_history
        assert info.iterations == ia.iterations and info.restart == ia.restart
        for u, v in zip(info.assignments, ia.assignments, strict=True):
            np.testing.assert_array_equal(u, v)
    _, other = wasserstein_barycenter(**problem, n_support=K, rng=124, restarts=3, method="descent")
    assert other.objective_history[0] != ia.objective_history[0]
    assert isinstance(ia, BarycenterInfo) and isinstance(ia.objective, float)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 4),
    K=st.integers(1, 7),
    sizes=st.lists(st.integers(1, 9), min_size=1, max_size=3),
    dims=st.lists(st.integers(1, 3), min_size=3, max_size=3),
)
def test_property_random_problems(seed, n, K, sizes, dims):
    rng = np.random.default_rng(seed)
    # leaf 0 is square, so A is invertible; the others have random task dimensions
    ms = [n] + dims[: len(sizes) - 1]
    samples = [3.0 * rng.normal(size=(Ki, m)) for Ki, m in zip(sizes, ms, strict=True)]
    maps = [rng.normal(size=(m, n)) + (np.eye(n) * 2 if i == 0 else 0) for i, m in enumerate(ms)]
    metrics = [spd(rng, m, floor=0.05) for m in ms]
    weights = rng.uniform(0.0, 3.0, size=len(ms))
    weights[0] += 0.5
    offsets = [rng.normal(size=m) for m in ms]
    problem = dict(samples=samples, maps=maps, metrics=metrics, weights=weights, offsets=offsets)
    seen = []
    support, info = wasserstein_barycenter(
        **problem, n_support=K, rng=seed, callback=lambda it, X, F: seen.append(X) if it == 0 else None
    )
    assert support.shape == (K, n) and np.isfinite(support).all()
    assert info.objective >= 0.0 and math.isfinite(info.objective)
    assert info.objective <= info.objective_history[0]
    assert all(b <= a for a, b in itertools.pairwise(info.objective_history))
    exact = barycenter_objective(support, **problem)
    np.testing.assert_allclose(exact, info.objective, rtol=1e-9, atol=1e-12)
    assert exact <= barycenter_objective(seen[0], **problem) * (1 + 1e-12) + 1e-12
    assert all(a.shape == (K,) for a in info.assignments)


# ----------------------------------------------------------------------------------------------------
# errors


def good():
    problem, _ = make_problem(0, n=3, K=4, sizes=(4, 1), m=3)
    return problem


def with_(key, index, value):
    problem = good()
    if index is None:
        problem[key] = value
    else:
        problem[key][index] = value
    return problem


@pytest.mark.parametrize(
    ("problem", "error"),
    [
        (with_("maps", 1, np.ones((3, 4))), ShapeError),  # n mismatch
        (with_("maps", 1, np.ones(3)), ShapeError),  # not 2-D
        (with_("metrics", 0, np.eye(2)), ShapeError),
        (with_("samples", 0, np.ones((4, 2))), ShapeError),
        (with_("samples", 1, np.ones(3)), ShapeError),  # a Dirac must be (1, m)
        (with_("samples", 0, np.ones((0, 3))), ShapeError),
        (with_("offsets", 0, np.ones(2)), ShapeError),
        (with_("offsets", None, [np.zeros(3)]), ShapeError),
        (with_("weights", None, np.ones(3)), ShapeError),
        (with_("maps", None, [np.ones((3, 3))]), ShapeError),
        (with_("samples", 0, np.full((4, 3), np.nan)), NonFiniteError),
        (with_("samples", 1, np.array([[0.0, np.inf, 0.0]])), NonFiniteError),
        (with_("maps", 0, np.full((3, 3), np.nan)), NonFiniteError),
        (with_("metrics", 0, np.diag([1.0, np.nan, 1.0])), NonFiniteError),
        (with_("offsets", 1, np.array([np.nan, 0, 0])), NonFiniteError),
        (with_("weights", None, np.array([1.0, np.nan])), NonFiniteError),
        (with_("weights", None, np.array([1.0, -0.1])), InvalidGain),
        (with_("metrics", 0, np.array([[1.0, 0.5, 0], [0.0, 1, 0], [0, 0, 1]])), InvalidGain),  # asymmetric
        (with_("metrics", 0, np.diag([1.0, -1.0, 1.0])), InvalidGain),  # indefinite
        (with_("weights", None, np.zeros(2)), SingularError),
    ],
)
def test_bad_input_raises_typed_errors(problem, error):
    with pytest.raises(error):
        wasserstein_barycenter(**problem, n_support=4)
    if error is not SingularError:
        with pytest.raises(error):
            barycenter_objective(np.zeros((4, 3)), **problem)


def test_nonfinite_sample_in_zero_weight_leaf_is_reported():
    problem = good()
    problem["weights"] = np.array([0.0, 1.0])
    problem["samples"][0] = np.full((4, 3), np.nan)
    with pytest.raises(NonFiniteError, match=r"samples\[0\]"):
        wasserstein_barycenter(**problem, n_support=4)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(n_support=0),
        dict(n_support=2.5),
        dict(restarts=0),
        dict(max_iter=-1),
        dict(ridge=-1.0),
    ],
)
def test_bad_parameters_raise_invalid_gain(kwargs):
    with pytest.raises(InvalidGain):
        wasserstein_barycenter(**good(), **kwargs)


def test_bad_init_and_support_shapes():
    with pytest.raises(ShapeError):
        wasserstein_barycenter(**good(), n_support=4, init=np.zeros((3, 3)))
    with pytest.raises(NonFiniteError):
        wasserstein_barycenter(**good(), n_support=4, init=np.full((4, 3), np.nan))
    with pytest.raises(ShapeError):
        barycenter_objective(np.zeros((4, 2)), **good())
    with pytest.raises(NonFiniteError):
        wasserstein_barycenter(**good(), n_support=4, ridge=np.nan)


def test_singular_error_message_is_helpful():
    problem = good()
    problem["maps"] = [np.array([[1.0, 0, 0]] * 3), np.array([[0, 1.0, 0]] * 3)]  # joint 2 is free
    with pytest.raises(SingularError, match=r"rank 2 < n = 3.*ridge > 0"):
        wasserstein_barycenter(**problem, n_support=4)


# ----------------------------------------------------------------------------------------------------
# the compiled assignment solver (rmp.centroids.assignment) against scipy


def cost_matrices(seed: int, count: int):
    """Seeded square costs of the kinds the barycenter produces and generic ones: ``(kind, C)``."""
    rng = np.random.default_rng(seed)
    for t in range(count):
        n = int(rng.integers(1, 70))
        kind = ("uniform", "rank1", "rank1_noise", "rank3", "offset_rank3", "integer")[t % 6]
        if kind == "uniform":
            C = rng.random((n, n))
        elif kind == "rank1":
            C = np.outer(rng.normal(size=n), rng.normal(size=n))
        elif kind == "rank1_noise":
            C = np.outer(rng.normal(size=n), rng.normal(size=n)) + 1e-3 * rng.normal(size=(n, n))
        elif kind == "rank3":  # -Z W^T, as the barycenter's costs
            C = -rng.normal(size=(n, 3)) @ (rng.normal(size=(3, 3)) @ rng.normal(size=(3, n)))
        elif kind == "offset_rank3":  # large row and column constants on top (as at a far target)
            z, w = rng.normal(size=(n, 3)) + 40.0, rng.normal(size=(n, 3)) + 60.0
            C = -1e3 * z @ w.T
        else:  # many exact ties
            C = rng.integers(0, 4, size=(n, n)).astype(float)
        yield kind, np.ascontiguousarray(C)


def assignment_cost(C, s) -> float:
    return float(C[np.arange(len(C)), s].sum())


def test_assignment_kernel_matches_scipy_on_thousands_of_matrices():
    """Same optimal cost as scipy on every matrix, the same permutation wherever the optimum is unique."""
    rng = np.random.default_rng(5)
    compared = 0
    for kind, C in cost_matrices(0, 3000):
        n = len(C)
        expected = scipy.optimize.linear_sum_assignment(C)[1]
        best = assignment_cost(C, expected)
        scale = max(np.abs(C).max(), 1.0) * n
        # cold, warm from the duals of a perturbed copy, and warm from arbitrary duals: always optimal
        duals = np.empty(n)
        starts = [(np.empty(n), False)]
        assert (
            assignment_kernel(
                C + 1e-3 * rng.normal(size=C.shape) * np.abs(C).max(),
                np.empty(n, np.int64),
                duals,
                False,
                False,
            )
            == 0
        )
        starts += [(duals, True), (rng.normal(size=n) * np.abs(C).max(), True)]
        for start, warm in starts:
            s = np.empty(n, dtype=np.int64)
            assert assignment_kernel(C, s, start.copy(), warm, False) == 0
            assert sorted(s.tolist()) == list(range(n)), kind
            assert abs(assignment_cost(C, s) - best) <= 1e-12 * scale, (kind, n)
            if kind != "integer":  # continuous costs: the optimum is unique (almost surely)
                np.testing.assert_array_equal(s, expected)
                compared += 1
    assert compared > 7000


def test_assignment_kernel_on_the_barycenter_costs_equals_scipy():
    """The costs of real descents (near rank one, large constants), solved warm as in the descent."""
    problem, K = make_problem(7, n=7, K=32, sizes=(32, 32, 1, 1), m=3)
    problem["samples"][0] = problem["samples"][0] + 50.0  # far targets: large row and column constants
    calls = []
    original = barycenter_problem.assign

    def spy(C, duals=None, warm=False):
        calls.append((C.copy(), duals.copy() if duals is not None else None, warm))
        return original(C, duals, warm)

    barycenter_problem.assign = spy
    try:
        for seed in range(5):
            wasserstein_barycenter(**problem, n_support=K, rng=seed, max_iter=6, method="descent")
    finally:
        barycenter_problem.assign = original
    assert any(warm for _, _, warm in calls) and len(calls) > 20
    for C, duals, warm in calls:
        s = np.empty(K, dtype=np.int64)
        assert assignment_kernel(C, s, np.empty(K) if duals is None else duals, warm, True) == 0
        np.testing.assert_array_equal(s, scipy.optimize.linear_sum_assignment(C)[1])


def test_repeated_lines_are_detected_and_deferred_to_scipy():
    rng = np.random.default_rng(3)
    for n in (2, 3, 8, 33, 60):
        C = rng.normal(size=(n, n))
        assert not has_repeated_lines(C)
        s = np.empty(n, dtype=np.int64)
        assert assignment_kernel(C, s, np.empty(n), False, True) == 0
        for axis in (0, 1):
            D = C.copy()
            i, j = rng.choice(n, size=2, replace=False)
            if axis == 0:
                D[i] = D[j]
            else:
                D[:, i] = D[:, j]
            assert has_repeated_lines(D)
            assert assignment_kernel(D, s, np.empty(n), False, True) == 1  # deferred
            assert assignment_kernel(D, s, np.empty(n), False, False) == 0  # or solved: a tied optimum
            expected = scipy.optimize.linear_sum_assignment(D)[1]
            assert assignment_cost(D, s) == pytest.approx(assignment_cost(D, expected), abs=1e-12 * n)
    D = np.zeros((4, 4))
    D[0, 1] = 1.0  # rows 1..3 are equal and share their first entry with row 0
    assert has_repeated_lines(D)
    assert not has_repeated_lines(np.diag([1.0, 2.0, 3.0]))


def test_tied_costs_in_the_barycenter_match_scipy_bit_for_bit():
    """Coinciding support points and repeated samples tie exactly; the results are scipy's, bit for bit."""
    problem, K = make_problem(17, n=4, K=12, sizes=(12, 12, 1), m=2)
    problem["samples"][1][5] = problem["samples"][1][2]  # a repeated sample
    init = np.repeat(np.random.default_rng(2).normal(size=(K // 2, 4)), 2, axis=0)  # support points in pairs
    deferred = []
    original = transport.assignment_kernel

    def spy(C, col4row, duals, warm, defer_ties):
        status = original(C, col4row, duals, warm, defer_ties)
        deferred.append(status == 1)
        return status

    def scipy_kernel(C, col4row, duals, warm, defer_ties):
        col4row[:] = scipy.optimize.linear_sum_assignment(C)[1]
        return 0

    results = []
    for kernel in (spy, scipy_kernel):
        transport.assignment_kernel = kernel
        try:
            results.append(wasserstein_barycenter(**problem, n_support=K, rng=1, max_iter=20, init=init))
        finally:
            transport.assignment_kernel = original
    assert any(deferred)
    (a, info_a), (b, info_b) = results
    np.testing.assert_array_equal(a, b)
    assert info_a.objective_history == info_b.objective_history
    for u, v in zip(info_a.assignments, info_b.assignments, strict=True):
        np.testing.assert_array_equal(u, v)


def test_linear_assignment_validates_its_input():
    np.testing.assert_array_equal(linear_assignment([[0.0, 1.0], [1.0, 0.0]]), [0, 1])
    np.testing.assert_array_equal(linear_assignment([[1.0, 0.0], [0.0, 1.0]]), [1, 0])
    np.testing.assert_array_equal(linear_assignment([[3.0]]), [0])
    for bad in (np.zeros((2, 3)), np.zeros(3), np.zeros((0, 0))):
        with pytest.raises(ShapeError):
            linear_assignment(bad)
    for value in (np.nan, np.inf, -np.inf):
        C = np.eye(5)
        C[2, 3] = value
        with pytest.raises(NonFiniteError):
            linear_assignment(C)
        assert assignment_kernel(C, np.empty(5, dtype=np.int64), np.empty(5), False, True) == -1
    assert (
        assignment_kernel(np.array([[np.nan]]), np.empty(1, dtype=np.int64), np.empty(1), False, True) == -1
    )


def test_huge_finite_costs_are_still_solved():
    rng = np.random.default_rng(9)
    C = rng.normal(size=(12, 12)) * 1e300  # power-iteration products overflow: zero starting duals
    s = linear_assignment(C)
    expected = scipy.optimize.linear_sum_assignment(C)[1]
    np.testing.assert_array_equal(s, expected)


# ----------------------------------------------------------------------------------------------------
# the trusted entry point (the resolver's) equals the public function


@pytest.mark.parametrize(
    ("sizes", "K"),
    [((16, 16, 1, 1), 16), ((8, 16, 1), 16), ((32, 16, 1), 16), ((12, 10, 1), 8), ((5, 1), 5)],
)
def test_trusted_barycenter_equals_the_public_one_bit_for_bit(sizes, K):
    problem, _ = make_problem(101 + K, n=5, K=K, sizes=sizes, m=3)
    init = np.random.default_rng(1).normal(size=(K, 5))
    for start in (None, init):
        a, ia = wasserstein_barycenter(**problem, n_support=K, rng=np.random.default_rng(4), init=start)
        b, ib = barycenter_trusted(**problem, n_support=K, rng=np.random.default_rng(4), init=start)
        np.testing.assert_array_equal(a, b)
        assert ia.objective_history == ib.objective_history and ia.converged == ib.converged
        for u, v in zip(ia.assignments, ib.assignments, strict=True):
            np.testing.assert_array_equal(u, v)


def test_trusted_barycenter_still_checks_metrics_and_singularity():
    problem, K = make_problem(5, n=3, K=4, sizes=(4, 1), m=3)
    problem["metrics"][0] = problem["metrics"][0] + np.triu(np.ones((3, 3)), 1)  # not symmetric
    with pytest.raises(InvalidGain, match="symmetric"):
        barycenter_trusted(**problem, n_support=K, rng=np.random.default_rng(0))
    problem, K = make_problem(5, n=3, K=4, sizes=(4, 1), m=3)
    problem["metrics"][0] = np.diag([1.0, -1.0, 1.0])
    with pytest.raises(InvalidGain, match="semi-definite"):
        barycenter_trusted(**problem, n_support=K, rng=np.random.default_rng(0))
    problem, K = make_problem(5, n=3, K=4, sizes=(4, 1), m=3)
    problem["weights"] = np.zeros(2)
    with pytest.raises(SingularError):
        barycenter_trusted(**problem, n_support=K, rng=np.random.default_rng(0))
    problem, K = make_problem(5, n=3, K=4, sizes=(4, 1), m=3)
    problem["samples"][0] = problem["samples"][0] * 1e300  # finite, but the whitened terms overflow
    with pytest.raises(NonFiniteError), np.errstate(over="ignore", invalid="ignore"):
        barycenter_trusted(**problem, n_support=K, rng=np.random.default_rng(0))
