"""Joint velocity cap leaf (``joint_velocity_cap_rmp``): brake joints that approach their velocity limit."""

from __future__ import annotations

import numpy as np

from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.joints import JointSpace


class JointVelocityCap(Leaf):
    r"""Brake each joint whose speed enters the band below its cap, with a barrier-like metric.

    Task map: ``x = q`` (nv,), ``J = I``. Cap ``v_c = max_velocity_ratio * v_max`` [rad/s], band width
    ``delta = velocity_damping_region`` [rad/s]; per joint, the excess over the band's start
    ``e = max(|q_dot| - (v_c - delta), 0)`` [rad/s] and the ramp ``g = min(e / delta, 1)``:

    - acceleration ``a = -k e sign(q_dot)`` (``k = damping_gain`` [1/s]): a brake proportional to the excess,
      which keeps growing beyond the cap;
    - metric ``M = w diag(g^2 / (1 - g + eps))`` (``w = metric_weight``, ``eps = metric_exploder_eps``): zero
      below the band, growing steeply across it, ``w / eps`` at and beyond the cap, so that near the cap the
      brake overrides the other leaves on that joint.
    """

    name = "joint_velocity_cap_rmp"
    search_space = {"damping_gain": (25.0, 400.0)}
    vectorized = True
    defaults = {
        "max_velocity_ratio": 0.9,
        "velocity_damping_region": 0.3,
        "damping_gain": 100.0,
        "metric_weight": 100.0,
        "metric_exploder_eps": 1e-3,
    }

    def __init__(self, weight: float = 1.0, **params):
        super().__init__(JointSpace(), weight, **params)

    def bind(self, robot, kinematics) -> None:
        """Take the velocity limits from the robot."""
        super().bind(robot, kinematics)
        self.v_cap = self.max_velocity_ratio * np.asarray(robot.v_max, dtype=float)

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Excess-proportional brake with a diagonal barrier metric (see the class docstring)."""
        return cap_policy(
            xd,
            self.v_cap,
            self.velocity_damping_region,
            self.damping_gain,
            self.metric_weight,
            self.metric_exploder_eps,
        )


@njit
def cap_policy(xd, v_cap, delta, k, w, eps):
    """:meth:`JointVelocityCap.policy` for joint velocities ``xd`` (1, n): ``a`` (1, n), ``M`` (1, n, n)."""
    n = xd.shape[1]
    a, M = np.empty((1, n)), np.zeros((1, n, n))
    for i in range(n):
        v = xd[0, i]
        excess = max(abs(v) - (v_cap[i] - delta), 0.0)
        g = min(excess / delta, 1.0)
        a[0, i] = -k * excess * (1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0))
        M[0, i, i] = w * g * g / (1.0 - g + eps)
    return a, M
