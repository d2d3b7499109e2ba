"""Starting column duals of the exact assignment (step 1 of :mod:`rmp.centroids.assignment`), the tie test.

- :func:`chain_duals`: duals along the rank-one chain of the double-centered costs (a power iteration gives
  the row and column coordinates ``a, b``; rows by ascending ``a`` pair with columns by descending ``b``, and
  consecutive pairs are made tight);
- :func:`column_minima`: ``v_j = min_k C_kj`` (column reduction);
- :func:`has_repeated_lines`: whether two rows or two columns of ``C`` are equal, in which case several
  permutations are exactly optimal and the caller lets scipy break the tie.

Any duals are a valid start: the solver keeps its invariants whatever they are; better duals save
augmentations.
"""

from __future__ import annotations

import numpy as np

from rmp.kernels.jit import inline, njit


@njit
def _all_finite(C: np.ndarray) -> bool:
    n = C.shape[0]
    for k in range(n):
        for j in range(n):
            if not np.isfinite(C[k, j]):
                return False
    return True


@njit
def _order(key: np.ndarray, sign: float) -> np.ndarray:
    """Indices sorting ``sign * key`` ascending.

    Insertion sort up to 48 entries (much cheaper there than ``np.argsort``), ``np.argsort`` beyond.
    """
    n = key.shape[0]
    if n > 48:
        return np.argsort(sign * key)
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        x = sign * key[i]
        p = i
        while p > 0 and sign * key[order[p - 1]] > x:
            order[p] = order[p - 1]
            p -= 1
        order[p] = i
    return order


@njit
def _repeats_in_order(C: np.ndarray, key: np.ndarray, order: np.ndarray, columns: bool) -> bool:
    """Whether two rows (or columns) of ``C`` are equal.

    ``key`` is equal on equal lines (so equal lines are neighbours in its sort ``order``).
    """
    n = C.shape[0]
    start = 0
    while start < n:
        stop = start + 1
        while stop < n and key[order[stop]] == key[order[start]]:
            stop += 1
        for p in range(start, stop):
            for q in range(p + 1, stop):
                x, y = order[p], order[q]
                same = True
                for t in range(n):
                    if (C[t, x] != C[t, y]) if columns else (C[x, t] != C[y, t]):
                        same = False
                        break
                if same:
                    return True
        start = stop
    return False


@njit
def chain_duals(C: np.ndarray, v: np.ndarray, defer_ties: bool) -> int:
    """Column duals ``v`` along the rank-one chain of the double-centered costs (step 1).

    Returns -1 when ``C`` is not finite, 1 when ``defer_ties`` is set and two rows or two columns of ``C`` are
    equal (equal lines have equal power-iteration coordinates, so they are adjacent in the chain), else 0.
    """
    n = C.shape[0]
    a = np.empty(n)
    b = np.empty(n)
    for j in range(n):  # start: any vector with a component along the leading right singular vector
        b[j] = C[0, j] - C[n - 1, j]
    b -= b.mean()  # with b centered, the column means of C drop out of C b
    for k in range(n):
        s0 = s1 = s2 = s3 = 0.0
        j = 0
        while j + 4 <= n:
            s0 += C[k, j] * b[j]
            s1 += C[k, j + 1] * b[j + 1]
            s2 += C[k, j + 2] * b[j + 2]
            s3 += C[k, j + 3] * b[j + 3]
            j += 4
        while j < n:
            s0 += C[k, j] * b[j]
            j += 1
        a[k] = (s0 + s1) + (s2 + s3)
    a -= a.mean()  # and the row means drop out of C^T a
    b[:] = 0.0
    for k in range(n):
        ak = a[k]
        for j in range(n):
            b[j] += C[k, j] * ak
    finite = True
    for k in range(n):
        finite = finite and np.isfinite(a[k]) and np.isfinite(b[k])
    if not finite:  # a non-finite entry of C always reaches a and b
        if not _all_finite(C):
            return -1
        v[:] = 0.0  # finite costs so large that the products overflow
        return 1 if defer_ties and has_repeated_lines(C) else 0
    rows = _order(a, 1.0)
    cols = _order(b, -1.0)
    if defer_ties and (_repeats_in_order(C, a, rows, False) or _repeats_in_order(C, b, cols, True)):
        return 1
    v[cols[0]] = 0.0
    for r in range(1, n):
        k, k0, j, j0 = rows[r], rows[r - 1], cols[r], cols[r - 1]
        lo = C[k, j] - C[k, j0]
        hi = C[k0, j] - C[k0, j0]
        v[j] = v[j0] + 0.5 * (lo + hi)
    if not np.isfinite(v).all():
        v[:] = 0.0
    return 0


@inline
def _equal_rows(C: np.ndarray, p: int, q: int) -> bool:
    for t in range(C.shape[1]):
        if C[p, t] != C[q, t]:
            return False
    return True


@njit
def has_repeated_lines(C: np.ndarray) -> bool:
    """Whether two rows or two columns of the square ``C`` are exactly equal (then optima tie exactly)."""
    n, Ct = C.shape[0], C.T
    for p in range(n):
        for q in range(p + 1, n):
            if _equal_rows(C, p, q) or _equal_rows(Ct, p, q):
                return True
    return False


@njit
def column_minima(C: np.ndarray, v: np.ndarray) -> None:
    """``v_j = min_k C_kj`` (column reduction, a good start on generic costs)."""
    n = C.shape[0]
    for j in range(n):
        v[j] = C[0, j]
    for k in range(1, n):
        for j in range(n):
            if C[k, j] < v[j]:
                v[j] = C[k, j]
