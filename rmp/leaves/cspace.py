"""Configuration-space target leaf (``cspace_target_rmp``).

A posture in the null space of the other leaves.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.errors import ShapeError
from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.joints import JointSpace


class CSpaceTarget(Leaf):
    r"""Pull the joints toward a posture ``q*`` (the robot's home by default) with a small metric.

    Task map: ``x = q`` (nv,), ``J = I``, ``Jdot q_dot = 0``. With ``e = q* - q``:
    acceleration ``a = k_p e / max(1, |e| / r) - k_d q_dot`` (``k_p = position_gain`` [1/s^2],
    ``k_d = damping_gain`` [1/s], ``r = robust_position_term_thresh`` [rad]: the position term stops growing
    past ``r``); metric ``M = mu I`` (``mu = metric_scalar``), small so that the posture only fills the null
    space.
    """

    name = "cspace_target_rmp"
    search_space = {"position_gain": (5.0, 120.0), "damping_gain": (3.0, 60.0)}
    vectorized = True
    defaults = {
        "position_gain": 30.0,
        "damping_gain": 15.0,
        "metric_scalar": 1.0,
        "robust_position_term_thresh": 0.5,
    }

    def __init__(self, posture=None, weight: float = 1.0, **params):
        super().__init__(JointSpace(), weight, **params)
        self._posture = None if posture is None else np.asarray(posture, dtype=float)

    def bind(self, robot, kinematics) -> None:
        """Default the posture to ``robot.home``."""
        super().bind(robot, kinematics)
        posture = robot.home if self._posture is None else self._posture
        if posture.shape != (kinematics.model.nq,):
            raise ShapeError("CSpaceTarget.posture", (kinematics.model.nq,), posture.shape)
        self.posture = posture.copy()

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Robust spring-damper toward the posture, isotropic metric."""
        return posture_policy(
            self.posture,
            x,
            xd,
            self.position_gain,
            self.damping_gain,
            self.metric_scalar,
            self.robust_position_term_thresh,
        )


@njit
def posture_policy(posture, x, xd, k_p, k_d, mu, threshold):
    """:meth:`CSpaceTarget.policy` for ``x``, ``xd`` (1, n): ``a`` (1, n), ``M = mu I`` (1, n, n)."""
    n = x.shape[1]
    squared = 0.0
    for i in range(n):
        squared += (posture[i] - x[0, i]) ** 2
    gain = k_p / max(1.0, math.sqrt(squared) / threshold)
    a, M = np.empty((1, n)), np.zeros((1, n, n))
    for i in range(n):
        a[0, i] = gain * (posture[i] - x[0, i]) - k_d * xd[0, i]
        M[0, i, i] = mu
    return a, M
