"""Body detour leaf (``body_detour_rmp``): ways around an obstacle for the arm's body points.

The tool's :class:`~rmp.leaves.Detour` gets the tool past a wall; the elbow and forearm may still stop at the
wall's edge. This leaf proposes the same four ways (:mod:`rmp.leaves.proposals`) for the body points that are
blocked, all turning the same way in one sample, so that the whole arm follows the tool around.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rmp.distributions import Samples
from rmp.errors import InvalidGain, ShapeError
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.geometry.primitives import Primitive
from rmp.kinematics import Kinematics
from rmp.leaves.base import Leaf, LeafTerms
from rmp.leaves.proposals import blocked, open_ways, ways_around
from rmp.maps.base import TaskState
from rmp.maps.stacked_points import StackedPoints


def body_points(robot, kinematics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The control spheres of the moving body from the elbow on, from the robot's sphere model.

    Every control sphere attached to a joint ``j >= 3`` (Pinocchio's numbering; joints 1 and 2 turn the base
    and the shoulder, whose spheres hardly move sideways): the elbow, forearm, wrist and hand, whatever the
    arm.

    Returns:
        ``(joints (P,), offsets in the joint frames (P, 3) [m], radii (P,) [m])``.

    """
    spheres = robot.spheres
    joints, offsets = kinematics.attach(spheres.frame_ids, spheres.centers)
    keep = joints >= 3
    return joints[keep], offsets[keep], np.asarray(spheres.radii, dtype=float)[keep]


class BodyDetour(Leaf):
    r"""A multimodal proposal for the blocked body points: every blocked point goes around the same way.

    Task map: the stacked centres ``x = (p_1; ...; p_P)`` (``3P``,) of the body spheres of
    :func:`body_points` (radii ``rho_j``; :class:`rmp.maps.StackedPoints`, Jacobian the stacked point
    Jacobians). Sphere ``j`` is *engaged* when its surface is within ``engage_distance`` [m] of an obstacle
    and the straight way of its centre toward the target (the first ``activation_distance`` [m]) passes
    closer than ``clearance + rho_j`` [m] to one. Way ``w`` (left, right,
    over, under relative to each point's goal direction, slid along its nearest obstacle:
    :mod:`rmp.leaves.proposals`) is open when it is open for every engaged point. With ``t_jw`` point
    ``j``'s direction of way ``w``:

    - accelerations: ``K = n_samples`` samples split evenly between the open ways (``Samples.labels`` = the
      way), block ``j`` of sample ``k`` is ``(k_t - k_d t_jk . x_dot_j) t_jk + s eps_jk`` for an engaged
      point and ``0`` otherwise (``k_t = accel_gain`` [m/s^2], ``k_d = accel_d_gain`` [1/s],
      ``s = sample_std`` [m/s^2], ``eps ~ N(0, I)`` seeded by ``seed``);
    - metric: block diagonal, block ``j`` is ``mu mean_w t_jw t_jw^T`` over the open ways for an engaged point
      (``mu = metric_scalar``) and ``0`` otherwise (the leaf says nothing about the other points).

    The policy returns ``None`` (the leaf is off) when no point is engaged or no way is open for all of them,
    and while a body sphere's centre is within ``release_distance`` [m] of the target: the hand is there, and
    the target and collision leaves finish the approach (a way around would only push the arm off it, since
    near the target the body points' straight ways toward it run along the obstacles the target sits among).
    In a flow step the leaf's task keeps only the ``3E`` rows of its ``E`` engaged points (:meth:`evaluate`):
    the other rows carry a zero metric, so the pullback is the same and the resolver works in ``3E``
    dimensions rather than ``3P``.
    """

    name = "body_detour_rmp"
    vectorized = False
    defaults = {
        "accel_gain": 40.0,
        "accel_d_gain": 10.0,
        "metric_scalar": 5000.0,
        "activation_distance": 0.3,
        "clearance": 0.05,
        "engage_distance": 0.05,
        "probe_length": 0.2,
        "probe_ratio": 0.5,
        "floor": 0.0,
        "sample_std": 2.0,
        "n_samples": 32,
        "min_slide": 0.3,
        "ways": 4,
        "release_distance": 0.12,
    }

    def __init__(
        self,
        target,
        obstacles: Sequence[Primitive] = (),
        up=(0.0, 0.0, 1.0),
        seed: int = 0,
        weight: float = 1.0,
        **params,
    ):
        super().__init__(StackedPoints([], np.zeros((0, 3))), weight, **params)
        if int(self.n_samples) < 2:
            raise InvalidGain(f"{self.name}: n_samples must be >= 2, got {self.n_samples}")
        if self.ways not in (2, 4):
            raise InvalidGain(
                f"{self.name}: ways must be 2 (left, right) or 4 (and over, under); got {self.ways!r}"
            )
        self.ways = int(self.ways)
        self.up = np.asarray(up, dtype=float)
        self.rng = np.random.default_rng(seed)
        self.set_target(target)
        self.update(obstacles)
        self.engaged = np.zeros(0, dtype=bool)
        self.open_ways: tuple[int, ...] = ()

    def bind(self, robot, kinematics) -> None:
        """Pick the body points of ``robot`` (:func:`body_points`) and bind the map."""
        joints, offsets, self.radii = body_points(robot, kinematics)
        self.map = StackedPoints(joints, offsets)
        super().bind(robot, kinematics)

    def set_target(self, position) -> None:
        """Move the target (3,) [m]."""
        position = np.asarray(position, dtype=float)
        if position.shape != (3,):
            raise ShapeError("BodyDetour.target", (3,), position.shape)
        self.target = position

    def update(self, obstacles: Sequence[Primitive]) -> None:
        """Replace the obstacles."""
        self.obstacles = ObstacleSet(obstacles)

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Samples around the ways open for every engaged point (all ``3P`` coordinates), or ``None``."""
        out = self._engaged_policy(x, xd)
        if out is None:
            return None
        samples, M, rows = out
        P3, K = x.shape[0], samples.y.shape[0]
        y, full = np.zeros((K, P3)), np.zeros((P3, P3))
        y[:, rows] = samples.y
        full[np.ix_(rows, rows)] = M
        return Samples(y, samples.labels), full

    def evaluate(self, kinematics: Kinematics) -> LeafTerms:
        """The task state and the policy, restricted to the coordinates of the engaged points.

        The other points' rows carry a zero metric (:meth:`policy`), so leaving them out of the task changes
        no pulled-back force or metric; it keeps the leaf's dimension, and the resolver's cost, to ``3E``
        for ``E`` engaged points instead of ``3P``.
        """
        task = self._task(kinematics)
        out = self._engaged_policy(task.x[0], task.xd[0]) if task.x.shape[1] else None
        if out is None:
            terms = self._inactive(task)
        else:
            samples, M, rows = out
            sub = TaskState(task.x[:, rows], task.xd[:, rows], task.J[:, rows], task.Jdv[:, rows])
            terms = self._stochastic(sub, (samples, M), 1, len(rows))
        self._last, self._last_stamp = terms, kinematics.stamp
        return terms

    def _released(self, p: np.ndarray) -> bool:
        """Whether a body point ``p`` (P, 3) [m] is within ``release_distance`` of the target."""
        offset = p - self.target
        return bool(np.einsum("pi,pi->p", offset, offset).min() < self.release_distance**2)

    def _engaged_policy(self, x: np.ndarray, xd: np.ndarray):
        """``(samples (K, 3E), metric (3E, 3E), rows (3E,))`` of the engaged points, or ``None``."""
        self.open_ways = ()
        P = x.shape[0] // 3
        if len(self.obstacles) == 0 or P == 0:
            return None
        p, pd = x.reshape(P, 3), xd.reshape(P, 3)
        near = self.obstacles.distances(p).min(axis=1) - self.radii < self.engage_distance
        if not near.any() or self._released(p):
            self.engaged = np.zeros(P, dtype=bool)
            return None
        reach, limit = self.activation_distance, self.clearance + self.radii
        stuck, g, _ = blocked(p, self.target, self.obstacles, reach, limit)
        engaged = near & stuck
        self.engaged = engaged
        if not engaged.any():
            return None
        e = np.flatnonzero(engaged)
        T, ok = ways_around(p[e], g[e], self.obstacles, self.up, self.min_slide)
        ok[:, self.ways :] = False
        opened = open_ways(p[e], T, ok, self.obstacles, self.probe_length, self.probe_ratio, self.floor)
        ways = np.flatnonzero(opened.all(axis=0))
        self.open_ways = tuple(int(w) for w in ways)
        if not len(ways):
            return None
        E, K = len(e), int(self.n_samples)
        Tw = T[:, ways]  # (E, W, 3)
        blocks = np.einsum("ewi,ewj->eij", Tw, Tw) * (self.metric_scalar / len(ways))  # (E, 3, 3)
        M = np.zeros((E, 3, E, 3))
        M[np.arange(E), :, np.arange(E), :] = blocks
        labels = ways[np.arange(K) % len(ways)]
        t = T[:, labels].transpose(1, 0, 2)  # (K, E, 3)
        speed = np.einsum("kej,ej->ke", t, pd[e])
        y = t * (self.accel_gain - self.accel_d_gain * speed)[:, :, None]
        y += self.sample_std * self.rng.standard_normal((K, E, 3))
        rows = (3 * e[:, None] + np.arange(3)).reshape(-1)
        return Samples(y.reshape(K, 3 * E), labels), M.reshape(3 * E, 3 * E), rows
