"""RMP algebra (RMPflow, Cheng et al. 2018): canonical form, pullback, and the regularized resolve.

- Canonical form ``(a, M)``; natural form ``(f, M)`` with ``f = M a``.
- Pullback of stacked tasks ``P`` with Jacobians ``J_p``, curvature ``c_p = Jdot_p q_dot``:
  ``f = sum_p J_p^T M_p (a_p - c_p)``, ``M = sum_p J_p^T M_p J_p``.
- Resolve at the root: ``qdd = M^-1 f`` after scaling ``(f, M)`` by ``1/max(1, |M|_max / s)`` and adding a
  ridge ``eps I`` (Cholesky); the norm of ``qdd`` is clamped.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rmp.errors import NonFiniteError, SingularError
from rmp.kernels import solve
from rmp.kernels.pullback import accumulate
from rmp.kernels.solve import regularized_cholesky_solve


class Rmp(NamedTuple):
    """Canonical-form RMPs of ``P`` stacked tasks: accelerations ``a`` (P, m), metrics ``M`` (P, m, m)."""

    a: np.ndarray
    M: np.ndarray


class Pullback(NamedTuple):
    """A joint-space RMP in natural form: force ``f`` (nv,) and metric ``M`` (nv, nv)."""

    f: np.ndarray
    M: np.ndarray


def pullback(J: np.ndarray, Jdv: np.ndarray, a: np.ndarray, M: np.ndarray, weight: float = 1.0) -> Pullback:
    """Pull stacked task RMPs back to joint space.

    Args:
        J: task Jacobians (P, m, nv).
        Jdv: curvature terms ``Jdot q_dot`` (P, m).
        a: desired task accelerations (P, m).
        M: task metrics (P, m, m).
        weight: scalar weight of the whole leaf.

    Returns:
        ``Pullback(f, M)`` with ``f = w sum J^T M (a - Jdv)`` and ``M = w sum J^T M J``.

    """
    nv = J.shape[2]
    out = Pullback(np.zeros(nv), np.zeros((nv, nv)))
    accumulate(J, Jdv, a, M, float(weight), out.f, out.M)
    return out


def regularized_solve(
    M: np.ndarray, f: np.ndarray, metric_scale: float = 1e5, ridge: float = 1e-6, max_norm: float = np.inf
) -> np.ndarray:
    """Solve ``M qdd = f`` robustly (DESIGN §3).

    ``(f, M)`` are divided by ``max(1, max|M| / metric_scale)`` (keeps the ridge meaningful), a ridge
    ``ridge * I`` is added, the system is solved by Cholesky, and ``qdd`` is scaled down to norm ``max_norm``
    (:func:`rmp.kernels.solve.regularized_cholesky_solve`).

    Raises:
        NonFiniteError: if ``M`` or ``f`` (or the result) holds NaN or infinity.
        SingularError: if ``M + ridge I`` is not positive definite.

    """
    qdd, status = regularized_cholesky_solve(M, f, float(metric_scale), float(ridge), float(max_norm))
    if status == solve.OK:
        return qdd
    raise solve_error(status, ridge)


def solve_error(status: int, ridge: float, where: str = "") -> NonFiniteError | SingularError:
    """The error of a failed :func:`rmp.kernels.solve.regularized_cholesky_solve` status.

    ``where`` is a prefix naming the state, e.g. ``"state 3: "``.
    """
    if status == solve.NOT_FINITE:
        return NonFiniteError(f"{where}the pulled-back metric or force is not finite")
    if status == solve.NOT_POSITIVE:
        return SingularError(
            f"{where}the metric is not positive definite after a ridge of {ridge:g}; "
            "add a Damping leaf or raise the ridge"
        )
    return NonFiniteError(f"{where}the resolved acceleration is not finite")
