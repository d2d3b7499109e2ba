"""Exact linear assignment for small square cost matrices, compiled with numba.

Problem: for a cost matrix ``C`` (``n x n``) find the permutation ``s`` minimizing ``sum_k C[k, s(k)]``. Its
linear-programming dual is

    max_{u, v}  sum_k u_k + sum_j v_j   subject to   u_k + v_j <= C_kj  for all k, j,

and a permutation ``s`` with duals ``(u, v)`` is optimal exactly when the duals are feasible and every
matched edge is tight, ``u_k + v_s(k) = C_k,s(k)`` (complementary slackness: the primal cost then equals the
dual value, and any other permutation ``t`` costs ``sum_k C_k,t(k) >= sum_k u_k + sum_j v_j``).

Algorithm: the shortest augmenting path method (Jonker and Volgenant 1987; Crouse 2016, the method behind
``scipy.optimize.linear_sum_assignment``), with starting duals suited to the barycenter's costs:

1. Column duals ``v``, up to three candidates:

   - the rank-one chain. The barycenter's costs are ``C = -Z W^T`` with a few task dimensions, and after
     removing row and column means they are often close to rank one, ``C_kj ~ alpha_k + beta_j + a_k b_j``.
     For a rank-one cost the optimal plan pairs the rows sorted by ascending ``a`` with the columns sorted
     by descending ``b`` (rearrangement inequality), and along that chain ``(R_r, Q_r)`` the duals follow
     from the tightness of consecutive pairs: ``v_Q0 = 0``, ``v_Qr = v_Q(r-1) + (lo_r + hi_r) / 2`` with
     ``lo_r = C[R_r, Q_r] - C[R_r, Q_(r-1)]`` and ``hi_r = C[R_(r-1), Q_r] - C[R_(r-1), Q_(r-1)]``;
     ``a`` and ``b`` come from a power iteration on the double-centered costs;
   - the duals of a previous solve on related costs (warm start; the descent passes those of the same
     samples at the previous support);
   - the column minima ``v_j = min_k C_kj`` (column reduction, good on generic costs), when the other
     candidates leave more than a quarter of the rows free.

2. Row reduction: with ``u_k = min_j (C_kj - v_j)`` the duals are feasible, and each row takes its argmin
   column if that column is still free (a tight edge); the candidate leaving the fewest free rows is kept.
3. Augmenting row reduction (Jonker and Volgenant): a free row with smallest and second smallest reduced
   costs ``h1 <= h2`` at columns ``j1, j2`` takes ``j1`` after lowering ``v_j1`` by ``h2 - h1`` (its minimum
   is then attained at ``j1`` and every other matched row keeps its argmin column); the row that held
   ``j1`` becomes free. Two passes, each capped at ``4 n`` steps.
4. Shortest augmenting paths: for each remaining free row a Dijkstra search on the reduced costs
   ``C_kj - u_k - v_j >= 0`` finds the cheapest alternating path to a free column; the dual update
   (``u_k += delta - d_k``, ``v_j -= delta - d_j`` over the searched nodes, ``d`` the path lengths)
   keeps every reduced cost non-negative and every matched edge tight, and the augmentation adds one pair.

Steps 1 to 3 only choose a start that satisfies the invariants of step 4 (feasible duals, matched rows on an
argmin column), whatever the candidate duals are; after at most ``n`` augmentations every row is matched on
a tight edge of feasible duals, hence the permutation is optimal (up to floating-point round-off in the
reduced costs, as in any implementation). A better start only saves augmentations. Among exactly tied optima
the permutation returned may differ from scipy's; ties are exact when two rows or two columns of ``C``
repeat, which the kernel can detect (``defer_ties``) so that the caller lets scipy break them.

The candidate duals of step 1 and the tie test are in :mod:`rmp.centroids.assignment_duals`.
"""

from __future__ import annotations

import numpy as np

from rmp.centroids.assignment_duals import chain_duals, column_minima, has_repeated_lines
from rmp.errors import NonFiniteError, ShapeError
from rmp.kernels.jit import njit

#: Augmenting row reduction passes (step 3 of the module docstring).
ROW_REDUCTION_PASSES = 2


@njit
def _reduce_rows(C, v, u, col4row, row4col, free) -> int:
    """Step 2: ``u_k = min_j (C_kj - v_j)``; rows take free argmin columns. Returns the free row count."""
    n = C.shape[0]
    for j in range(n):
        row4col[j] = -1
    count = 0
    for k in range(n):
        best = np.inf
        arg = 0
        for j in range(n):
            h = C[k, j] - v[j]
            if h < best:
                best = h
                arg = j
        u[k] = best
        if row4col[arg] == -1:
            row4col[arg] = k
            col4row[k] = arg
        else:
            col4row[k] = -1
            free[count] = k
            count += 1
    return count


@njit
def _augmenting_row_reduction(C, v, col4row, row4col, free, count) -> int:
    """Step 3 on the ``count`` free rows in ``free``; returns the new free row count."""
    n = C.shape[0]
    for _ in range(ROW_REDUCTION_PASSES):
        previous = count
        count = 0
        pos = 0
        steps = 0
        while pos < previous:
            i = free[pos]
            pos += 1
            steps += 1
            if steps > 4 * n:
                free[count] = i
                count += 1
                continue
            h1 = np.inf
            h2 = np.inf
            j1 = 0
            j2 = -1
            for j in range(n):
                h = C[i, j] - v[j]
                if h < h2:
                    if h < h1:
                        h2, j2 = h1, j1
                        h1, j1 = h, j
                    else:
                        h2, j2 = h, j
            i0 = row4col[j1]
            strict = h1 < h2
            if strict:
                v[j1] -= h2 - h1
            elif i0 >= 0 and j2 >= 0:
                j1 = j2
                i0 = row4col[j1]
            row4col[j1] = i
            col4row[i] = j1
            if i0 >= 0:
                col4row[i0] = -1
                if strict:
                    pos -= 1  # the evicted row is tried next
                    free[pos] = i0
                else:
                    free[count] = i0
                    count += 1
    return count


@njit
def _augment(C, u, v, col4row, row4col, start, dist, path, in_rows, in_cols, remaining) -> int:
    """Step 4 for free row ``start``: Dijkstra, dual update, augmentation. Returns 0, or -1 if none."""
    n = C.shape[0]
    for j in range(n):
        remaining[j] = n - 1 - j
        dist[j] = np.inf
        in_cols[j] = False
    for k in range(n):
        in_rows[k] = False
    count = n
    reached = 0.0
    k = start
    sink = -1
    while sink == -1:
        in_rows[k] = True
        uk = u[k]
        index = -1
        lowest = np.inf
        for it in range(count):
            j = remaining[it]
            r = reached + C[k, j] - uk - v[j]
            if r < dist[j]:
                path[j] = k
                dist[j] = r
            if dist[j] < lowest or (dist[j] == lowest and row4col[j] == -1):
                lowest = dist[j]
                index = it
        if index < 0:
            return -1
        reached = lowest
        j = remaining[index]
        if row4col[j] == -1:
            sink = j
        else:
            k = row4col[j]
        in_cols[j] = True
        count -= 1
        remaining[index] = remaining[count]
    u[start] += reached
    for k in range(n):
        if in_rows[k] and k != start:
            u[k] += reached - dist[col4row[k]]
    for j in range(n):
        if in_cols[j]:
            v[j] -= reached - dist[j]
    j = sink
    while True:
        k = path[j]
        row4col[j] = k
        previous = col4row[k]
        col4row[k] = j
        j = previous
        if k == start:
            break
    return 0


@njit
def assignment_kernel(
    C: np.ndarray, col4row: np.ndarray, duals: np.ndarray, warm: bool, defer_ties: bool
) -> int:
    """Optimal permutation of the square costs ``C`` into ``col4row`` (the column of each row).

    Args:
        C: float64 ``(n, n)``, C-contiguous.
        col4row: int64 ``(n,)``, overwritten with the column of each row.
        duals: float64 ``(n,)``: on entry, when ``warm``, column duals to try as a third start (those of a
            previous solve on similar costs, e.g. the same samples); on exit the final column duals.
        warm: whether ``duals`` holds a start.
        defer_ties: return 1 without solving when :func:`has_repeated_lines` holds.

    Returns:
        0 when solved, -1 when ``C`` is not finite, 1 when deferred.

    """
    n = C.shape[0]
    if n == 1:
        if not np.isfinite(C[0, 0]):
            return -1
        col4row[0] = 0
        duals[0] = C[0, 0]
        return 0
    u = np.empty(n)
    v = np.empty(n)
    status = chain_duals(C, v, defer_ties)
    if status != 0:
        return status
    row4col = np.empty(n, dtype=np.int64)
    free = np.empty(n, dtype=np.int64)
    count = _reduce_rows(C, v, u, col4row, row4col, free)
    if count > 0:
        u2 = np.empty(n)
        col2 = np.empty(n, dtype=np.int64)
        row2 = np.empty(n, dtype=np.int64)
        free2 = np.empty(n, dtype=np.int64)
        for candidate in range(2):
            if candidate == 0:
                if not warm:
                    continue
                v2 = duals.copy()
            else:
                if 4 * count <= n:  # the chain is good (near rank-one costs)
                    continue
                v2 = np.empty(n)
                column_minima(C, v2)
            count2 = _reduce_rows(C, v2, u2, col2, row2, free2)
            if count2 < count:
                v, count = v2, count2
                u, u2 = u2, u
                col4row[:] = col2
                row4col, row2 = row2, row4col
                free, free2 = free2, free
    if count > 0:
        count = _augmenting_row_reduction(C, v, col4row, row4col, free, count)
        # duals for step 4: matched rows sit on an argmin column, free rows take their row minimum
        for k in range(n):
            j = col4row[k]
            if j >= 0:
                u[k] = C[k, j] - v[j]
        for f in range(count):
            k = free[f]
            best = np.inf
            for j in range(n):
                h = C[k, j] - v[j]
                if h < best:
                    best = h
            u[k] = best
    if count > 0:
        dist = np.empty(n)
        path = np.empty(n, dtype=np.int64)
        in_rows = np.empty(n, dtype=np.bool_)
        in_cols = np.empty(n, dtype=np.bool_)
        remaining = np.empty(n, dtype=np.int64)
        for f in range(count):
            if _augment(C, u, v, col4row, row4col, free[f], dist, path, in_rows, in_cols, remaining) < 0:
                return -1
    duals[:] = v
    return 0


def linear_assignment(costs) -> np.ndarray:
    """Column ``s[k]`` assigned to each row ``k`` by an optimal permutation of a square cost matrix.

    Minimizes ``sum_k C[k, s(k)]`` exactly (module docstring): the optimum of
    ``scipy.optimize.linear_sum_assignment(C)``; the permutation itself can differ only between exactly tied
    optima.

    Args:
        costs: Finite cost matrix ``C``, shape ``(n, n)`` with ``n >= 1``.

    Returns:
        ``s``: ``int64`` array ``(n,)``, a permutation of ``0..n-1``.

    Raises:
        ShapeError: ``costs`` is not a non-empty square matrix.
        NonFiniteError: ``costs`` contains NaN or infinity.

    """
    C = np.ascontiguousarray(costs, dtype=np.float64)
    if C.ndim != 2 or C.shape[0] != C.shape[1] or C.shape[0] < 1:
        raise ShapeError("costs (square assignment costs)", "(n, n) with n >= 1", C.shape)
    s = np.empty(C.shape[0], dtype=np.int64)
    if assignment_kernel(C, s, np.empty(C.shape[0]), False, False) < 0:
        raise NonFiniteError("assignment costs contain NaN or infinity")
    return s


__all__ = ["ROW_REDUCTION_PASSES", "assignment_kernel", "has_repeated_lines", "linear_assignment"]
