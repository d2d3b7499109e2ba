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

Exact where it can be (``method="auto"``, the default):

- two stochastic leaves whose sizes divide ``K`` (any Dirac leaves and ridge): the global optimum, by one
  ``K x K`` assignment on the pairwise least-squares residuals (:mod:`rmp.centroids.pairwise`); no descent;
- three or more: the descents above (from ``init`` and the random starts, the same as ``method="descent"``)
  and one more from the best pairing of every pair of leaves (the others at their sample means); the lowest
  objective is kept, so the result is never worse than the plain descent's;
- one stochastic leaf whose size divides ``K``: the descent, exact after its first update (every balanced
  plan of a single leaf gives the same objective once the support is its resolve).

``method="descent"`` is the block-coordinate descent alone. Exact optimal transport per leaf:
:mod:`rmp.centroids.transport`; validation and factoring of the inputs: :mod:`rmp.centroids.inputs`.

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

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from rmp.centroids.inputs import as_array, check_finite, check_ridge, stack_trusted, validate
from rmp.centroids.pairwise import pairable, pairwise_support
from rmp.centroids.problem import Problem, same_rows
from rmp.centroids.transport import transport
from rmp.errors import InvalidGain, NonFiniteError, ShapeError
from rmp.kernels.checks import finite

#: ``method`` values of :func:`wasserstein_barycenter`: exact where it can be, or the plain descent.
METHODS = ("auto", "descent")


class BarycenterInfo(NamedTuple):
    """What the solver did, for the kept start.

    Attributes:
        objective: ``F`` of the returned support (exact optimal transport), in the units of ``w |J x|^2_M``.
        iterations: Support updates performed.
        converged: ``True`` when the plans repeated (a fixed point) or the objective stopped decreasing.
        objective_history: ``F`` after the initialization and after every support update.
        assignments: Per leaf (input order) an ``int`` array ``(K,)``: the sample each support point is
            matched to; where a support point shares its mass among several samples, the first sample of
            largest mass (argmax of its plan row). All zeros for Dirac leaves.
        restart: Index of the kept start: ``0 .. restarts - 1`` the descents from ``init`` (``0``, when
            given) and the random starts, ``restarts + p`` the one from the ``p``-th pairwise start (three or
            more stochastic leaves); ``0`` for the exact two-leaf solution (``iterations = 0``).

    """

    objective: float
    iterations: int
    converged: bool
    objective_history: tuple[float, ...]
    assignments: tuple[np.ndarray, ...]
    restart: int


def _same_plans(p, q) -> bool:
    for (s1, Q1), (s2, Q2) in zip(p, q, strict=True):
        if s1 is not None and s2 is not None:
            if not same_rows(s1, s2):
                return False
        elif Q1 is None or Q2 is None or not np.array_equal(Q1, Q2):
            return False
    return True


def _descend(problem: Problem, X: np.ndarray, max_iter: int, callback):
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
    method: str = "auto",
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
            (``iteration = 0``) and after every support update of every restart, with a copy of the support
            (once, with ``iteration = 0``, for the exact two-leaf solution).
        method: ``"auto"`` (exact for two stochastic leaves, pairwise starts for more; module docstring)
            or ``"descent"``. With ``"auto"`` and two stochastic leaves ``init`` and ``restarts`` are unused.

    Returns:
        ``(support, info)``: the support ``(K, n)`` of the kept restart and its :class:`BarycenterInfo`.

    Raises:
        ShapeError: a list length or an array shape does not match (``J_i`` columns define ``n``).
        NonFiniteError: an input contains NaN or infinity.
        InvalidGain: a negative weight or ridge, a non-symmetric or indefinite metric, ``n_support < 1``,
            ``restarts < 1``, ``max_iter < 0`` or an unknown ``method`` (the message lists the valid ones).
        SingularError: ``A = sum_i w_i J_i^T M_i J_i + ridge I`` is singular.

    """
    for name, value, low in (
        ("n_support", n_support, 1),
        ("restarts", restarts, 1),
        ("max_iter", max_iter, 0),
    ):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
            raise InvalidGain(f"{name} must be an integer >= {low}, got {value!r}")
    if method not in METHODS:
        raise InvalidGain(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    K = int(n_support)
    leaves = validate(samples, maps, metrics, weights, offsets)
    problem = Problem(leaves, K, check_ridge(ridge))
    if init is not None:
        init = as_array(init, "init (starting support)", 2)
        if init.shape != (K, leaves.n):
            raise ShapeError("init (starting support)", (K, leaves.n), init.shape)
        if not np.isfinite(init).all():
            raise NonFiniteError("init (starting support) contains NaN or infinity")
    return _run(problem, init, np.random.default_rng(rng), int(restarts), int(max_iter), callback, method)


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
    method: str = "auto",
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
        method: ``"auto"`` or ``"descent"`` (not checked).

    Returns:
        ``(support, info)`` as :func:`wasserstein_barycenter`.

    """
    problem = Problem(stack_trusted(samples, maps, metrics, weights, offsets), n_support, 0.0, True)
    return _run(problem, init, rng, restarts, max_iter, None, method)


def _run(problem: Problem, init, generator, restarts: int, max_iter: int, callback, method: str):
    """The exact two-leaf solution, or the descents (and pairwise starts), keeping the lowest ``F``."""
    K, n = problem.K, problem.n
    count = len(problem.stochastic)
    if not count:
        X = np.broadcast_to(problem.x0, (K, n)).copy()
        F = problem.objective(X, [])
        if callback is not None:
            callback(0, X.copy(), F)
        return X, BarycenterInfo(F, 0, True, (F,), problem.assignments([]), 0)
    if method == "auto" and count == 2 and pairable(problem, 0, 1):
        X, plans = pairwise_support(problem, 0, 1)
        F = problem.objective(X, plans)
        _check_result(X, F)
        if callback is not None:
            callback(0, X.copy(), F)
        return X, BarycenterInfo(F, 0, True, (F,), problem.assignments(plans), 0)
    starts = []
    for restart in range(restarts):
        if restart == 0 and init is not None:
            starts.append(init.copy())
        else:
            starts.append(problem.update(problem.random_plans(generator)))
    best = None
    for restart, X0 in enumerate(starts):
        result = _descend(problem, X0, max_iter, callback)
        if best is None or result[2] < best[0][2]:
            best = (result, restart)
    if method == "auto" and count >= 3:
        pairs = [(i, j) for i in range(count) for j in range(i + 1, count) if pairable(problem, i, j)]
        for p, (i, j) in enumerate(pairs):
            result = _descend(problem, pairwise_support(problem, i, j)[0], max_iter, callback)
            if result[2] < best[0][2]:
                best = (result, restarts + p)
    (X, plans, F, it, converged, history), restart = best
    _check_result(X, F)
    return X, BarycenterInfo(F, it, converged, history, problem.assignments(plans), restart)


def _check_result(X: np.ndarray, F: float) -> None:
    if not (math.isfinite(F) and finite(X)):
        raise NonFiniteError("the barycenter overflowed (inputs too large)")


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
    leaves = validate(samples, maps, metrics, weights, offsets)
    check_finite(leaves)
    X = as_array(support, "support (K x n)", 2)
    if X.shape[0] < 1 or X.shape[1] != leaves.n:
        raise ShapeError("support (K x n)", f"(K >= 1, {leaves.n})", X.shape)
    if not np.isfinite(X).all():
        raise NonFiniteError("support contains NaN or infinity")
    K = X.shape[0]
    total = check_ridge(ridge) * float(np.einsum("ij,ij->", X, X)) / K
    for Yi, Ji, Ri, wi, ci in zip(
        leaves.samples, leaves.maps, leaves.factors, leaves.weights, leaves.offsets, strict=True
    ):
        Z = X @ Ji.T + ci  # (K, m)
        D = (Z[:, None, :] - Yi[None, :, :]) @ Ri.T  # (K, K_i, r), whitened differences
        C = np.einsum("kjr,kjr->kj", D, D)
        if Yi.shape[0] == 1:
            total += wi * float(C[:, 0].mean())
            continue
        ot = transport(K, Yi.shape[0])
        s, Q = ot.solve(C)
        value = float(C[np.arange(K), s].mean()) if s is not None else float(np.sum(Q * C)) / (ot.a * K)
        total += wi * value
    return total
