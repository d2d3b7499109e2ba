"""The barycenter's precomputed problem: whitened residual blocks, the factored ``A``, per-sample resolves.

See :mod:`rmp.centroids.wasserstein` for the objective. The gathers and elementwise updates of the descent
are small compiled loops doing numpy's arithmetic (so the results are the same bit for bit); the matrix
products stay numpy's.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np
from scipy.linalg.lapack import dpocon as _dpocon
from scipy.linalg.lapack import dpotrf as _dpotrf
from scipy.linalg.lapack import dpotrs as _dpotrs

from rmp.centroids.inputs import Leaves, check_finite
from rmp.centroids.transport import assign, transport
from rmp.errors import NonFiniteError, SingularError
from rmp.kernels.jit import njit

#: ``A`` counts as singular when its reciprocal condition number (LAPACK estimate) is below this.
SINGULAR_RTOL = 1e-12


@njit
def _gather_rows(X: np.ndarray, Y: np.ndarray, s: np.ndarray, shift: np.ndarray) -> None:
    """``X[k] = Y[s[k]] + shift`` (the first term of a support update), elementwise like numpy."""
    K, n = X.shape
    for k in range(K):
        for t in range(n):
            X[k, t] = Y[s[k], t] + shift[t]


@njit
def _add_rows(X: np.ndarray, Y: np.ndarray, s: np.ndarray) -> None:
    """``X[k] += Y[s[k]]``."""
    K, n = X.shape
    for k in range(K):
        for t in range(n):
            X[k, t] += Y[s[k], t]


@njit
def _shift_rows(E: np.ndarray, off: np.ndarray) -> None:
    """``E[k] += off``."""
    K, r = E.shape
    for k in range(K):
        for t in range(r):
            E[k, t] += off[t]


@njit
def _subtract_rows(E: np.ndarray, Y: np.ndarray, s: np.ndarray, start: int) -> None:
    """``E[k, start : start + mm] -= Y[s[k]]`` with ``mm`` the width of ``Y``."""
    K = E.shape[0]
    mm = Y.shape[1]
    for k in range(K):
        for t in range(mm):
            E[k, start + t] -= Y[s[k], t]


@njit
def _one_norm(A: np.ndarray) -> float:
    """``max_j sum_k |A_kj|`` (the 1-norm LAPACK's condition estimate needs), summed as numpy does."""
    K, n = A.shape
    s = np.zeros(n)
    for k in range(K):
        for j in range(n):
            s[j] += abs(A[k, j])
    best = s[0]
    for j in range(1, n):
        if s[j] > best or s[j] != s[j]:
            best = s[j]
    return best


@njit
def same_rows(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two index arrays are equal."""
    for k in range(a.shape[0]):
        if a[k] != b[k]:
            return False
    return True


class _Stochastic:
    """Per stochastic leaf: everything the descent needs, computed once per call.

    ``P_neg = -(R_i J_i)^T (R_i Y_i^T)`` (``n x K_i``, the plan costs' only varying part) and the duals of the
    warm-started assignment are made on the first plan: the exact two-leaf solution needs neither.
    """

    __slots__ = ("index", "Ki", "ot", "RJ", "YRu", "_P_neg", "YG", "YR", "cols", "duals", "warm")

    def __init__(self, index, Ki, ot, RJ, YRu, YR, cols):
        self.index, self.Ki, self.ot = index, Ki, ot
        self.RJ, self.YRu, self.YR, self.cols = RJ, YRu, YR, cols
        self._P_neg = None
        self.YG = None
        self.duals = None
        self.warm = False

    @property
    def P_neg(self) -> np.ndarray:
        """``-(R_i J_i)^T (R_i Y_i^T)`` unweighted (a leaf with ``w_i = 0`` still gets plans)."""
        if self._P_neg is None:
            self._P_neg = -(self.RJ.T @ self.YRu.T)
        return self._P_neg

    def plan(self, X: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Optimal plan for the support ``X`` (as :meth:`_Transport.solve`), warm-started across calls."""
        if self.ot.path != "assignment":
            return self.ot.solve(X @ self.P_neg)
        if self.duals is None:
            self.duals = np.empty(self.Ki)
        s, self.warm = assign(X @ self.P_neg, self.duals, self.warm)
        return s, None


class Problem:
    """Precomputation: whitened residual blocks, Cholesky of ``A``, resolve maps applied to the samples.

    With ``R_i^T R_i = M_i``, the residual of leaf ``i`` at ``x`` is ``sqrt(w_i) R_i (J_i x + c_i - y)``;
    stacking ``JR = [sqrt(w_i) J_i^T R_i^T]_i`` (``n x r``; every leaf padded to ``mm`` rows, the padding
    rows are zero) and the offsets ``off`` gives ``A = JR JR^T``,
    the Dirac part of the resolve ``x0 = -A^-1 JR off`` (stochastic blocks hold ``sqrt(w_i) R_i c_i`` there),
    and the per-sample resolve terms ``YG_i = (A^-1 JR_i) (sqrt(w_i) R_i y_ij)``.
    """

    def __init__(self, leaves: Leaves, K: int, ridge: float, trusted: bool = False):
        n, count = leaves.n, len(leaves.samples)
        mm = leaves.factors_padded.shape[1]
        self.K, self.n, self.count = K, n, count
        self.stochastic: list[_Stochastic] = []
        with contextlib.nullcontext() if trusted else np.errstate(invalid="ignore", over="ignore"):
            targets = np.zeros((count, mm))  # Dirac targets, zero for stochastic leaves
            for i, y in enumerate(leaves.samples):
                if y.shape[0] == 1:
                    targets[i, : y.shape[1]] = y[0]
            sw = np.sqrt(leaves.weights)
            RJ = leaves.factors_padded @ leaves.maps_padded  # (L, mm, n), unweighted
            d = (leaves.offsets_padded - targets)[:, :, None]
            off = (sw[:, None] * (leaves.factors_padded @ d)[:, :, 0]).reshape(count * mm)
            JR = (sw[:, None, None] * RJ).transpose(2, 0, 1).reshape(n, count * mm)
            for i, y in enumerate(leaves.samples):
                if y.shape[0] == 1:
                    continue
                YRu = y @ leaves.factors[i].T  # (K_i, mm)
                ot = transport(K, y.shape[0])
                self.stochastic.append(
                    _Stochastic(i, y.shape[0], ot, RJ[i], YRu, sw[i] * YRu, slice(i * mm, (i + 1) * mm))
                )
            if ridge > 0.0:
                JR = np.hstack([JR, math.sqrt(ridge) * np.eye(n)])
                off = np.concatenate([off, np.zeros(n)])
        # trusted (finite) inputs: an overflow of the whitened terms still ends in a typed error, below (A) or
        # in the descent (non-finite support or costs)
        if not (trusted or self._finite(JR, off)):
            check_finite(leaves)
            raise NonFiniteError("the whitened leaf terms overflow (inputs too large)")
        A = JR @ JR.T
        L, info = _dpotrf(A, lower=1)
        rcond = _dpocon(L, _one_norm(A), uplo="L")[0] if info == 0 else 0.0
        if not rcond > SINGULAR_RTOL:
            if not self._finite(JR, off):
                check_finite(leaves)
                raise NonFiniteError("the whitened leaf terms overflow (inputs too large)")
            lam = np.linalg.eigvalsh(A)
            rank = int(np.sum(lam > SINGULAR_RTOL * max(lam[-1], 0.0))) if lam[-1] > 0.0 else 0
            raise SingularError(
                f"A = sum_i w_i J_i^T M_i J_i + ridge I is singular (rank {rank} < n = {n}, eigenvalues "
                f"{lam.min():.3g}..{lam.max():.3g}): the weighted leaves do not constrain every joint "
                "direction. Add a leaf on the free directions (e.g. damping or a c-space target), "
                "or pass ridge > 0."
            )
        G = _dpotrs(L, JR, lower=1)[0]  # (n, r_total) = A^-1 JR, one solve for every block
        self.x0 = -(G @ off)  # resolve of the Diracs and of the stochastic offsets
        for leaf in self.stochastic:
            leaf.YG = leaf.YR @ G[:, leaf.cols].T  # (K_i, n): A^-1 w_i J_i^T M_i y_ij
        self.JR, self.off = JR, off

    def _finite(self, JR: np.ndarray, off: np.ndarray) -> bool:
        return bool(
            np.isfinite(JR).all()
            and np.isfinite(off).all()
            and all(np.isfinite(s.YR).all() for s in self.stochastic)
        )

    def plans(self, X: np.ndarray) -> list[tuple[np.ndarray | None, np.ndarray | None]]:
        """The optimal plan of every stochastic leaf for the support ``X``."""
        return [leaf.plan(X) for leaf in self.stochastic]

    def update(self, plans) -> np.ndarray:
        """The support step: ``X = x0 + sum_i`` (matched resolve terms), summed in leaf order."""
        X = None
        for leaf, (s, Q) in zip(self.stochastic, plans, strict=True):
            if s is not None:  # compiled gathers, the same additions as the numpy expression below
                if X is None:
                    X = np.empty((self.K, self.n))
                    _gather_rows(X, leaf.YG, s, self.x0)
                else:
                    _add_rows(X, leaf.YG, s)
                continue
            term = (Q @ leaf.YG) / leaf.ot.a  # a fresh (K, n) array
            if X is None:
                X = term
                X += self.x0
            else:
                X += term
        return X if X is not None else np.broadcast_to(self.x0, (self.K, self.n)).copy()

    def objective(self, X: np.ndarray, plans) -> float:
        """``F`` of support ``X`` with the given plans (module docstring)."""
        E = X @ self.JR
        _shift_rows(E, self.off)
        spread = 0.0
        for leaf, (s, Q) in zip(self.stochastic, plans, strict=True):
            if s is not None:
                _subtract_rows(E, leaf.YR, s, leaf.cols.start)
                continue
            ybar = (Q @ leaf.YR) / leaf.ot.a
            E[:, leaf.cols] -= ybar
            k, j = np.nonzero(Q)
            d = leaf.YR[j] - ybar[k]
            spread += float(Q[k, j] @ np.einsum("ij,ij->i", d, d)) / (leaf.ot.a * self.K)
        e = E.ravel()
        return float(e @ e) / self.K + spread

    def random_plans(self, rng: np.random.Generator):
        """Random balanced plans (each sample used equally often): the start of a restart."""
        plans = []
        for leaf in self.stochastic:
            if leaf.Ki >= self.K:
                plans.append((rng.permutation(leaf.Ki)[: self.K], None))
            else:
                plans.append((rng.permutation(np.arange(self.K) % leaf.Ki), None))
        return plans

    def assignments(self, plans) -> tuple[np.ndarray, ...]:
        """Per leaf (input order) the sample each support point is matched to (see BarycenterInfo)."""
        out = [np.zeros(self.K, dtype=np.intp) for _ in range(self.count)]
        for leaf, (s, Q) in zip(self.stochastic, plans, strict=True):
            out[leaf.index] = np.array(s, dtype=np.intp) if s is not None else np.argmax(Q, axis=1)
        return tuple(out)
