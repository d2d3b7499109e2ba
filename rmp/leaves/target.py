"""Target leaf (``target_rmp``): drive a frame's origin to a goal position."""

from __future__ import annotations

import math

import numpy as np

from rmp.errors import ShapeError
from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.frame_position import FramePosition
from rmp.maps.node import Node


class Target(Leaf):
    r"""Attract a frame to ``position`` [m].

    Task map: ``x = p_frame(q)`` (3,), Jacobian the frame's linear Jacobian (:class:`rmp.maps.FramePosition`).
    With ``d = x* - x``:

    - acceleration ``a = k_p d / (|d| + eps) - k_d x_dot``
      (``k_p = accel_p_gain`` [m/s^2], ``k_d = accel_d_gain`` [1/s], ``eps = accel_norm_eps`` [m]): a
      soft-normalized attractor, bounded far away, linear within ``eps`` of the goal;
    - metric ``M = (beta b + 1 - beta) (alpha mu_near I + (1 - alpha) mu_far d_hat d_hat^T)``,
      ``alpha = (1 - alpha_min) exp(-|d|^2 / (2 l_alpha^2)) + alpha_min``, ``beta = exp(-|d|^2 / (2 l_b^2))``
      (``mu_near = max_metric_scalar``, ``mu_far = min_metric_scalar``,
      ``l_alpha = metric_alpha_length_scale``, ``alpha_min = min_metric_alpha``,
      ``b = proximity_metric_boost_scalar``, ``l_b = proximity_metric_boost_length_scale``): directional far
      from the goal, isotropic and boosted near it.

    ``frame`` may also be a single-task :class:`rmp.maps.Node` of any dimension ``m``: the same policy then
    drives the node's output to ``position`` (m,).
    """

    name = "target_rmp"
    vectorized = True
    defaults = {
        "accel_p_gain": 80.0,
        "accel_d_gain": 45.0,
        "accel_norm_eps": 0.04,
        "max_metric_scalar": 10000.0,
        "min_metric_scalar": 2500.0,
        "metric_alpha_length_scale": 0.05,
        "min_metric_alpha": 0.03,
        "proximity_metric_boost_scalar": 5.0,
        "proximity_metric_boost_length_scale": 0.02,
    }

    def __init__(self, frame: str | Node, position, weight: float = 1.0, offset=(0.0, 0.0, 0.0), **params):
        on_node = isinstance(frame, Node)
        super().__init__(frame if on_node else FramePosition(frame, offset), weight, **params)
        self._dim = None if on_node else 3
        self.set_target(position)

    def set_target(self, position) -> None:
        """Move the goal to ``position`` (3,) [m] (on a node, its output dimension)."""
        position = np.atleast_1d(np.asarray(position, dtype=float))
        expected = (self._dim or position.size,)
        if position.shape != expected:
            raise ShapeError("Target.position", expected, position.shape)
        self.position = position

    def check_task(self, task) -> None:
        """On a node: one task whose dimension is the goal's."""
        if task.count != 1 or task.x.shape[1] != self.position.size:
            raise ShapeError(
                f"{self.name} on {self.map!r}: task (P, m)", (1, self.position.size), task.x.shape
            )
        self._dim = task.x.shape[1]

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Soft-normalized attractor with a distance-dependent metric (see the class docstring)."""
        return target_policy(
            self.position,
            x,
            xd,
            self.accel_p_gain,
            self.accel_d_gain,
            self.accel_norm_eps,
            self.max_metric_scalar,
            self.min_metric_scalar,
            self.metric_alpha_length_scale,
            self.min_metric_alpha,
            self.proximity_metric_boost_scalar,
            self.proximity_metric_boost_length_scale,
        )


@njit
def target_policy(goal, x, xd, k_p, k_d, eps, mu_near, mu_far, l_alpha, alpha_min, boost_scalar, l_boost):
    """:meth:`Target.policy` for one point ``x``, ``xd`` (1, m): ``a`` (1, m), ``M`` (1, m, m)."""
    m = x.shape[1]
    d = np.empty(m)
    dd = 0.0
    for i in range(m):
        d[i] = goal[i] - x[0, i]
        dd += d[i] * d[i]
    norm = math.sqrt(dd)
    a, M = np.empty((1, m)), np.empty((1, m, m))
    gain = k_p / (norm + eps)
    for i in range(m):
        a[0, i] = gain * d[i] - k_d * xd[0, i]
    alpha = (1.0 - alpha_min) * math.exp(-dd / (2.0 * l_alpha**2)) + alpha_min
    beta = math.exp(-dd / (2.0 * l_boost**2))
    boost = beta * boost_scalar + 1.0 - beta
    directional = boost * (1.0 - alpha) * mu_far / max(dd, 1e-300)
    for i in range(m):
        for j in range(m):
            M[0, i, j] = d[i] * d[j] * directional
        M[0, i, i] += boost * alpha * mu_near
    return a, M
