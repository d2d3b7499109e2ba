"""Wasserstein resolver: the barycenter of the leaves' control distributions, pulled back to joint space."""

from __future__ import annotations

import functools
import math

import numpy as np

from rmp.algebra import regularized_solve
from rmp.centroids.lapack import cholesky_factor, solve
from rmp.centroids.wasserstein import BarycenterInfo, barycenter_trusted
from rmp.errors import InvalidGain, NonFiniteError, SingularError
from rmp.resolvers.base import Problem

OUTPUTS = ("mode", "sample", "mean")

#: Joint mode keys combine the labels (``0 <= label < LABEL_BASE``) of several leaves as digits.
LABEL_BASE = 1 << 16


@functools.lru_cache(maxsize=8)
def _identity(n: int) -> np.ndarray:
    """A read-only ``n x n`` identity (the map of the aggregate Dirac leaf), built once per size."""
    eye = np.eye(n)
    eye.flags.writeable = False
    return eye


def _mean(X: np.ndarray) -> np.ndarray:
    """``X.mean(axis=0)``, the same sum and division, without ``numpy.mean``'s Python wrapper."""
    return np.add.reduce(X, axis=0) / X.shape[0]


class Wasserstein:
    r"""Resolve a flow with stochastic leaves by a Wasserstein barycenter (DESIGN §5).

    Leaf ``i`` has map ``J_i``, offset ``c_i = Jdot_i q_dot``, metric ``M_i`` and weight ``w_i``; a
    stochastic leaf (``leaf.last.distribution``) brings samples ``Y_i`` (a Gaussian is sampled ``n_samples``
    times with this resolver's seeded generator); every deterministic leaf is a Dirac. The support
    ``nu = (1/K) sum_k delta_{x_k}`` (``K = n_samples``) minimizes
    ``sum_i w_i W_2^2((J_i . + c_i) # nu, Y_i; |.|_{M_i})`` (:func:`rmp.centroids.wasserstein_barycenter`).
    The Dirac leaves enter as one aggregate Dirac with map ``I``, metric ``A_D = sum_D w J^T M J`` and target
    ``A_D^{-1} f_D`` (the same pulled-back force and metric, hence the same objective up to a constant).
    With one or two stochastic leaves the barycenter is exact (:mod:`rmp.centroids.pairwise`); with more,
    the first step of a set of stochastic leaves also starts from the best pairwise solutions and the later
    steps warm-start the descent from the previous step's support.

    Output (``output``):

    - ``"mean"``: the support mean; it equals the deterministic resolve of the leaves' sample means;
    - ``"sample"``: one support point, the nearest in the metric ``A`` to the previous command (a seeded
      random one at the first stochastic step), so the command stays consistent over time;
    - ``"mode"`` (default): support points are grouped by the mode labels (``Samples.labels``) of the
      samples they were matched to in every labelled leaf (the tuple of labels); the chosen mode is kept
      until it vanishes from the support or the set of labelled leaves changes, and the mean of its support
      points is applied (a seeded random mode is chosen when a new one is needed). Without labelled leaves
      this is the mean.

    Without any stochastic leaf the command is the deterministic resolve. The command's norm is clamped to
    ``max_accel`` [rad/s^2] and a non-finite result raises :class:`~rmp.errors.NonFiniteError`.

    Args:
        n_samples: support size ``K`` (and samples drawn per Gaussian leaf).
        output: ``"mode"``, ``"sample"`` or ``"mean"``.
        seed: seed of the generator (sampling, initializations, random choices); runs are reproducible.
        max_iter: cap on the descent's support updates per step (warm-started from the previous step, a few
            suffice: each update costs one optimal assignment per stochastic leaf).
        restarts: descents per step (the lowest objective is kept).
        max_accel: largest norm of the command [rad/s^2].
        ridge: Tikhonov term on the aggregate Dirac metric.
        metric_scale: as for :class:`~rmp.Deterministic` (used when no leaf is stochastic).

    """

    name = "wasserstein"

    def __init__(
        self,
        n_samples: int = 32,
        output: str = "mode",
        seed: int = 0,
        max_iter: int = 3,
        restarts: int = 1,
        max_accel: float = 1000.0,
        ridge: float = 1e-6,
        metric_scale: float = 1e5,
    ):
        if output not in OUTPUTS:
            raise InvalidGain(f"Wasserstein.output must be one of {', '.join(OUTPUTS)}; got {output!r}")
        if int(n_samples) < 1 or int(max_iter) < 0 or int(restarts) < 1:
            raise InvalidGain("Wasserstein needs n_samples >= 1, max_iter >= 0 and restarts >= 1")
        if not (max_accel > 0 and ridge > 0 and metric_scale > 0):
            raise InvalidGain("Wasserstein.max_accel, ridge and metric_scale must be positive")
        self.n_samples, self.output, self.seed = int(n_samples), output, int(seed)
        self.max_iter, self.restarts = int(max_iter), int(restarts)
        self.max_accel, self.ridge, self.metric_scale = float(max_accel), float(ridge), float(metric_scale)
        self.reset()

    def reset(self) -> None:
        """Forget the previous command, support and mode, and reseed the generator."""
        self.rng = np.random.default_rng(self.seed)
        self.previous: np.ndarray | None = None
        self.support: np.ndarray | None = None
        self.info: BarycenterInfo | None = None
        self.mode: tuple[tuple[int, ...], int] | None = None  # (labelled leaves, joint label key)
        self._signature: tuple | None = None

    def bind(self, robot) -> None:
        """Nothing to take from the robot."""

    def resolve(self, problem: Problem) -> np.ndarray:
        """Barycenter of the pulled-back leaf distributions, reduced to one command by ``output``."""
        stochastic = [
            (i, leaf)
            for i, leaf in problem.candidates()
            if leaf.last is not None and leaf.last.distribution is not None
        ]
        if not stochastic:
            self.mode, self.support, self.info, self._signature = None, None, None, None
            qdd = regularized_solve(problem.M, problem.f, self.metric_scale, self.ridge, self.max_accel)
            self.previous = qdd
            return qdd
        n = problem.M.shape[0]
        A_D, f_D = problem.M.copy(), problem.f.copy()
        samples, maps, metrics, weights, offsets, labels = [], [], [], [], [], []
        for _, leaf in stochastic:
            t = leaf.last
            J, M, c, w = t.task.J[0], t.M[0], t.task.Jdv[0], leaf.weight
            JM = w * (J.T @ M)
            A_D -= JM @ J
            f_D -= JM @ (t.a[0] - c)
            drawn = t.distribution.draw(self.n_samples, self.rng)
            samples.append(drawn.y)
            labels.append(drawn.labels)
            maps.append(J)
            metrics.append(M)
            weights.append(w)
            offsets.append(c)
        A_D = 0.5 * (A_D + A_D.T)
        A_D.reshape(n * n)[:: n + 1] += self.ridge  # the diagonal (A_D is a fresh contiguous array)
        # numpy's LAPACK calls without the wrapper's checks (rmp.centroids.lapack)
        L = cholesky_factor(A_D)
        if L is None:
            raise SingularError("the deterministic leaves' metric is singular; add a Damping leaf")
        y_D = solve(L.T, solve(L, f_D))
        samples.append(y_D[None])
        maps.append(_identity(n))
        metrics.append(A_D)
        weights.append(1.0)
        offsets.append(np.zeros(n))
        signature = tuple([i for i, _ in stochastic])
        init = self.support if signature == self._signature else None
        # two stochastic leaves: exact every step; more: pairwise starts when the modes are new, then the
        # descent warm-started from the previous step's support (which keeps the modes consistent)
        method = "auto" if init is None or len(stochastic) <= 2 else "descent"
        # every input is built here with consistent shapes from finite leaf terms: skip the public checks
        support, info = barycenter_trusted(
            samples,
            maps,
            metrics,
            np.array(weights),
            offsets,
            self.n_samples,
            self.rng,
            restarts=self.restarts,
            max_iter=self.max_iter,
            init=init,
            method=method,
        )
        self.support, self.info, self._signature = support, info, signature
        qdd = self._reduce(support, info, stochastic, labels, problem.M)
        norm = math.sqrt(float(qdd @ qdd))
        if not math.isfinite(norm):
            raise NonFiniteError("the Wasserstein resolve is not finite")
        if norm > self.max_accel:
            qdd = qdd * (self.max_accel / norm)
        self.previous = qdd
        return qdd

    def _reduce(self, support, info, stochastic, labels, A) -> np.ndarray:
        if self.output == "mean":
            return _mean(support)
        if self.output == "sample":
            if self.previous is None:
                k = int(self.rng.integers(len(support)))
            else:
                delta = support - self.previous
                k = int(np.argmin(np.einsum("ki,ij,kj->k", delta, A, delta)))
            return support[k].copy()
        # "mode": the joint labels of every labelled stochastic leaf
        keys, leaves = None, []
        for position, ((leaf_index, _), leaf_labels) in enumerate(zip(stochastic, labels, strict=True)):
            if leaf_labels is None:
                continue
            point_labels = np.asarray(leaf_labels)[info.assignments[position]].astype(np.int64)
            keys = point_labels if keys is None else keys * LABEL_BASE + point_labels
            leaves.append(leaf_index)
        if keys is None:
            self.mode = None
            return _mean(support)
        present = np.unique(keys)
        signature = tuple(leaves)
        if self.mode is None or self.mode[0] != signature or self.mode[1] not in present:
            self.mode = (signature, int(present[self.rng.integers(len(present))]))
        return _mean(support[keys == self.mode[1]])

    def __repr__(self) -> str:
        return f"Wasserstein(n_samples={self.n_samples}, output={self.output!r}, seed={self.seed})"
