"""The compiled pullbacks and the regularized Cholesky resolve against numpy oracles."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rmp.algebra import pullback, regularized_solve
from rmp.errors import NonFiniteError, SingularError
from rmp.kernels.pullback import accumulate, accumulate_limits, accumulate_selected, accumulate_spheres


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), tasks=st.integers(0, 30), m=st.integers(1, 4), nv=st.integers(1, 9))
def test_pullback_matches_einsum(seed, tasks, m, nv):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(tasks, m, nv))
    Jdv, a = rng.normal(size=(tasks, m)), rng.normal(size=(tasks, m))
    B = rng.normal(size=(tasks, m, m))
    M = B @ B.transpose(0, 2, 1)
    weight = rng.uniform(0.1, 3.0)
    f, A = pullback(J, Jdv, a, M, weight)
    np.testing.assert_allclose(f, weight * np.einsum("pmn,pmk,pk->n", J, M, a - Jdv), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(A, weight * np.einsum("pmn,pmk,pkl->nl", J, M, J), rtol=1e-10, atol=1e-10)


def test_pullback_of_non_contiguous_jacobians():
    rng = np.random.default_rng(1)
    J = rng.normal(size=(5, 7, 1)).transpose(0, 2, 1)  # (5, 1, 7), not C-ordered
    M = rng.uniform(size=(5, 1, 1))
    f, A = pullback(J, np.zeros((5, 1)), np.ones((5, 1)), M)
    np.testing.assert_allclose(A, np.einsum("pmn,pmk,pkl->nl", J, M, J), atol=1e-12)
    np.testing.assert_allclose(f, np.einsum("pmn,pmk->n", J, M), atol=1e-12)


def test_structured_pullbacks_match_their_jacobians():
    rng = np.random.default_rng(2)
    nv, index = 7, np.array([0, 2, 5])
    S = np.eye(nv)[index]
    B = rng.normal(size=(3, 3))
    M, a = (B @ B.T)[None], rng.normal(size=(1, 3))
    f, A = np.zeros(nv), np.zeros((nv, nv))
    accumulate_selected(index, a, M, 2.0, f, A)
    np.testing.assert_allclose(f, 2.0 * S.T @ M[0] @ a[0], atol=1e-12)
    np.testing.assert_allclose(A, 2.0 * S.T @ M[0] @ S, atol=1e-12)
    Ml, al = rng.uniform(size=(6, 1, 1)), rng.normal(size=(6, 1))
    f, A = np.zeros(nv), np.zeros((nv, nv))
    accumulate_limits(index, al, Ml, 0.5, f, A)
    J = np.concatenate([S, -S])
    np.testing.assert_allclose(f, 0.5 * J.T @ (Ml[:, 0, 0] * al[:, 0]), atol=1e-12)
    np.testing.assert_allclose(A, 0.5 * J.T @ (Ml[:, 0, 0, None] * J), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 6), st.integers(0, 40), st.floats(-3.0, 7.0))
def test_sphere_pullback_matches_the_rows(seed, spheres, tasks, log_metric):
    """Tasks ``n_p^T J_c[s_p]`` grouped by sphere: the same root RMP as the rows' pullback, to round-off."""
    rng = np.random.default_rng(seed)
    nv = 9
    Jc = rng.normal(size=(spheres, 3, nv))
    Jc[:, :, rng.integers(0, nv)] = 0.0  # a joint that moves no sphere
    owner = np.sort(rng.integers(0, spheres, tasks))
    n = rng.normal(size=(tasks, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    rows = np.einsum("pi,pin->pn", n, Jc[owner])[:, None, :]
    Jdv, a = rng.normal(size=(tasks, 1)), rng.normal(size=(tasks, 1))
    M = 10.0**log_metric * rng.uniform(0.0, 1.0, (tasks, 1, 1))
    f, A = rng.normal(size=nv), rng.normal(size=(nv, nv))
    f_rows, A_rows = f.copy(), A.copy()
    accumulate(rows, Jdv, a, M, 0.7, f_rows, A_rows)
    accumulate_spheres(Jc, owner, n, Jdv, a, M, 0.7, f, A)
    scale = 1.0 + 10.0**log_metric * (1.0 + tasks)
    np.testing.assert_allclose(f, f_rows, rtol=0.0, atol=1e-13 * scale * 10)
    np.testing.assert_allclose(A, A_rows, rtol=0.0, atol=1e-13 * scale * 10)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12), log_scale=st.floats(-3, 9))
def test_regularized_solve_matches_its_closed_form(seed, n, log_scale):
    """``qdd = (A/s + eps I)^-1 f/s`` with ``s = max(1, max|A| / metric_scale)``, norm clamped."""
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(n, n)) * 10.0**log_scale
    A, f = B @ B.T, rng.normal(size=n) * 10.0**log_scale
    s = max(1.0, np.abs(A).max() / 1e5)
    expected = np.linalg.solve(A / s + 1e-6 * np.eye(n), f / s)
    qdd = regularized_solve(A, f, 1e5, 1e-6)
    np.testing.assert_allclose(qdd, expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())
    clamped = regularized_solve(A, f, 1e5, 1e-6, max_norm=0.5 * np.linalg.norm(expected))
    np.testing.assert_allclose(clamped, 0.5 * expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())


def test_regularized_solve_errors():
    A = np.eye(3)
    with pytest.raises(NonFiniteError):
        regularized_solve(A, np.array([0.0, np.nan, 0.0]))
    with pytest.raises(NonFiniteError):
        regularized_solve(np.diag([1.0, np.inf, 1.0]), np.zeros(3))
    with pytest.raises(SingularError):
        regularized_solve(-A, np.ones(3))
