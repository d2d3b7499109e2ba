"""Self-collision leaf (``self_collision_rmp``): keep the robot's links apart from each other."""

from __future__ import annotations

from rmp.leaves.base import LeafTerms
from rmp.leaves.collision import DistancePolicy
from rmp.maps.base import TaskState, empty_state
from rmp.maps.culled_distance import CulledPairDistance


class SelfCollisionAvoidance(DistancePolicy):
    r"""Repel link pairs of the robot from each other.

    Task map: the distances between the convex hulls of the link pairs left after the SRDF's disabled pairs,
    ``J = n^T (J_{w_b} - J_{w_a})`` (:class:`rmp.maps.CulledPairDistance`: a compiled broad phase of bounding
    capsules, then, in the same compiled call, GJK (EPA where they overlap) on the hull and box pairs it
    cannot rule out and their task terms; coal for touching pairs and other shapes. The tasks are those of
    :class:`rmp.maps.GeometryPairDistance`, which runs coal on every pair every step); policy: the same 1-D
    collision policy as :class:`rmp.leaves.CollisionAvoidance` (see
    :class:`~rmp.leaves.collision.DistancePolicy`), with a shorter default radius because neighbouring links
    sit close by design. Pairs farther than ``metric_modulation_radius`` carry no metric and are no tasks.

    Args:
        pairs: geometry name pairs to keep apart (default: ``robot.self_collision_pairs``).
        weight: the leaf's weight.
        task_map: a map of link pair distances to use instead, e.g.
            ``rmp.maps.GeometryPairDistance(robot.collision_model, robot.self_collision_pairs, cutoff=0.05)``
            (then ``pairs`` is ignored).
        **params: the policy's parameters (:class:`~rmp.leaves.collision.DistancePolicy`).

    """

    name = "self_collision_rmp"
    defaults = {**DistancePolicy.defaults, "metric_modulation_radius": 0.05, "metric_scalar": 1000.0}

    def __init__(self, pairs=None, weight: float = 1.0, task_map=None, **params):
        self._pairs = pairs
        self._given_map = task_map
        super().__init__(task_map, weight, **params)

    def bind(self, robot, kinematics) -> None:
        """Build the pair distance map on the robot's collision hulls (unless a map was given)."""
        if self._given_map is None:
            pairs = robot.self_collision_pairs if self._pairs is None else self._pairs
            self.map = CulledPairDistance(robot.collision_model, pairs, cutoff=self.metric_modulation_radius)
        super().bind(robot, kinematics)
        self._idle = super()._inactive(empty_state(1, kinematics.nv))

    def _inactive(self, task: TaskState) -> LeafTerms:
        """No pair within the radius (the common case): the same empty terms every step, made once."""
        return self._idle

    @property
    def last_min_distance(self) -> float:
        """Smallest link/link distance of the last step [m]."""
        return self.map.min_distance
