"""Collision-avoidance leaf (``collision_rmp``): keep every control sphere clear of every obstacle."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rmp.errors import InvalidGain
from rmp.geometry.primitives import Primitive
from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.sphere_distance import SphereObstacleDistance


class DistancePolicy(Leaf):
    r"""The 1-D collision policy shared by the obstacle and self-collision leaves.

    For a clearance ``x`` [m] (clamped to ``x_+ = max(x, 0)``) with velocity ``x_dot`` and the gate
    ``s = sigmoid(x_dot / l)`` (``l = damping_velocity_gate_length_scale`` [m/s]; ``s -> 1`` when separating):

    - acceleration ``a = eta_rep exp(-x_+ / sigma_rep) - (1 - s) eta_damp x_dot / (x_+ / sigma_d + eps)``
      (``eta_rep = repulsion_gain`` [m/s^2], ``sigma_rep = repulsion_std_dev`` [m],
      ``eta_damp = damping_gain`` [1/s], ``sigma_d = damping_std_dev`` [m], ``eps = damping_robustness_eps``);
    - metric ``M = (1 - s) mu / (x_+ / sigma_m + eps_m) (1 - x_+ / r)^2`` for ``x <= r``, else ``0``
      (``mu = metric_scalar``, ``sigma_m = metric_exploder_std_dev`` [m], ``eps_m = metric_exploder_eps``,
      ``r = metric_modulation_radius`` [m]).

    Pairs farther than ``r`` carry no metric and are dropped by the task map before any Jacobian is formed.
    """

    vectorized = True
    defaults = {
        "repulsion_gain": 800.0,
        "repulsion_std_dev": 0.01,
        "damping_gain": 50.0,
        "damping_std_dev": 0.04,
        "damping_robustness_eps": 1e-2,
        "damping_velocity_gate_length_scale": 0.01,
        "metric_scalar": 10000.0,
        "metric_exploder_std_dev": 0.02,
        "metric_exploder_eps": 1e-3,
        "metric_modulation_radius": 0.5,
    }

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Repulsion plus gated damping, barrier metric modulated to zero at the radius."""
        return barrier_policy(
            x,
            xd,
            self.repulsion_gain,
            self.repulsion_std_dev,
            self.damping_gain,
            self.damping_std_dev,
            self.damping_robustness_eps,
            self.damping_velocity_gate_length_scale,
            self.metric_scalar,
            self.metric_exploder_std_dev,
            self.metric_exploder_eps,
            self.metric_modulation_radius,
        )


@njit
def barrier_policy(
    x, xd, eta_rep, sigma_rep, eta_damp, sigma_d, eps_d, gate_scale, mu, sigma_m, eps_m, radius
):
    """:meth:`DistancePolicy.policy` for clearances ``x`` and velocities ``xd`` (P, 1).

    Returns ``a`` (P, 1) and ``M`` (P, 1, 1).
    """
    P = x.shape[0]
    a, M = np.empty((P, 1)), np.empty((P, 1, 1))
    for p in range(P):
        x_plus, v = max(x[p, 0], 0.0), xd[p, 0]
        gate = 0.5 - 0.5 * math.tanh(v * (0.5 / gate_scale))  # 1 - sigmoid(v / l)
        a[p, 0] = eta_rep * math.exp(x_plus * (-1.0 / sigma_rep)) - (eta_damp * gate * v) / (
            x_plus * (1.0 / sigma_d) + eps_d
        )
        ramp = max(1.0 - x_plus * (1.0 / radius), 0.0)
        M[p, 0, 0] = (mu * gate * ramp * ramp) / (x_plus * (1.0 / sigma_m) + eps_m)
    return a, M


class CollisionAvoidance(DistancePolicy):
    r"""Repel the robot's control spheres from obstacles, all sphere/obstacle pairs at once.

    Obstacles are primitives (:mod:`rmp.geometry.primitives`), meshes (:class:`rmp.geometry.Mesh`) and point
    clouds (:class:`rmp.geometry.PointCloud`), in any mix.

    Task map: the clearances ``x_so = phi_o(c_s) - r_s`` of :class:`rmp.maps.SphereObstacleDistance` (Jacobian
    ``n^T J_c``, exact curvature for obstacles translating at constant velocity); policy: see
    :class:`DistancePolicy`. Obstacles may move: call :meth:`update` each control step.

    After each step, ``last_min_distance`` is the smallest clearance [m] over all pairs and
    ``closest_obstacle`` the index of the obstacle it belongs to.
    """

    name = "collision_rmp"
    #: its task values are clearances [m]: the constrained resolver may keep their approach brakeable
    braking = True
    search_space = {
        "repulsion_gain": (200.0, 3200.0),
        "damping_gain": (12.0, 200.0),
        "metric_scalar": (2500.0, 40000.0),
    }

    def __init__(self, obstacles: Sequence[Primitive] = (), spheres=None, weight: float = 1.0, **params):
        self._spheres = spheres
        super().__init__(SphereObstacleDistance(None, obstacles), weight, **params)
        self.map.cutoff = self.metric_modulation_radius

    def bind(self, robot, kinematics) -> None:
        """Use the robot's control spheres unless others were given."""
        self.map.spheres = robot.spheres if self._spheres is None else self._spheres
        super().bind(robot, kinematics)

    def update(self, obstacles: Sequence[Primitive]) -> None:
        """Replace the obstacles (for moving obstacles, each control step; a new cloud each sensor frame).

        Meshes and clouds keep what they built (distance grid, voxel index): passing the same objects again
        rebuilds nothing.
        """
        self.map.set_obstacles(obstacles)

    def move_obstacle(self, index: int, obstacle: Primitive) -> None:
        """Replace obstacle ``index`` by ``obstacle``, typically ``leaf.obstacles[index].moved(p, v)``.

        The same as :meth:`update` with the list that has ``obstacle`` at ``index``, and the same steps bit
        for bit, but for a primitive replaced by one of the same kind (meshes and clouds may be among the
        others) it writes one packed row in place (in the flow's compiled program too) instead of repacking
        every obstacle: how to move tracked obstacles at the control rate.

        Raises:
            rmp.errors.InvalidGain: if ``index`` is not an obstacle's index (the message gives the range).

        """
        count = len(self.map.all_obstacles)
        if not 0 <= index < count:
            raise InvalidGain(f"{self.name}: no obstacle {index}; valid indices: 0..{count - 1}")
        if self.map.replace_obstacle(index, obstacle):
            if self._source is not None:
                self._source.moved(self, index)
            return
        obstacles = list(self.map.all_obstacles)
        obstacles[index] = obstacle
        self.update(obstacles)

    @property
    def obstacles(self) -> list:
        """The current obstacles, in the order given."""
        return self.map.all_obstacles

    @property
    def last_min_distance(self) -> float:
        """Smallest sphere/obstacle clearance of the last step [m] (``inf`` without obstacles)."""
        return self.map.min_distance

    @property
    def closest_obstacle(self) -> int | None:
        """Index of the obstacle nearest to the robot at the last step."""
        return None if self.map.min_pair is None else int(self.map.min_pair[1])
