"""numpy's own LAPACK routines for the barycenter's small matrices, without the per-call wrapper cost.

``numpy.linalg.cholesky``, ``solve`` and ``eigh`` spend most of their time on a 7 x 7 matrix in the Python
wrapper around the LAPACK gufunc (type checks, an error-state context). The barycenter calls them on inputs
it has already checked, so it calls the same gufuncs directly: the results are numpy's, bit for bit.
Where the private gufunc module is missing (another numpy), the public functions are used instead.

- :func:`cholesky`: lower factor ``L`` with ``L L^T = A`` (a stack ``(..., m, m)`` too); ``A`` must be
  positive definite (:func:`positive_definite` tells), otherwise the result is NaN.
- :func:`solve`: ``x = A^-1 b`` for one right-hand side ``b`` (LU with partial pivoting, as numpy's).
- :func:`eigh`: eigenvalues (ascending) and eigenvectors of a symmetric (stack of) matrix, from its lower
  triangle.
- :func:`positive_definite`: whether every matrix of a stack admits a Cholesky factor (no exception).
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import njit

try:  # the gufuncs behind numpy.linalg.cholesky / numpy.linalg.solve (numpy >= 1.26)
    from numpy.linalg import _umath_linalg

    cholesky = _umath_linalg.cholesky_lo
    solve = _umath_linalg.solve1
    eigh = _umath_linalg.eigh_lo
except (ImportError, AttributeError):  # pragma: no cover - another numpy layout
    cholesky = np.linalg.cholesky
    solve = np.linalg.solve
    eigh = np.linalg.eigh


@njit
def positive_definite(M: np.ndarray) -> bool:
    """Whether the unblocked Cholesky factorization of every matrix of the stack ``M`` ``(L, m, m)`` succeeds.

    The test LAPACK's ``potrf`` makes (every pivot ``> 0`` and not NaN), on the lower triangle.
    """
    count, m = M.shape[0], M.shape[1]
    L = np.empty((m, m))
    for i in range(count):
        for j in range(m):
            d = M[i, j, j]
            for k in range(j):
                d -= L[j, k] * L[j, k]
            if not d > 0.0:
                return False
            L[j, j] = math.sqrt(d)
            for r in range(j + 1, m):
                s = M[i, r, j]
                for k in range(j):
                    s -= L[r, k] * L[j, k]
                L[r, j] = s / L[j, j]
    return True
