"""Joint-limit leaf (``joint_limit_rmp``): barrier-like repulsion from every joint's position limits."""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.joints import JointLimitDistance


class JointLimits(Leaf):
    r"""Keep each joint away from both its limits.

    Task map: ``x = [q - q_min; q_max - q]`` (one 1-D task per bound, :class:`rmp.maps.JointLimitDistance`),
    ``J = [I; -I]``. With ``x_+ = max(x, 0)`` and the velocity gate ``s = sigmoid(x_dot / l_v)``
    (``l_v = metric_velocity_gate_length_scale`` [rad/s]; ``s -> 1`` when moving away from the limit):

    - acceleration ``a = k_pot / (x_+ / l_pot + eps_pot) - (1 - s) k_damp x_dot``
      (``k_pot = accel_potential_gain`` [rad/s^2], ``l_pot = accel_potential_exploder_length_scale`` [rad],
      ``eps_pot = accel_potential_exploder_eps``, ``k_damp = accel_damper_gain`` [1/s]);
    - metric ``M = (1 - s) mu / (x_+ / l_m + eps_m)`` (``mu = metric_scalar``,
      ``l_m = metric_length_scale`` [rad], ``eps_m = metric_exploder_eps``): it grows without bound at the
      limit and vanishes when moving away.

    Joints with infinite limits, or limits wider than a full turn each way, are left out.
    """

    name = "joint_limit_rmp"
    search_space = {"accel_damper_gain": (50.0, 800.0)}
    vectorized = True
    defaults = {
        "metric_scalar": 1000.0,
        "metric_length_scale": 0.01,
        "metric_exploder_eps": 1e-3,
        "metric_velocity_gate_length_scale": 0.01,
        "accel_damper_gain": 200.0,
        "accel_potential_gain": 1.0,
        "accel_potential_exploder_length_scale": 0.1,
        "accel_potential_exploder_eps": 1e-2,
    }

    def __init__(self, q_min=None, q_max=None, weight: float = 1.0, **params):
        super().__init__(JointLimitDistance(q_min, q_max), weight, **params)

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Barrier acceleration and velocity-gated barrier metric per bound."""
        return limit_policy(
            x,
            xd,
            self.accel_potential_gain,
            self.accel_potential_exploder_length_scale,
            self.accel_potential_exploder_eps,
            self.accel_damper_gain,
            self.metric_scalar,
            self.metric_length_scale,
            self.metric_exploder_eps,
            self.metric_velocity_gate_length_scale,
        )


@njit
def limit_policy(x, xd, k_pot, l_pot, eps_pot, k_damp, mu, l_m, eps_m, gate_scale):
    """:meth:`JointLimits.policy` for bound distances ``x`` and velocities ``xd`` (P, 1)."""
    P = x.shape[0]
    a, M = np.empty((P, 1)), np.empty((P, 1, 1))
    for p in range(P):
        x_plus, v = max(x[p, 0], 0.0), xd[p, 0]
        gate = 0.5 - 0.5 * math.tanh(v * (0.5 / gate_scale))  # 1 - sigmoid(v / l_v)
        a[p, 0] = k_pot / (x_plus * (1.0 / l_pot) + eps_pot) - (k_damp * gate) * v
        M[p, 0, 0] = (mu * gate) / (x_plus * (1.0 / l_m) + eps_m)
    return a, M
