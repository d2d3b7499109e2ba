"""numpy's own LAPACK routines for the barycenter's small matrices, without the per-call wrapper cost.

``numpy.linalg.cholesky``, ``solve`` and ``eigh`` spend most of their time on a 7 x 7 matrix in the Python
wrapper around the LAPACK gufunc (type checks, an error-state context). The barycenter calls them on inputs
it has already checked, so it calls the same gufuncs directly: the results are numpy's, bit for bit.
Where the private gufunc module is missing (another numpy), the public functions are used instead.

- :func:`cholesky_factor`: numpy's lower factor ``L`` with ``L L^T = A`` (a stack ``(..., m, m)`` too), or
  ``None`` where numpy's would raise; :func:`definiteness` decides beforehand, without an exception, and
  leaves the matrices too close to call to ``numpy.linalg.cholesky`` itself;
- :func:`cholesky`: the bare gufunc (NaN, with a floating-point warning, when ``A`` is not definite).
- :func:`solve`: ``x = A^-1 b`` for one right-hand side ``b`` (LU with partial pivoting, as numpy's).
- :func:`eigh`: eigenvalues (ascending) and eigenvectors of a symmetric (stack of) matrix, from its lower
  triangle.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.checks import finite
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


#: A pivot within this fraction of its diagonal entry (either sign) is too close to call: implementations of
#: the factorization differ there in round-off, so numpy's own (public) Cholesky decides.
PIVOT_MARGIN = 1e-6


@njit
def definiteness(M: np.ndarray) -> int:
    """Whether numpy's Cholesky of each matrix of the stack ``M`` ``(L, m, m)`` succeeds: 1, -1 or 0 (unsure).

    An unblocked Cholesky on the lower triangle: 1 when every pivot exceeds ``PIVOT_MARGIN`` times its
    diagonal entry (LAPACK's pivots agree with these to far less than that margin), -1 when one is below
    minus that (LAPACK fails too), 0 otherwise (a semi-definite or nearly singular matrix, or NaN).
    """
    count, m = M.shape[0], M.shape[1]
    L = np.empty((m, m))
    status = 1
    for i in range(count):
        for j in range(m):
            d = M[i, j, j]
            for k in range(j):
                d -= L[j, k] * L[j, k]
            margin = PIVOT_MARGIN * abs(M[i, j, j])
            if not d > margin:
                if d < -margin:
                    return -1
                status = 0
                break
            L[j, j] = math.sqrt(d)
            for r in range(j + 1, m):
                s = M[i, r, j]
                for k in range(j):
                    s -= L[r, k] * L[j, k]
                L[r, j] = s / L[j, j]
    return status


def cholesky_factor(M: np.ndarray) -> np.ndarray | None:
    """Numpy's lower Cholesky factor of the stack (or matrix) ``M``, or ``None`` where numpy's would raise.

    The direct call when :func:`definiteness` is sure, ``numpy.linalg.cholesky`` itself when it is not:
    the same factor, or the same failure, as ``numpy.linalg.cholesky``, and never a floating-point warning.
    """
    status = definiteness(M if M.ndim == 3 else M.reshape(1, *M.shape))
    if status < 0:
        return None
    if status > 0:
        L = cholesky(M)
        if finite(L):
            return L
    try:
        return np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return None
