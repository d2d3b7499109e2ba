"""Damping leaf (``damping_rmp``): joint-space damping that keeps the resolve well-posed."""

from __future__ import annotations

import numpy as np

from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.joints import JointSpace


class Damping(Leaf):
    r"""Damp every joint.

    Task map: ``x = q``, ``J = I``. Acceleration ``a = -k_d q_dot`` (``k_d = accel_d_gain`` [1/s]);
    metric ``M = mu I`` (``mu = metric_scalar``). Its metric also bounds the root metric away from singular.
    """

    name = "damping_rmp"
    search_space = {"accel_d_gain": (5.0, 80.0)}
    vectorized = True
    defaults = {"accel_d_gain": 20.0, "metric_scalar": 1.0}

    def __init__(self, weight: float = 1.0, **params):
        super().__init__(JointSpace(), weight, **params)

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Pure damping with an isotropic metric."""
        return damping_policy(xd, self.accel_d_gain, self.metric_scalar)


@njit
def damping_policy(xd, k_d, mu):
    """``a = -k_d xd`` (1, n), ``M = mu I`` (1, n, n)."""
    n = xd.shape[1]
    M = np.zeros((1, n, n))
    for i in range(n):
        M[0, i, i] = mu
    return -k_d * xd, M
