"""Generalized free-support Wasserstein barycenter: the centroid behind the stochastic resolver.

Leaf ``i = 1..L`` has a map ``J_i`` (``m_i x n``), an offset ``c_i`` (``m_i``, the ``Jdot_i q_dot`` term),
a metric ``M_i`` (``m_i x m_i``, symmetric positive semi-definite), a weight ``w_i >= 0`` and ``K_i`` equally
weighted samples ``y_ij`` of its desired task acceleration (``K_i = 1`` is a Dirac leaf). The barycenter is
the uniform measure ``nu = (1/K) sum_k delta_{x_k}`` on joint accelerations ``x_k`` (``n``) minimizing

    F(x) = sum_i w_i W_2^2((J_i . + c_i) # nu, (1/K_i) sum_j delta_{y_ij};  |.|_{M_i})
           + ridge (1/K) sum_k |x_k|^2,

with ``W_2^2(a, b; |.|_M) = min_P sum_kj P_kj |a_k - b_j|^2_M`` over transport plans ``P`` with marginals
``1/K`` and ``1/K_i`` (Delon, Gozlan and Saint-Dizier 2021; Cuturi and Doucet 2014). The optional ``ridge``
is an extra Dirac leaf with identity map, target ``0`` and metric ``ridge I``. Block-coordinate descent:

1. Plans: for each stochastic leaf the exact optimal plan ``P_i`` for ``C_kj = |J_i x_k + c_i - y_ij|^2_M_i``,
   and the matched targets ``ybar_ik = K sum_j P_i,kj y_ij`` (the barycentric projection).
2. Support: every ``x_k`` is the deterministic RMP resolve of its matched tuple,
   ``x_k = A^-1 sum_i w_i J_i^T M_i (ybar_ik - c_i)`` with ``A = sum_i w_i J_i^T M_i J_i + ridge I``.

Each step minimizes ``F`` over one block, so ``F`` never increases; the descent stops when the plans repeat
(then the support is a fixed point) or, with ties or round-off, when ``F`` stops decreasing. It starts from
the resolve of random balanced sample tuples, or from a given support (``init``, e.g. the previous control
step's, which keeps the modes consistent over time and usually converges in one or two updates).
Because every plan has the exact marginals, after any support step the support mean is the deterministic
resolve of the leaves' sample means.

Exact optimal transport, by sizes (``g = gcd(K, K_i)``, ``L = lcm(K, K_i)``):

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

Implementation notes. The costs handed to the assignment drop the row term ``|J_i x_k + c_i|^2_M`` and the
column term ``|y_ij|^2_M - 2 c_i^T M_i y_ij``: with both marginals fixed they shift every plan's cost by the
same constant, so ``-x_k^T (J_i^T M_i y_ij)`` alone decides the plan (one ``K x n`` by ``n x K_i`` product,
``J_i^T M_i Y_i^T`` precomputed). ``A`` is factored once per call (Cholesky) and the resolve maps
``A^-1 w_i J_i^T M_i`` are applied to the samples up front, so a support step is a gather and a sum. Objective
values are sums of squares of residuals whitened by a factor ``R_i^T R_i = M_i``, hence never negative.
The gathers and elementwise updates of the descent are small compiled loops doing numpy's arithmetic (so the
results are the same bit for bit); the matrix products stay numpy's. :func:`barycenter_trusted` is the entry
point without input validation for a caller that builds consistent inputs (the resolver, every control step).
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
import scipy.sparse
from scipy.linalg.lapack import dpocon as _dpocon
from scipy.linalg.lapack import dpotrf as _dpotrf
from scipy.linalg.lapack import dpotrs as _dpotrs
from scipy.optimize import linear_sum_assignment, linprog

from rmp.centroids.assignment import assignment_kernel
from rmp.errors import InvalidGain, NonFiniteError, RmpError, ShapeError, SingularError
from rmp.kernels.jit import njit

#: Largest replicated size ``lcm(K, K_i)`` solved as an assignment; larger mismatched sizes use the LP.
REPLICATE_MAX = 512

#: Relative tolerance on ``|M - M^T|`` (metrics are symmetrized after the check) and on negative eigenvalues.
METRIC_RTOL = 1e-9

#: ``A`` counts as singular when its reciprocal condition number (LAPACK estimate) is below this.
SINGULAR_RTOL = 1e-12


class BarycenterInfo(NamedTuple):
    """What the descent did, for the kept restart.

    Attributes:
        objective: ``F`` of the returned support (exact optimal transport), in the units of ``w |J x|^2_M``.
        iterations: Support updates performed.
        converged: ``True`` when the plans repeated (a fixed point) or the objective stopped decreasing.
        objective_history: ``F`` after the initialization and after every support update.
        assignments: Per leaf (input order) an ``int`` array ``(K,)``: the sample each support point is
            matched to; where a support point shares its mass among several samples, the first sample of
            largest mass (argmax of its plan row). All zeros for Dirac leaves.
        restart: Index of the kept restart (``0`` is the one started from ``init`` when given).

    """

    objective: float
    iterations: int
    converged: bool
    objective_history: tuple[float, ...]
    assignments: tuple[np.ndarray, ...]
    restart: int


class _Leaves(NamedTuple):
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
            return _assign(C)[0], None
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


def _transport(K: int, Ki: int) -> _Transport:
    """The (immutable) transport solver for sizes ``K, Ki``, built once per sizes and ``REPLICATE_MAX``."""
    return _cached_transport(K, Ki, REPLICATE_MAX)


def _assign(C: np.ndarray, duals: np.ndarray | None = None, warm: bool = False) -> tuple[np.ndarray, bool]:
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


def _as_array(value, what: str, ndim: int) -> np.ndarray:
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
    """
    try:
        return np.linalg.cholesky(M).transpose(0, 2, 1)
    except np.linalg.LinAlgError:
        pass
    lam, V = np.linalg.eigh(M)
    scale = np.maximum(np.abs(lam).max(axis=1), 1.0)
    bad = lam[:, 0] < -METRIC_RTOL * scale
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidGain(f"metrics[{i}] must be positive semi-definite, smallest eigenvalue {lam[i, 0]:.3g}")
    return np.sqrt(np.clip(lam, 0.0, None))[:, :, None] * V.transpose(0, 2, 1)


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


def _validate(samples, maps, metrics, weights, offsets) -> _Leaves:
    """Check list lengths, shapes, metrics (symmetric, PSD) and weights; stack and factor the metrics.

    Finiteness of samples, maps and offsets is checked later, on the whitened terms built from them (a NaN
    or infinity always reaches them); :func:`_check_finite` then names the offending input.
    """
    samples, maps, metrics = list(samples), list(maps), list(metrics)
    count = len(samples)
    if count == 0:
        raise ShapeError("samples (one array per leaf)", "at least one leaf", (0,))
    if len(maps) != count or len(metrics) != count:
        raise ShapeError("maps and metrics (one per leaf, like samples)", (count,), (len(maps), len(metrics)))
    J = [_as_array(maps[i], f"maps[{i}] (J_i, m_i x n)", 2) for i in range(count)]
    n = J[0].shape[1]
    if n < 1:
        raise ShapeError("maps[0] (J_i, m_i x n)", "(m_i, n) with n >= 1", J[0].shape)
    Y, M = [], []
    for i in range(count):
        m = J[i].shape[0]
        if J[i].shape[1] != n or m < 1:
            raise ShapeError(f"maps[{i}] (J_i, m_i x n)", f"(m_i >= 1, {n})", J[i].shape)
        y = _as_array(samples[i], f"samples[{i}] (K_i x m_i; K_i = 1 for a Dirac)", 2)
        if y.shape[0] < 1 or y.shape[1] != m:
            raise ShapeError(f"samples[{i}] (K_i x m_i; K_i = 1 for a Dirac)", f"(K_i >= 1, {m})", y.shape)
        Mi = _as_array(metrics[i], f"metrics[{i}] (M_i)", 2)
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
            ci = _as_array(offsets[i], f"offsets[{i}] (c_i)", 1)
            if ci.shape != (J[i].shape[0],):
                raise ShapeError(f"offsets[{i}] (c_i)", (J[i].shape[0],), ci.shape)
            Cp[i, : ci.shape[0]] = ci
            c.append(ci)
    R = [Rp[i, :, : Ji.shape[0]] for i, Ji in enumerate(J)]
    return _Leaves(Y, J, R, w, c, n, Jp, Rp, Cp)


def _stack_trusted(Y, J, M, w, c) -> _Leaves:
    """:func:`_validate` for inputs of consistent shapes and finite values (float arrays, ``w >= 0``).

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
    return _Leaves(Y, J, R, w, c, n, Jp, Rp, Cp)


def _check_finite(leaves: _Leaves) -> None:
    """Raise :class:`NonFiniteError` naming the first sample, map or offset array with NaN or infinity."""
    for name, arrays in (("samples", leaves.samples), ("maps", leaves.maps), ("offsets", leaves.offsets)):
        for i, arr in enumerate(arrays):
            if not np.isfinite(arr).all():
                raise NonFiniteError(f"{name}[{i}] contains NaN or infinity")


def _check_ridge(ridge: float) -> float:
    ridge = float(ridge)
    if not np.isfinite(ridge):
        raise NonFiniteError("ridge is NaN or infinity")
    if ridge < 0.0:
        raise InvalidGain(f"ridge must be >= 0, got {ridge}")
    return ridge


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
def _same_rows(a: np.ndarray, b: np.ndarray) -> bool:
    for k in range(a.shape[0]):
        if a[k] != b[k]:
            return False
    return True


class _Stochastic:
    """Per stochastic leaf: everything the descent needs, computed once per call."""

    __slots__ = ("index", "Ki", "ot", "P_neg", "YG", "YR", "cols", "duals", "warm")

    def __init__(self, index, Ki, ot, P_neg, YR, cols):
        self.index, self.Ki, self.ot = index, Ki, ot
        self.P_neg, self.YR, self.cols = P_neg, YR, cols
        self.YG = None
        self.duals = np.empty(Ki) if ot.path == "assignment" else None
        self.warm = False

    def plan(self, X: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Optimal plan for the support ``X`` (as :meth:`_Transport.solve`), warm-started across calls."""
        if self.duals is None:
            return self.ot.solve(X @ self.P_neg)
        s, self.warm = _assign(X @ self.P_neg, self.duals, self.warm)
        return s, None


class _Problem:
    """Precomputation: whitened residual blocks, Cholesky of ``A``, resolve maps applied to the samples.

    With ``R_i^T R_i = M_i``, the residual of leaf ``i`` at ``x`` is ``sqrt(w_i) R_i (J_i x + c_i - y)``;
    stacking ``JR = [sqrt(w_i) J_i^T R_i^T]_i`` (``n x r``; every leaf padded to ``mm`` rows, the padding
    rows are zero) and the offsets ``off`` gives ``A = JR JR^T``,
    the Dirac part of the resolve ``x0 = -A^-1 JR off`` (stochastic blocks hold ``sqrt(w_i) R_i c_i`` there),
    and the per-sample resolve terms ``YG_i = (A^-1 JR_i) (sqrt(w_i) R_i y_ij)``.
    """

    def __init__(self, leaves: _Leaves, K: int, ridge: float, trusted: bool = False):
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
                # (n, K_i), unweighted: a leaf with w_i = 0 still gets a meaningful plan
                P_neg = -(RJ[i].T @ YRu.T)
                ot = _transport(K, y.shape[0])
                self.stochastic.append(
                    _Stochastic(i, y.shape[0], ot, P_neg, sw[i] * YRu, slice(i * mm, (i + 1) * mm))
                )
            if ridge > 0.0:
                JR = np.hstack([JR, math.sqrt(ridge) * np.eye(n)])
                off = np.concatenate([off, np.zeros(n)])
        # trusted (finite) inputs: an overflow of the whitened terms still ends in a typed error, below (A) or
        # in the descent (non-finite support or costs)
        if not (trusted or self._finite(JR, off)):
            _check_finite(leaves)
            raise NonFiniteError("the whitened leaf terms overflow (inputs too large)")
        A = JR @ JR.T
        L, info = _dpotrf(A, lower=1)
        rcond = _dpocon(L, np.abs(A).sum(axis=0).max(), uplo="L")[0] if info == 0 else 0.0
        if not rcond > SINGULAR_RTOL:
            if not self._finite(JR, off):
                _check_finite(leaves)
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
        plans = []
        for leaf in self.stochastic:
            if leaf.Ki >= self.K:
                plans.append((rng.permutation(leaf.Ki)[: self.K], None))
            else:
                plans.append((rng.permutation(np.arange(self.K) % leaf.Ki), None))
        return plans

    def assignments(self, plans) -> tuple[np.ndarray, ...]:
        out = [np.zeros(self.K, dtype=np.intp) for _ in range(self.count)]
        for leaf, (s, Q) in zip(self.stochastic, plans, strict=True):
            out[leaf.index] = np.array(s, dtype=np.intp) if s is not None else np.argmax(Q, axis=1)
        return tuple(out)


def _same_plans(p, q) -> bool:
    for (s1, Q1), (s2, Q2) in zip(p, q, strict=True):
        if s1 is not None and s2 is not None:
            if not _same_rows(s1, s2):
                return False
        elif Q1 is None or Q2 is None or not np.array_equal(Q1, Q2):
            return False
    return True


def _descend(problem: _Problem, X: np.ndarray, max_iter: int, callback):
    plans = problem.plans(X)
    F = problem.objective(X, plans)
    history = [F]
    if callback is not None:
        callback(0, X.copy(), F)
    converged, it = False, 0
    while it < max_iter:
        X_new = problem.update(plans)
        plans_new = problem.plans(X_new)
        F_new = problem.objective(X_new, plans_new)
        if F_new > F:  # only round-off can do this: keep the better support
            converged = True
            break
        it += 1
        same = _same_plans(plans, plans_new)
        X, plans, F = X_new, plans_new, F_new
        history.append(F)
        if callback is not None:
            callback(it, X.copy(), F)
        if same or F_new == history[-2]:
            converged = True
            break
    return X, plans, F, it, converged, tuple(history)


def wasserstein_barycenter(
    samples: Sequence,
    maps: Sequence,
    metrics: Sequence,
    weights=None,
    offsets=None,
    n_support: int = 32,
    rng: int | np.random.Generator | None = None,
    restarts: int = 1,
    max_iter: int = 50,
    ridge: float = 0.0,
    init=None,
    callback: Callable[[int, np.ndarray, float], None] | None = None,
) -> tuple[np.ndarray, BarycenterInfo]:
    """Free-support barycenter of the leaves' sample distributions, pulled back to joint space.

    See the module docstring for the objective, the descent and the transport solvers.

    Args:
        samples: Per leaf an array ``(K_i, m_i)`` of equally weighted samples of the desired task acceleration
            ``[m/s^2]`` or ``[rad/s^2]``; ``K_i = 1`` is a Dirac (a deterministic leaf).
        maps: Per leaf the task Jacobian ``J_i``, shape ``(m_i, n)``.
        metrics: Per leaf the metric ``M_i``, shape ``(m_i, m_i)``, symmetric positive semi-definite
            (symmetrized after a check at relative tolerance ``METRIC_RTOL``).
        weights: Leaf weights ``w_i >= 0``, shape ``(L,)``; ``None`` means all ones.
        offsets: Per leaf ``c_i = Jdot_i q_dot``, shape ``(m_i,)``; ``None`` means zeros.
        n_support: Number ``K >= 1`` of support points.
        rng: ``None``, an ``int`` seed or a ``numpy.random.Generator`` for the initializations; a seed gives
            bit-for-bit reproducible results.
        restarts: Number ``>= 1`` of descents from different initializations; the lowest objective is kept.
        max_iter: Cap ``>= 0`` on support updates per descent.
        ridge: ``>= 0``; adds ``ridge |x|^2`` per support point (a Dirac leaf at zero joint acceleration with
            metric ``ridge I``), which makes ``A`` invertible when the leaves leave joint directions free.
        init: Optional ``(K, n)`` starting support for the first restart (e.g. the previous control step's
            support, for temporal consistency); the other restarts start from random sample tuples.
        callback: Optional ``callback(iteration, support, objective)`` called after the initialization
            (``iteration = 0``) and after every support update of every restart, with a copy of the support.

    Returns:
        ``(support, info)``: the support ``(K, n)`` of the kept restart and its :class:`BarycenterInfo`.

    Raises:
        ShapeError: a list length or an array shape does not match (``J_i`` columns define ``n``).
        NonFiniteError: an input contains NaN or infinity.
        InvalidGain: a negative weight or ridge, a non-symmetric or indefinite metric, ``n_support < 1``,
            ``restarts < 1`` or ``max_iter < 0``.
        SingularError: ``A = sum_i w_i J_i^T M_i J_i + ridge I`` is singular.

    """
    for name, value, low in (
        ("n_support", n_support, 1),
        ("restarts", restarts, 1),
        ("max_iter", max_iter, 0),
    ):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise InvalidGain(f"{name} must be an integer >= {low}, got {value!r}")
    K = int(n_support)
    leaves = _validate(samples, maps, metrics, weights, offsets)
    problem = _Problem(leaves, K, _check_ridge(ridge))
    if init is not None:
        init = _as_array(init, "init (starting support)", 2)
        if init.shape != (K, leaves.n):
            raise ShapeError("init (starting support)", (K, leaves.n), init.shape)
        if not np.isfinite(init).all():
            raise NonFiniteError("init (starting support) contains NaN or infinity")
    return _run(problem, init, np.random.default_rng(rng), int(restarts), int(max_iter), callback)


def barycenter_trusted(
    samples: list[np.ndarray],
    maps: list[np.ndarray],
    metrics: list[np.ndarray],
    weights: np.ndarray,
    offsets: list[np.ndarray],
    n_support: int,
    rng: np.random.Generator,
    restarts: int = 1,
    max_iter: int = 50,
    init: np.ndarray | None = None,
) -> tuple[np.ndarray, BarycenterInfo]:
    """:func:`wasserstein_barycenter` (``ridge = 0``, no callback) for inputs its caller guarantees.

    For a caller that builds the inputs itself, like :class:`rmp.resolvers.Wasserstein` at every control
    step: the shape, type and finiteness checks of the public function are skipped, the results are the
    same bit for bit. The metrics are still checked (symmetric, semi-definite) and a singular ``A`` still
    raises :class:`~rmp.errors.SingularError`.

    Args:
        samples: Per leaf a float array ``(K_i, m_i)``, finite.
        maps: Per leaf a float array ``(m_i, n)``, finite, the same ``n`` for all.
        metrics: Per leaf a float array ``(m_i, m_i)``, finite.
        weights: Float array ``(L,)``, finite, ``>= 0``.
        offsets: Per leaf a float array ``(m_i,)``, finite.
        n_support: Number ``K >= 1`` of support points.
        rng: The generator of the initializations.
        restarts: ``>= 1`` descents.
        max_iter: ``>= 0`` support updates per descent.
        init: ``None`` or a finite float array ``(K, n)``, the start of the first restart.

    Returns:
        ``(support, info)`` as :func:`wasserstein_barycenter`.

    """
    problem = _Problem(_stack_trusted(samples, maps, metrics, weights, offsets), n_support, 0.0, True)
    return _run(problem, init, rng, restarts, max_iter, None)


def _run(problem: _Problem, init, generator: np.random.Generator, restarts: int, max_iter: int, callback):
    """The restarts of the descent on a prepared problem; keeps the lowest objective."""
    K, n = problem.K, problem.n
    if not problem.stochastic:
        X = np.broadcast_to(problem.x0, (K, n)).copy()
        F = problem.objective(X, [])
        if callback is not None:
            callback(0, X.copy(), F)
        return X, BarycenterInfo(F, 0, True, (F,), problem.assignments([]), 0)
    best = None
    for restart in range(restarts):
        if restart == 0 and init is not None:
            X0 = init.copy()
        else:
            X0 = problem.update(problem.random_plans(generator))
        result = _descend(problem, X0, max_iter, callback)
        if best is None or result[2] < best[0][2]:
            best = (result, restart)
    (X, plans, F, it, converged, history), restart = best
    if not (math.isfinite(F) and np.isfinite(X).all()):
        raise NonFiniteError("the barycenter overflowed (inputs too large)")
    return X, BarycenterInfo(F, it, converged, history, problem.assignments(plans), restart)


def barycenter_objective(
    support,
    samples: Sequence,
    maps: Sequence,
    metrics: Sequence,
    weights=None,
    offsets=None,
    ridge: float = 0.0,
) -> float:
    """Exact objective ``F`` of a given support (module docstring), with full costs and exact transport.

    Args:
        support: Support points ``x_k``, shape ``(K, n)``.
        samples: Per leaf ``(K_i, m_i)``, as in :func:`wasserstein_barycenter`.
        maps: Per leaf ``J_i``, ``(m_i, n)``.
        metrics: Per leaf ``M_i``, ``(m_i, m_i)``.
        weights: Leaf weights ``(L,)`` or ``None`` (ones).
        offsets: Per leaf ``c_i``, ``(m_i,)``, or ``None`` (zeros).
        ridge: ``>= 0``, the weight of the ``|x|^2`` term.

    Returns:
        ``sum_i w_i W_2^2((J_i . + c_i) # nu, samples_i; |.|_M_i) + ridge mean_k |x_k|^2 >= 0``.

    Raises:
        ShapeError, NonFiniteError, InvalidGain: as in :func:`wasserstein_barycenter`.

    """
    leaves = _validate(samples, maps, metrics, weights, offsets)
    _check_finite(leaves)
    X = _as_array(support, "support (K x n)", 2)
    if X.shape[0] < 1 or X.shape[1] != leaves.n:
        raise ShapeError("support (K x n)", f"(K >= 1, {leaves.n})", X.shape)
    if not np.isfinite(X).all():
        raise NonFiniteError("support contains NaN or infinity")
    K = X.shape[0]
    total = _check_ridge(ridge) * float(np.einsum("ij,ij->", X, X)) / K
    for Yi, Ji, Ri, wi, ci in zip(
        leaves.samples, leaves.maps, leaves.factors, leaves.weights, leaves.offsets, strict=True
    ):
        Z = X @ Ji.T + ci  # (K, m)
        D = (Z[:, None, :] - Yi[None, :, :]) @ Ri.T  # (K, K_i, r), whitened differences
        C = np.einsum("kjr,kjr->kj", D, D)
        if Yi.shape[0] == 1:
            total += wi * float(C[:, 0].mean())
            continue
        ot = _transport(K, Yi.shape[0])
        s, Q = ot.solve(C)
        value = float(C[np.arange(K), s].mean()) if s is not None else float(np.sum(Q * C)) / (ot.a * K)
        total += wi * value
    return total
