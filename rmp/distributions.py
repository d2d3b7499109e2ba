"""Distributions a stochastic leaf may return instead of one task acceleration.

A leaf's ``policy(x, x_dot)`` returns ``(a, M)``; a stochastic leaf returns a distribution as ``a``:

- :class:`Samples`: ``K`` task accelerations ``y`` (K, m), optionally with an integer ``labels`` (K,) saying
  which mode each sample belongs to (the Wasserstein resolver's ``"mode"`` output groups the support by them);
- :class:`Gaussian`: ``mean`` (m,) and ``covariance`` (m, m), sampled by the resolver's seeded generator.

Deterministic resolvers use the distribution's mean, so a stochastic leaf is a plain RMP to them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rmp.errors import InvalidGain, NonFiniteError, ShapeError
from rmp.kernels.checks import finite, finite2


class Samples(NamedTuple):
    """An empirical distribution of task accelerations ``y`` (K, m).

    Uniform weights, optional mode labels (K,).
    """

    y: np.ndarray
    labels: np.ndarray | None = None

    @property
    def mean(self) -> np.ndarray:
        """The sample mean (m,)."""
        return self.y.mean(axis=0)

    def draw(self, count: int, rng: np.random.Generator) -> Samples:
        """The samples themselves.

        They are already an empirical measure; ``count`` and ``rng`` are unused.
        """
        return self


class Gaussian(NamedTuple):
    """A Gaussian over task accelerations: ``mean`` (m,), ``covariance`` (m, m) symmetric PSD.

    ``factor``, if given, is a lower-triangular ``L`` with ``L L^T = covariance`` (a leaf whose covariance
    does not change computes it once); ``None`` means it is computed at each draw.
    """

    mean: np.ndarray
    covariance: np.ndarray
    factor: np.ndarray | None = None

    def draw(self, count: int, rng: np.random.Generator) -> Samples:
        """``count`` samples from the Gaussian with generator ``rng``."""
        factor = gaussian_factor(self.covariance) if self.factor is None else self.factor
        return Samples(self.mean + rng.standard_normal((count, len(self.mean))) @ factor.T)


def gaussian_factor(covariance: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of ``covariance + 1e-12 I`` (PSD covariances get a tiny ridge)."""
    return np.linalg.cholesky(covariance + 1e-12 * np.eye(len(covariance)))


Distribution = Samples | Gaussian


def check_distribution(
    value: Distribution, m: int, who: str, trusted_covariance: bool = False
) -> Distribution:
    """Validate shapes and values of a leaf's distribution over ``m``-dimensional task accelerations.

    ``trusted_covariance`` skips the symmetric-PSD test of a Gaussian's covariance (for leaves that validated
    a fixed covariance once, like :class:`rmp.leaves.Noisy`); shapes and finiteness are always checked.

    Raises:
        ShapeError, NonFiniteError, InvalidGain: naming ``who`` (the leaf).

    """
    if isinstance(value, Samples):
        y = np.asarray(value.y, dtype=float)
        if y.ndim != 2 or y.shape[1] != m or y.shape[0] < 1:
            raise ShapeError(f"{who}: samples", ("K", m), y.shape)
        if not finite(y):
            raise NonFiniteError(f"{who}: samples are not finite")
        labels = None if value.labels is None else np.asarray(value.labels, dtype=int)
        if labels is not None and labels.shape != (y.shape[0],):
            raise ShapeError(f"{who}: sample labels", (y.shape[0],), labels.shape)
        return Samples(y, labels)
    if isinstance(value, Gaussian):
        mean, cov = np.asarray(value.mean, dtype=float), np.asarray(value.covariance, dtype=float)
        if mean.shape != (m,) or cov.shape != (m, m):
            raise ShapeError(f"{who}: Gaussian mean/covariance", ((m,), (m, m)), (mean.shape, cov.shape))
        if not finite2(mean, cov):
            raise NonFiniteError(f"{who}: Gaussian is not finite")
        if not trusted_covariance and (not np.allclose(cov, cov.T) or np.linalg.eigvalsh(cov).min() < -1e-12):
            raise InvalidGain(f"{who}: covariance must be symmetric positive semi-definite")
        return Gaussian(mean, cov, value.factor)
    raise InvalidGain(
        f"{who}: a distribution must be rmp.distributions.Samples or Gaussian, got {type(value).__name__}"
    )
