"""Validation and stacking of the barycenter's inputs: samples, maps, metrics (factored), weights, offsets."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rmp.centroids.lapack import cholesky_factor, eigh
from rmp.errors import InvalidGain, NonFiniteError, ShapeError
from rmp.kernels.jit import njit

#: Relative tolerance on ``|M - M^T|`` (metrics are symmetrized after the check) and on negative eigenvalues.
METRIC_RTOL = 1e-9


class Leaves(NamedTuple):
    """Validated inputs, per leaf and stacked with zero padding to the largest task dimension ``mm``."""

    samples: list[np.ndarray]  # (K_i, m_i)
    maps: list[np.ndarray]  # (m_i, n)
    factors: list[np.ndarray]  # (mm, m_i), R_i^T R_i = M_i (symmetrized)
    weights: np.ndarray  # (L,)
    offsets: list[np.ndarray]  # (m_i,)
    n: int
    maps_padded: np.ndarray  # (L, mm, n), zero rows below m_i
    factors_padded: np.ndarray  # (L, mm, mm), R^T R = blockdiag(M_i, I)
    offsets_padded: np.ndarray  # (L, mm), zeros below m_i


def as_array(value, what: str, ndim: int) -> np.ndarray:
    """``value`` as a float array of ``ndim`` dimensions, else a :class:`ShapeError` naming ``what``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != ndim:
        raise ShapeError(what, f"{ndim}-D array", arr.shape)
    return arr


def _metric_factor(M: np.ndarray, what: str) -> np.ndarray:
    """``R`` with ``R^T R = M``: Cholesky when ``M`` is definite, else a clipped eigen square root."""
    try:
        return np.linalg.cholesky(M).T
    except np.linalg.LinAlgError:
        pass
    lam, V = np.linalg.eigh(M)
    scale = max(float(np.abs(lam).max(initial=0.0)), np.finfo(float).tiny)
    if lam.min() < -METRIC_RTOL * scale:
        raise InvalidGain(f"{what} must be positive semi-definite, smallest eigenvalue {lam.min():.3g}")
    return np.sqrt(np.clip(lam, 0.0, None))[:, None] * V.T


def _metric_factors(M: np.ndarray) -> np.ndarray:
    """Factors ``R`` with ``R^T R = M`` for a stack ``(L, mm, mm)`` of checked symmetric metrics.

    One batched Cholesky when every metric is definite; otherwise one batched eigendecomposition,
    ``R = diag(sqrt(max(lambda, 0))) V^T``, after checking that no eigenvalue is significantly negative.
    Definiteness is tested first (:func:`~rmp.centroids.lapack.cholesky_factor`), so a clearly definite or
    indefinite stack costs no exception.
    """
    L = cholesky_factor(M)
    if L is not None:
        return L.transpose(0, 2, 1)
    lam, V = eigh(M)
    Rt = np.empty_like(M)  # R transposed: R keeps the memory layout of V^T (the products downstream see it)
    i = _eigen_factors(lam, V, Rt)
    if i >= 0:
        raise InvalidGain(f"metrics[{i}] must be positive semi-definite, smallest eigenvalue {lam[i, 0]:.3g}")
    return Rt.transpose(0, 2, 1)


@njit
def _eigen_factors(lam: np.ndarray, V: np.ndarray, Rt: np.ndarray) -> int:
    """Factors ``Rt[i] = R_i^T = V_i diag(sqrt(max(lambda_i, 0)))``, or the first ``i`` with lambda < 0.

    Negative: ``lambda_min < -METRIC_RTOL max(1, max |lambda|)``. Returns -1 when there is none (``Rt`` is
    then filled); the arithmetic is numpy's (one square root and one product per entry).
    """
    count, m = lam.shape
    for i in range(count):
        scale = 1.0
        for r in range(m):
            scale = max(scale, abs(lam[i, r]))
        if lam[i, 0] < -METRIC_RTOL * scale:
            return i
        for r in range(m):
            root = math.sqrt(max(lam[i, r], 0.0))
            for c in range(m):
                Rt[i, c, r] = root * V[i, c, r]
    return -1


def _pad(J: list[np.ndarray], M: list[np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Maps and metrics stacked to the largest task dimension ``mm``: ``(L, mm, n)`` and ``(L, mm, mm)``.

    Map rows below ``m_i`` are zero, metrics are ``blockdiag(M_i, I)``.
    """
    count = len(J)
    mm = max(Ji.shape[0] for Ji in J)
    Jp = np.zeros((count, mm, n))
    Mp = np.zeros((count, mm, mm))
    Mp.reshape(count, mm * mm)[:, :: mm + 1] = 1.0
    for i in range(count):
        m = J[i].shape[0]
        Jp[i, :m] = J[i]
        Mp[i, :m, :m] = M[i]
    return Jp, Mp


def _check_symmetric(Mp: np.ndarray, Mt: np.ndarray) -> None:
    """Raise unless every stacked metric is finite and symmetric to ``METRIC_RTOL`` (``Mt`` its transpose)."""
    asym = np.abs(Mp - Mt).max(axis=(1, 2))
    bad = ~(asym <= METRIC_RTOL * np.maximum(np.abs(Mp).max(axis=(1, 2)), 1.0))  # also catches NaN, inf
    if bad.any():
        i = int(np.argmax(bad))
        if not np.isfinite(Mp[i]).all():
            raise NonFiniteError(f"metrics[{i}] (M_i) contains NaN or infinity")
        raise InvalidGain(f"metrics[{i}] must be symmetric, max |M - M^T| = {asym[i]:.3g}")


@njit
def _symmetrized(M: np.ndarray, out: np.ndarray) -> bool:
    """``out = 0.5 (M + M^T)`` per stacked matrix (numpy's arithmetic); whether ``M`` is exactly symmetric."""
    symmetric = True
    for i in range(M.shape[0]):
        for r in range(M.shape[1]):
            for c in range(M.shape[2]):
                out[i, r, c] = 0.5 * (M[i, r, c] + M[i, c, r])
                symmetric = symmetric and M[i, r, c] == M[i, c, r]
    return symmetric


def validate(samples, maps, metrics, weights, offsets) -> Leaves:
    """Check list lengths, shapes, metrics (symmetric, PSD) and weights; stack and factor the metrics.

    Finiteness of samples, maps and offsets is checked later, on the whitened terms built from them (a NaN
    or infinity always reaches them); :func:`check_finite` then names the offending input.
    """
    samples, maps, metrics = list(samples), list(maps), list(metrics)
    count = len(samples)
    if count == 0:
        raise ShapeError("samples (one array per leaf)", "at least one leaf", (0,))
    if len(maps) != count or len(metrics) != count:
        raise ShapeError("maps and metrics (one per leaf, like samples)", (count,), (len(maps), len(metrics)))
    J = [as_array(maps[i], f"maps[{i}] (J_i, m_i x n)", 2) for i in range(count)]
    n = J[0].shape[1]
    if n < 1:
        raise ShapeError("maps[0] (J_i, m_i x n)", "(m_i, n) with n >= 1", J[0].shape)
    Y, M = [], []
    for i in range(count):
        m = J[i].shape[0]
        if J[i].shape[1] != n or m < 1:
            raise ShapeError(f"maps[{i}] (J_i, m_i x n)", f"(m_i >= 1, {n})", J[i].shape)
        y = as_array(samples[i], f"samples[{i}] (K_i x m_i; K_i = 1 for a Dirac)", 2)
        if y.shape[0] < 1 or y.shape[1] != m:
            raise ShapeError(f"samples[{i}] (K_i x m_i; K_i = 1 for a Dirac)", f"(K_i >= 1, {m})", y.shape)
        Mi = as_array(metrics[i], f"metrics[{i}] (M_i)", 2)
        if Mi.shape != (m, m):
            raise ShapeError(f"metrics[{i}] (M_i)", (m, m), Mi.shape)
        Y.append(y)
        M.append(Mi)
    Jp, Mp = _pad(J, M, n)
    Mt = Mp.transpose(0, 2, 1)
    _check_symmetric(Mp, Mt)
    Rp = _metric_factors(0.5 * (Mp + Mt))
    if weights is None:
        w = np.ones(count)
    else:
        w = np.asarray(weights, dtype=float)
        if w.shape != (count,):
            raise ShapeError("weights (one per leaf)", (count,), w.shape)
        if not np.isfinite(w).all():
            raise NonFiniteError("weights contain NaN or infinity")
        if np.any(w < 0.0):
            raise InvalidGain(f"weights must be >= 0, got {w.tolist()}")
    Cp = np.zeros((count, Mp.shape[1]))
    if offsets is None:
        c = [Cp[i, : Ji.shape[0]] for i, Ji in enumerate(J)]
    else:
        offsets = list(offsets)
        if len(offsets) != count:
            raise ShapeError("offsets (c_i = Jdot_i q_dot, one per leaf)", (count,), (len(offsets),))
        c = []
        for i in range(count):
            ci = as_array(offsets[i], f"offsets[{i}] (c_i)", 1)
            if ci.shape != (J[i].shape[0],):
                raise ShapeError(f"offsets[{i}] (c_i)", (J[i].shape[0],), ci.shape)
            Cp[i, : ci.shape[0]] = ci
            c.append(ci)
    R = [Rp[i, :, : Ji.shape[0]] for i, Ji in enumerate(J)]
    return Leaves(Y, J, R, w, c, n, Jp, Rp, Cp)


def stack_trusted(Y, J, M, w, c) -> Leaves:
    """:func:`validate` for inputs of consistent shapes and finite values (float arrays, ``w >= 0``).

    The same arrays, bit for bit; only the metrics are still checked: an exactly symmetric stack passes at
    once, anything else goes through the tolerance check (and the factorization checks semi-definiteness).
    """
    count, n = len(J), J[0].shape[1]
    Jp, Mp = _pad(J, M, n)
    Ms = np.empty_like(Mp)
    if not _symmetrized(Mp, Ms):
        _check_symmetric(Mp, Mp.transpose(0, 2, 1))
    Rp = _metric_factors(Ms)
    Cp = np.zeros((count, Mp.shape[1]))
    R = []
    for i in range(count):
        m = J[i].shape[0]
        Cp[i, :m] = c[i]
        R.append(Rp[i, :, :m])
    return Leaves(Y, J, R, w, c, n, Jp, Rp, Cp)


def check_finite(leaves: Leaves) -> None:
    """Raise :class:`NonFiniteError` naming the first sample, map or offset array with NaN or infinity."""
    for name, arrays in (("samples", leaves.samples), ("maps", leaves.maps), ("offsets", leaves.offsets)):
        for i, arr in enumerate(arrays):
            if not np.isfinite(arr).all():
                raise NonFiniteError(f"{name}[{i}] contains NaN or infinity")


def check_ridge(ridge: float) -> float:
    """``ridge`` as a finite float ``>= 0``, else a typed error."""
    ridge = float(ridge)
    if not np.isfinite(ridge):
        raise NonFiniteError("ridge is NaN or infinity")
    if ridge < 0.0:
        raise InvalidGain(f"ridge must be >= 0, got {ridge}")
    return ridge
