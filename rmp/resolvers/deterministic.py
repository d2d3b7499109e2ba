"""Deterministic resolver: the metric-weighted least-squares centroid (classic RMPflow)."""

from __future__ import annotations

import numpy as np

from rmp.algebra import regularized_solve
from rmp.errors import InvalidGain
from rmp.resolvers.base import Problem


class Deterministic:
    r"""``qdd = argmin_qdd sum_i w_i |J_i qdd + Jdot_i q_dot - a_i|^2_{M_i} = A^+ f``.

    Solved by :func:`rmp.algebra.regularized_solve`: ``(f, A)`` scaled by ``1/max(1, max|A| / metric_scale)``,
    ridge ``ridge * I``, Cholesky, norm of ``qdd`` clamped to ``max_accel`` [rad/s^2].

    Args:
        max_accel: largest norm of the returned acceleration [rad/s^2] (``inf`` for no clamp).
        ridge: Tikhonov term added to the (scaled) metric.
        metric_scale: metric magnitude above which ``(f, A)`` is scaled down.

    """

    name = "deterministic"

    def __init__(self, max_accel: float = 1000.0, ridge: float = 1e-6, metric_scale: float = 1e5):
        for label, value in (("max_accel", max_accel), ("ridge", ridge), ("metric_scale", metric_scale)):
            if np.isnan(value) or value <= 0 or (label != "max_accel" and not np.isfinite(value)):
                raise InvalidGain(f"Deterministic.{label} must be a positive number, got {value}")
        self.max_accel, self.ridge, self.metric_scale = float(max_accel), float(ridge), float(metric_scale)

    def bind(self, robot) -> None:
        """Nothing to take from the robot."""

    def resolve(self, problem: Problem) -> np.ndarray:
        """Return ``A^+ f`` (regularized)."""
        return regularized_solve(problem.M, problem.f, self.metric_scale, self.ridge, self.max_accel)

    def __repr__(self) -> str:
        return (
            f"Deterministic(max_accel={self.max_accel}, ridge={self.ridge}, metric_scale={self.metric_scale})"
        )
