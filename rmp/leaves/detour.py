"""Detour leaf (``detour_rmp``).

Near an obstacle that blocks the way to the target, propose the ways around (left, right, over, under).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rmp.distributions import Samples
from rmp.errors import InvalidGain, ShapeError
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.geometry.primitives import Primitive
from rmp.leaves.base import Leaf
from rmp.leaves.proposals import blocked, open_ways, ways_around
from rmp.maps.frame_position import FramePosition


class Detour(Leaf):
    r"""A multimodal proposal of accelerations that goes around a blocking obstacle.

    Task map: the frame position ``x`` (3,) (:class:`rmp.maps.FramePosition`). The ways around (left, right,
    over, under relative to the goal direction, slid along the nearest obstacle's surface; labels ``0..3``)
    and when each is open are those of :mod:`rmp.leaves.proposals` (``ways = 2`` keeps left and right only):

    - *active* only while the straight segment from ``x`` toward the target (its first ``activation_distance``
      [m]) passes closer than ``clearance`` [m] to an obstacle; otherwise the policy returns ``None`` and the
      leaf contributes nothing;
    - a way is *open* unless a probe along it (``probe_length`` [m]) comes closer to an obstacle than
      ``probe_ratio`` times the tool's present clearance or dips below ``floor`` [m];
    - accelerations: ``K = n_samples`` samples ``y_k = (k_t - k_d t_k . x_dot) t_k + s eps_k``, ``t_k`` the
      direction of sample ``k``'s way, split evenly between the open ways (``Samples.labels`` = the way's
      label), ``k_t = accel_gain`` [m/s^2], ``k_d = accel_d_gain`` [1/s], ``eps_k ~ N(0, I)`` from a
      generator seeded by ``seed``, ``s = sample_std`` [m/s^2];
    - metric ``M = mu mean_w t_w t_w^T`` over the open ways (``mu = metric_scalar``).

    With ``side = +1`` (left) or ``side = -1`` (right) the leaf is deterministic instead: it always turns
    that way (the Dirac at ``(k_t - k_d t . x_dot) t``), whatever the probes say. Deterministic resolvers see
    the samples' mean, which nearly vanishes when opposite ways are open: only a stochastic resolver makes use
    of the modes.
    """

    name = "detour_rmp"
    defaults = {
        "accel_gain": 60.0,
        "accel_d_gain": 10.0,
        "metric_scalar": 10000.0,
        "activation_distance": 0.3,
        "clearance": 0.04,
        "probe_length": 0.3,
        "probe_ratio": 0.5,
        "floor": 0.0,
        "sample_std": 3.0,
        "n_samples": 32,
        "side": 0,
        "ways": 2,
        "min_slide": 0.3,
    }

    def __init__(
        self,
        frame: str,
        target,
        obstacles: Sequence[Primitive] = (),
        up=(0.0, 0.0, 1.0),
        seed: int = 0,
        weight: float = 1.0,
        **params,
    ):
        super().__init__(FramePosition(frame), weight, **params)
        if self.side not in (-1, 0, 1):
            raise InvalidGain(
                f"{self.name}: side must be -1, 0 (every way, stochastic) or +1; got {self.side!r}"
            )
        if self.ways not in (2, 4):
            raise InvalidGain(
                f"{self.name}: ways must be 2 (left, right) or 4 (and over, under); got {self.ways!r}"
            )
        if int(self.n_samples) < 2:
            raise InvalidGain(f"{self.name}: n_samples must be >= 2, got {self.n_samples}")
        self.side = int(self.side)
        self.ways = int(self.ways)
        self.up = np.asarray(up, dtype=float)
        self.rng = np.random.default_rng(seed)
        self.set_target(target)
        self.update(obstacles)
        self.open_sides: tuple[int, ...] = ()

    def set_target(self, position) -> None:
        """Move the target (3,) [m]."""
        position = np.asarray(position, dtype=float)
        if position.shape != (3,):
            raise ShapeError("Detour.target", (3,), position.shape)
        self.target = position

    def update(self, obstacles: Sequence[Primitive]) -> None:
        """Replace the obstacles."""
        self.obstacles = ObstacleSet(obstacles)

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Samples around the open ways, or ``None`` when nothing blocks the way."""
        self.open_sides = ()
        if len(self.obstacles) == 0:
            return None
        stuck, g, _ = blocked(x[None], self.target, self.obstacles, self.activation_distance, self.clearance)
        if not stuck[0]:
            return None
        T, ok = ways_around(x[None], g, self.obstacles, self.up, self.min_slide)
        T, ok = T[0], ok[0]
        ok[self.ways :] = False
        if self.side:
            way = 0 if self.side > 0 else 1
            ways = (way,) if ok[way] else ()
        else:
            opened = open_ways(
                x[None], T[None], ok[None], self.obstacles, self.probe_length, self.probe_ratio, self.floor
            )[0]
            ways = tuple(int(w) for w in np.flatnonzero(opened))
        self.open_sides = ways
        if not ways:
            return None
        M = sum(np.outer(T[w], T[w]) for w in ways) * (self.metric_scalar / len(ways))
        if self.side:
            t = T[ways[0]]
            return self.accel_gain * t - self.accel_d_gain * float(t @ xd) * t, M
        K = int(self.n_samples)
        labels = np.array(ways)[np.arange(K) % len(ways)]
        t = T[labels]  # (K, 3)
        y = t * (self.accel_gain - self.accel_d_gain * (t @ xd))[:, None]
        y += self.sample_std * self.rng.standard_normal((K, 3))
        return Samples(y, labels), M
