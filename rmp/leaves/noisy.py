"""Exploration noise: turn any single-task leaf into a stochastic one."""

from __future__ import annotations

import numpy as np

from rmp.distributions import Gaussian, gaussian_factor
from rmp.errors import InvalidGain, ShapeError
from rmp.leaves.base import Leaf


class Noisy(Leaf):
    r"""Wrap a single-task leaf: same task map and metric, acceleration ``N(a, Sigma)``.

    ``covariance`` is a standard deviation ``sigma`` [task units/s^2] (``Sigma = sigma^2 I``), a vector of
    per-axis standard deviations, or a full (m, m) covariance. Deterministic resolvers see the mean ``a``;
    :class:`rmp.resolvers.Wasserstein` samples it.
    """

    vectorized = False
    trusted_covariance = True

    def __init__(self, leaf: Leaf, covariance, weight: float | None = None):
        if not isinstance(leaf, Leaf):
            raise InvalidGain(f"Noisy wraps an rmp.leaves.Leaf, got {type(leaf).__name__}")
        self.inner = leaf
        self.name = f"{leaf.name}+noise"
        self.vectorized = leaf.vectorized  # hand the task state over in the wrapped leaf's layout
        super().__init__(leaf.map, leaf.weight if weight is None else weight)
        self._covariance = covariance

    def bind(self, robot, kinematics) -> None:
        """Bind the wrapped leaf, and size the covariance to its task dimension."""
        self.inner.bind(robot, kinematics)
        super().bind(robot, kinematics)
        kinematics.compute(robot.home, np.zeros(kinematics.nv))
        m = self.map.compute(kinematics).x.shape[1]
        cov = np.asarray(self._covariance, dtype=float)
        if cov.ndim == 0:
            cov = float(cov) ** 2 * np.eye(m)
        elif cov.shape == (m,):
            cov = np.diag(cov**2)
        if cov.shape != (m, m) or not np.allclose(cov, cov.T) or np.linalg.eigvalsh(cov).min() < -1e-12:
            raise ShapeError(
                f"{self.name}: covariance (a std, m stds or a PSD m x m matrix)", (m, m), cov.shape
            )
        self.covariance = cov
        self.factor = gaussian_factor(cov)

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """The wrapped policy's metric, and a Gaussian around its acceleration.

        Takes the task state the way the wrapped leaf does (stacked ``(1, m)`` if it is vectorized).
        """
        out = self.inner.policy(x, xd)
        if out is None:
            return None
        return Gaussian(np.asarray(out[0], dtype=float).reshape(-1), self.covariance, self.factor), out[1]

    def check_task(self, task) -> None:
        """Let the wrapped leaf check the task it gets (on a node)."""
        self.inner.check_task(task)

    def set_target(self, *args, **kwargs) -> None:
        """Forward to the wrapped leaf."""
        self.inner.set_target(*args, **kwargs)
