r"""The regularized resolve ``qdd = (A / s + eps I)^-1 f / s`` with a norm clamp, by an in-place Cholesky.

``s = max(1, max|A| / metric_scale)``; the result is scaled down to norm ``max_norm``. Status codes instead of
exceptions (raised by :func:`rmp.algebra.regularized_solve`): :data:`OK`, :data:`NOT_FINITE` (input),
:data:`NOT_POSITIVE` (``A / s + eps I`` has no Cholesky factor), :data:`RESULT_NOT_FINITE`.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import njit

OK, NOT_FINITE, NOT_POSITIVE, RESULT_NOT_FINITE = 0, 1, 2, 3


@njit
def regularized_cholesky_solve(A, f, metric_scale, ridge, max_norm):
    """Return ``(qdd (n,), status)``; ``qdd`` is only meaningful when ``status == OK``."""
    n = f.shape[0]
    x = np.zeros(n)
    biggest, finite = 0.0, True
    for i in range(n):
        finite = finite and math.isfinite(f[i])
        for j in range(n):
            value = abs(A[i, j])
            finite = finite and math.isfinite(value)
            if value > biggest:
                biggest = value
    if not finite:
        return x, NOT_FINITE
    scale = biggest / metric_scale
    inv = 1.0 / scale if scale > 1.0 else 1.0
    L = np.empty((n, n))
    for j in range(n):
        s = A[j, j] * inv + ridge
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return x, NOT_POSITIVE
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            t = A[i, j] * inv
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / d
    for i in range(n):
        t = f[i] * inv
        for k in range(i):
            t -= L[i, k] * x[k]
        x[i] = t / L[i, i]
    for i in range(n - 1, -1, -1):
        t = x[i]
        for k in range(i + 1, n):
            t -= L[k, i] * x[k]
        x[i] = t / L[i, i]
    norm = 0.0
    for i in range(n):
        norm += x[i] * x[i]
    norm = math.sqrt(norm)
    if not math.isfinite(norm):
        return x, RESULT_NOT_FINITE
    if norm > max_norm:
        x *= max_norm / norm
    return x, OK
