"""Exact optimal transport between ``K`` uniform support points and ``K_i`` uniform samples.

By sizes (``g = gcd(K, K_i)``, ``L = lcm(K, K_i)``):

- ``K_i == K``: an optimal plan is a permutation (Birkhoff), found by the compiled exact assignment solver
  of :mod:`rmp.centroids.assignment`, warm-started within a descent from the duals of the previous plan of
  the same leaf. When two rows or two columns of the costs are equal (coinciding support points, repeated
  samples) several permutations are exactly optimal, and ``scipy.optimize.linear_sum_assignment`` breaks
  the tie, so that results do not depend on the solver.
- ``L <= REPLICATE_MAX`` (covers ``K_i`` a divisor or a small multiple of ``K``): each support point is
  split into ``L/K`` and each sample into ``L/K_i`` atoms of mass ``1/L``; the assignment of the ``L x L``
  replicated costs (``scipy.optimize.linear_sum_assignment``; the replicas tie), summed back, is an optimal
  plan of the original problem.
- otherwise: the transport linear program on ``K K_i`` variables with integer marginals ``K_i/g`` (rows) and
  ``K/g`` (columns), solved by HiGHS (``scipy.optimize.linprog``); its vertex solution is integral and is
  rounded to exact counts.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.sparse
from scipy.optimize import linear_sum_assignment, linprog

from rmp.centroids.assignment import assignment_kernel
from rmp.errors import NonFiniteError, RmpError

#: Largest replicated size ``lcm(K, K_i)`` solved as an assignment; larger mismatched sizes use the LP.
REPLICATE_MAX = 512


class _Transport:
    """Exact OT between ``K`` uniform support points and ``Ki`` uniform samples; picks the solver by size."""

    __slots__ = ("K", "Ki", "a", "b", "L", "path", "rows", "A_eq", "b_eq")

    def __init__(self, K: int, Ki: int):
        g = math.gcd(K, Ki)
        self.K, self.Ki = K, Ki
        self.a, self.b = Ki // g, K // g  # plan row sums a, column sums b, in units of 1/L
        self.L = K * Ki // g
        if Ki == K:
            self.path = "assignment"
        elif self.L <= REPLICATE_MAX:
            self.path = "replicated"
            self.rows = (np.arange(self.L) % K) * Ki
        else:
            self.path = "lp"
            eye_rows = scipy.sparse.kron(scipy.sparse.eye(K), np.ones((1, Ki)))
            eye_cols = scipy.sparse.kron(np.ones((1, K)), scipy.sparse.eye(Ki))
            self.A_eq = scipy.sparse.vstack([eye_rows, eye_cols]).tocsr()
            self.b_eq = np.concatenate([np.full(K, float(self.a)), np.full(Ki, float(self.b))])

    def solve(self, C: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Optimal plan for costs ``C`` (``K x Ki``).

        Returns:
            ``(s, None)`` when every support point takes one whole sample, ``s[k]`` its index; otherwise
            ``(None, Q)`` with ``Q`` (``K x Ki``, float holding integers) the plan in units of ``1/L``: row
            sums ``a = Ki/g``, column sums ``b = K/g``.

        """
        if self.path == "assignment":
            return assign(C)[0], None
        if self.path == "replicated":  # the tiled costs repeat: scipy decides between the tied permutations
            cols = linear_sum_assignment(np.tile(C, (self.a, self.b)))[1] % self.Ki
            if self.a == 1:
                return cols, None
            Q = np.bincount(self.rows + cols, minlength=self.K * self.Ki).reshape(self.K, self.Ki)
            return None, Q.astype(float)
        res = linprog(C.ravel(), A_eq=self.A_eq, b_eq=self.b_eq, bounds=(0.0, None), method="highs")
        if res.status != 0 or res.x is None:
            raise RmpError(
                f"optimal transport LP failed ({res.message}); costs finite: {np.isfinite(C).all()}"
            )
        P = res.x.reshape(self.K, self.Ki)
        Q = np.rint(P)
        exact = (
            np.abs(P - Q).max() < 1e-6
            and np.array_equal(Q.sum(axis=1), np.full(self.K, float(self.a)))
            and np.array_equal(Q.sum(axis=0), np.full(self.Ki, float(self.b)))
        )
        return None, (Q if exact else np.maximum(P, 0.0))


@functools.lru_cache(maxsize=64)
def _cached_transport(K: int, Ki: int, replicate_max: int) -> _Transport:
    return _Transport(K, Ki)


def transport(K: int, Ki: int) -> _Transport:
    """The (immutable) transport solver for sizes ``K, Ki``, built once per sizes and ``REPLICATE_MAX``."""
    return _cached_transport(K, Ki, REPLICATE_MAX)


def assign(C: np.ndarray, duals: np.ndarray | None = None, warm: bool = False) -> tuple[np.ndarray, bool]:
    """Optimal permutation ``s`` (``s[k]`` per row) of the square costs ``C``, and whether ``duals`` is set.

    The compiled solver of :mod:`rmp.centroids.assignment`, started also from ``duals`` when ``warm`` (the
    column duals of the previous solve with the same samples) and leaving its final duals there. When rows or
    columns of ``C`` repeat (coinciding support points, repeated samples) several permutations tie exactly,
    and scipy breaks the tie, so that results do not depend on which exact solver ran.
    """
    s = np.empty(C.shape[0], dtype=np.int64)
    status = assignment_kernel(C, s, np.empty(C.shape[0]) if duals is None else duals, warm, True)
    if status > 0:
        return linear_sum_assignment(C)[1], False
    if status < 0:
        raise NonFiniteError("the barycenter overflowed (non-finite transport costs; inputs too large)")
    return s, duals is not None
