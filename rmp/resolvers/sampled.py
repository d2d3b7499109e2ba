"""Sampled resolver: one draw from every stochastic leaf, then the deterministic centroid (no barycenter)."""

from __future__ import annotations

import numpy as np

from rmp.algebra import regularized_solve
from rmp.resolvers.base import Problem


class Sampled:
    r"""Exploration noise without a barycenter: the baseline the Wasserstein resolver is compared against.

    Each step, every stochastic leaf ``i`` contributes one sample ``y_i`` of its distribution (a uniformly
    chosen one of its :class:`~rmp.distributions.Samples`, or a draw of its Gaussian) in place of its mean:
    ``qdd = A^+ (f + sum_i w_i J_i^T M_i (y_i - mean_i))``, solved as :class:`~rmp.Deterministic` does.

    Args:
        seed: seed of the generator that draws the samples.
        max_accel: largest norm of the command [rad/s^2].
        ridge: Tikhonov term added to the scaled metric.
        metric_scale: metric magnitude above which ``(f, A)`` is scaled down.

    """

    name = "sampled"

    def __init__(
        self, seed: int = 0, max_accel: float = 1000.0, ridge: float = 1e-6, metric_scale: float = 1e5
    ):
        self.seed, self.max_accel, self.ridge, self.metric_scale = (
            int(seed),
            float(max_accel),
            ridge,
            metric_scale,
        )
        self.rng = np.random.default_rng(self.seed)

    def bind(self, robot) -> None:
        """Nothing to take from the robot."""

    def resolve(self, problem: Problem) -> np.ndarray:
        """Deterministic resolve with one sample per stochastic leaf."""
        f = problem.f
        for _, leaf in problem.candidates():
            terms = leaf.last
            if terms is None or terms.distribution is None:
                continue
            y = terms.distribution.draw(1, self.rng).y
            sample = y[int(self.rng.integers(len(y)))]
            f = f + leaf.weight * (terms.task.J[0].T @ (terms.M[0] @ (sample - terms.a[0])))
        return regularized_solve(problem.M, f, self.metric_scale, self.ridge, self.max_accel)

    def __repr__(self) -> str:
        return f"Sampled(seed={self.seed})"
