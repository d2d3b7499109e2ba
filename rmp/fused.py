"""The built-in leaves of a flow packed into one compiled program (the fast path of :class:`rmp.Flow`).

:class:`Plan` splits a flow's leaves, in order, into *runs*: consecutive built-in leaves on their own maps
(the kinds of :data:`FUSED`) become one call of :func:`rmp.kernels.fused.pullback_program`, and every other
leaf (a user leaf, a leaf on a :class:`rmp.maps.Node`, a stochastic or mesh/cloud leaf) keeps its own
:meth:`rmp.leaves.Leaf.pullback`. The order of the leaves, and so every sum, is unchanged: the fast path
gives the same root RMP, bit for bit.

Parameters are packed when the plan is made and again whenever a leaf attribute or a leaf's obstacles
change (:data:`rmp.maps.base.EDITS` counts the edits). After a fused step each fused leaf's ``last``
(:class:`rmp.leaves.LeafTerms`) is computed only if someone reads it.
"""

from __future__ import annotations

import numpy as np

from rmp.algebra import Pullback, solve_error
from rmp.geometry import distance
from rmp.kernels import fused as kernel
from rmp.kernels import solve
from rmp.leaves.collision import CollisionAvoidance
from rmp.leaves.cspace import CSpaceTarget
from rmp.leaves.damping import Damping
from rmp.leaves.joint_limits import JointLimits
from rmp.leaves.orientation import OrientationTarget
from rmp.leaves.self_collision import SelfCollisionAvoidance
from rmp.leaves.target import Target
from rmp.leaves.velocity_cap import JointVelocityCap
from rmp.maps.base import EDITS
from rmp.maps.culled_distance import CulledPairDistance
from rmp.maps.frame_axis import FrameAxes
from rmp.maps.frame_position import FramePosition
from rmp.maps.joints import JointLimitDistance, JointSpace
from rmp.maps.sphere_distance import SphereObstacleDistance

TARGET_GAINS = (
    "accel_p_gain",
    "accel_d_gain",
    "accel_norm_eps",
    "max_metric_scalar",
    "min_metric_scalar",
    "metric_alpha_length_scale",
    "min_metric_alpha",
    "proximity_metric_boost_scalar",
    "proximity_metric_boost_length_scale",
)
LIMIT_GAINS = (
    "accel_potential_gain",
    "accel_potential_exploder_length_scale",
    "accel_potential_exploder_eps",
    "accel_damper_gain",
    "metric_scalar",
    "metric_length_scale",
    "metric_exploder_eps",
    "metric_velocity_gate_length_scale",
)
BARRIER_GAINS = (
    "repulsion_gain",
    "repulsion_std_dev",
    "damping_gain",
    "damping_std_dev",
    "damping_robustness_eps",
    "damping_velocity_gate_length_scale",
    "metric_scalar",
    "metric_exploder_std_dev",
    "metric_exploder_eps",
    "metric_modulation_radius",
)


def _floats(*parts) -> np.ndarray:
    return np.concatenate([np.asarray(part, dtype=float).reshape(-1) for part in parts])


def _ints(*parts) -> np.ndarray:
    return np.concatenate([np.asarray(part, dtype=np.int64).reshape(-1) for part in parts])


def _gains(leaf, names) -> list[float]:
    return [getattr(leaf, name) for name in names]


def _target(leaf):
    m = leaf.map
    floats = _floats(leaf.weight, m._offsets[0], leaf.position, _gains(leaf, TARGET_GAINS))
    return kernel.TARGET, floats, _ints(m._joints[0])


def _axes(leaf):
    m = leaf.map
    gains = (leaf.accel_p_gain, leaf.accel_d_gain, leaf.metric_scalar)
    return (
        kernel.AXES,
        _floats(leaf.weight, m._rotation, leaf.goal, gains),
        _ints(m._joint, len(m._index), m._index),
    )


def _limits(leaf):
    m = leaf.map
    floats = _floats(leaf.weight, m.q_min, m.q_max, _gains(leaf, LIMIT_GAINS))
    return kernel.LIMITS, floats, _ints(len(m.index), m.index)


def _damping(leaf):
    index = leaf.map.index
    return (
        kernel.DAMPING,
        _floats(leaf.weight, leaf.accel_d_gain, leaf.metric_scalar),
        _ints(len(index), index),
    )


def _cspace(leaf):
    gains = (leaf.position_gain, leaf.damping_gain, leaf.metric_scalar, leaf.robust_position_term_thresh)
    index = leaf.map.index
    return (
        kernel.CSPACE,
        _floats(leaf.weight, leaf.posture, gains),
        _ints(len(index), index, len(leaf.posture)),
    )


def _velocity_cap(leaf):
    gains = (leaf.velocity_damping_region, leaf.damping_gain, leaf.metric_weight, leaf.metric_exploder_eps)
    index = leaf.map.index
    return (
        kernel.VELOCITY_CAP,
        _floats(leaf.weight, leaf.v_cap, gains),
        _ints(len(index), index, len(leaf.v_cap)),
    )


def _collision(leaf):
    m = leaf.map
    obstacles = m.obstacles
    floats = _floats(
        leaf.weight, m.cutoff, _gains(leaf, BARRIER_GAINS), m._radii, m._offsets, obstacles.params,
        obstacles.velocities,
    )  # fmt: skip
    assert len(floats) == _obstacle_rows(leaf)[1] + 3 * len(obstacles)  # the layout _obstacle_rows reads
    ints = _ints(len(m._radii), len(obstacles), -1, m._joints, obstacles.kinds)  # -1: pair offset, set later
    return kernel.COLLISION, floats, ints


def _obstacle_rows(leaf) -> tuple[int, int]:
    """Where obstacle 0's parameter row and velocity start in :func:`_collision`'s floats."""
    spheres, count = len(leaf.map._radii), len(leaf.map.obstacles)
    params = 2 + len(BARRIER_GAINS) + 4 * spheres  # weight, cutoff, gains, radii, offsets (3 per sphere)
    return params, params + distance.PARAMS * count


def _self_collision(leaf):
    m, h = leaf.map, leaf.map.hulls
    joints, ends, radii, first, second, threshold = m._broad[:6]
    joint_a, joint_b, cutoff = m._narrow[3], m._narrow[4], m._narrow[6]
    sizes = (len(joints), len(first), len(h.vertices), len(h.neighbours), h.table.shape[1])
    floats = _floats(
        leaf.weight, threshold, cutoff, _gains(leaf, BARRIER_GAINS), ends, radii, h.centres, h.vertices
    )
    ints = _ints(sizes, joints, first, second, joint_a, joint_b, h.hulls, h.table, h.neighbours, h.offsets)
    return kernel.SELF_COLLISION, floats, ints


#: leaf class -> (its map class, the packing function); a leaf fuses when both types match exactly
FUSED = {
    Target: (FramePosition, _target),
    OrientationTarget: (FrameAxes, _axes),
    JointLimits: (JointLimitDistance, _limits),
    Damping: (JointSpace, _damping),
    CSpaceTarget: (JointSpace, _cspace),
    JointVelocityCap: (JointSpace, _velocity_cap),
    CollisionAvoidance: (SphereObstacleDistance, _collision),
    SelfCollisionAvoidance: (CulledPairDistance, _self_collision),
}


def fusible(leaf) -> bool:
    """Whether ``leaf`` runs inside the compiled program (a built-in kind, exactly, on its own map)."""
    entry = FUSED.get(type(leaf))
    if entry is None or type(leaf.map) is not entry[0]:
        return False
    if type(leaf) is CollisionAvoidance:
        return not leaf.map._has_fields
    if type(leaf) is SelfCollisionAvoidance:
        return hasattr(leaf.map, "_broad")  # bound (a flow's leaves are)
    return True


def fusible_kinds() -> str:
    """The leaf classes that fuse (and batch), for error messages."""
    return ", ".join(sorted(cls.__name__ for cls in FUSED)) + " (CollisionAvoidance on primitives)"


class Plan:
    """The packed program of one flow's leaves (see the module docstring).

    Attributes:
        runs: ``("fused", start, stop)`` program ranges and ``("leaf", leaf)`` entries, in flow order.
        fused: the leaves inside the program, in order.
        general: the leaves outside it.
        general_indices: their indices among the flow's leaves (the only leaves that may bring a
            distribution: every fused kind is deterministic).
        stamp: the kinematics stamp of the last fused step (0 before any).

    """

    def __init__(self, leaves, kinematics):
        self.kinematics = kinematics
        self.leaves = list(leaves)
        self.fused = [leaf for leaf in self.leaves if fusible(leaf)]
        self.general = [leaf for leaf in self.leaves if not fusible(leaf)]
        self.general_indices = tuple(i for i, leaf in enumerate(self.leaves) if not fusible(leaf))
        self.runs: list[tuple] = []
        index = 0
        for leaf in self.leaves:
            if fusible(leaf):
                if self.runs and self.runs[-1][0] == "fused":
                    self.runs[-1] = ("fused", self.runs[-1][1], index + 1)
                else:
                    self.runs.append(("fused", index, index + 1))
                index += 1
            else:
                self.runs.append(("leaf", leaf))
        self.stamp = 0
        self.q = self.v = None
        for leaf in self.leaves:
            leaf._source = self if fusible(leaf) else None
        self.pack()

    @property
    def complete(self) -> bool:
        """Whether every leaf is inside the program."""
        return not self.general

    def _edited(self, leaf) -> int:
        return max(getattr(leaf, "_edited", 0), getattr(leaf.map, "_edited", 0))

    def pack(self) -> None:
        """Pack every fused leaf's current parameters into the program's arrays."""
        self.segments = [FUSED[type(leaf)][1](leaf) for leaf in self.fused]
        rows, fo, io, outputs, pair_size = [], 0, 0, 0, 0
        self._collisions, self._self_collisions = [], []
        self._obstacle_layout: dict[int, tuple[int, int, int]] = {}  # id(leaf) -> (entry, params, velocities)
        for kind, floats, ints in self.segments:
            out = 0
            if kind == kernel.SELF_COLLISION:
                out = outputs
                self._self_collisions.append((len(rows), out))
                outputs += 3
            if kind == kernel.COLLISION:
                leaf = self.fused[len(rows)]
                self._obstacle_layout[id(leaf)] = (len(rows), *(fo + at for at in _obstacle_rows(leaf)))
                ints[2] = pair_size
                out = outputs
                self._collisions.append((len(rows), out, pair_size, int(ints[0] * ints[1])))
                pair_size += int(ints[0] * ints[1])
                outputs += 3
            rows.append((kind, fo, io, out))
            fo, io = fo + len(floats), io + len(ints)
        self.program = np.array(rows, dtype=np.int64).reshape(-1, 4)
        self.F = _floats(np.zeros(0), *(floats for _, floats, _ in self.segments))
        self.I = _ints(np.zeros(0), *(ints for _, _, ints in self.segments))  # noqa: E741
        self.out = np.zeros(max(outputs, 1))
        self.pairs = np.zeros((max(pair_size, 1), 2), dtype=np.int64)
        self.packed = [self._edited(leaf) for leaf in self.fused]
        self.edits = EDITS[0]

    def refresh(self) -> None:
        """Repack the leaves edited since the last packing (in place when their sizes stay)."""
        for e, leaf in enumerate(self.fused):
            if self._edited(leaf) == self.packed[e]:
                continue
            if not fusible(leaf):
                raise Rebuild
            kind, floats, ints = FUSED[type(leaf)][1](leaf)
            _, old_floats, old_ints = self.segments[e]
            if len(floats) != len(old_floats) or len(ints) != len(old_ints):
                self.pack()
                return
            if kind == kernel.COLLISION:
                ints[2] = old_ints[2]
            _, fo, io, _ = self.program[e]
            self.F[fo : fo + len(floats)] = floats
            self.I[io : io + len(ints)] = ints
            self.segments[e] = (kind, floats, ints)
            self.packed[e] = self._edited(leaf)
        self.edits = EDITS[0]

    def moved(self, leaf, index: int) -> None:
        """Copy obstacle ``index`` of the fused collision ``leaf`` from its map into the program, in place.

        After :meth:`rmp.maps.SphereObstacleDistance.replace_obstacle`: the obstacle's parameter row and
        velocity are the only floats of the leaf's segment that change (the layout of :func:`_collision`).
        """
        e, params, velocities = self._obstacle_layout[id(leaf)]
        obstacles, width = leaf.map.obstacles, distance.PARAMS
        p, v = params + width * index, velocities + 3 * index
        row, velocity = obstacles.params[index], obstacles.velocities[index]
        self.F[p : p + width], self.F[v : v + 3] = row, velocity
        fo, segment = self.program[e, 1], self.segments[e][1]  # the segment's copy too
        segment[p - fo : p - fo + width], segment[v - fo : v - fo + 3] = row, velocity

    def step(self, kinematics, q: np.ndarray, v: np.ndarray, resolver) -> np.ndarray | None:
        """A whole deterministic step in one compiled call: the kinematics, the program and the resolve.

        For a complete plan on a chain of 1-DoF joints with a :class:`rmp.Deterministic` resolver; the same
        calls as :meth:`rmp.Flow.pullback` then ``resolver.resolve``, so the same bits. Returns ``None``
        (nothing but the kinematics done) when a self-collision entry yields: the caller takes the general
        path. Raises the resolver's errors.
        """
        q, v = kinematics.checked(q, v)
        nv = kinematics.nv
        f, A = np.zeros(nv), np.zeros((nv, nv))
        qdd, status = kernel.step_state(
            q, v, *kinematics.chain, kinematics._T, kinematics.Jt, kinematics.dJt, kinematics.supports,
            self.program, self.F, self.I, f, A, self.out, self.pairs, resolver.metric_scale, resolver.ridge,
            resolver.max_accel,
        )  # fmt: skip
        kinematics.computed(q, v)
        if status == kernel.YIELDED:
            return None
        self._take(kinematics, ())
        if status != solve.OK:
            raise solve_error(status, resolver.ridge)
        return qdd

    def pullback(self, kinematics, f: np.ndarray, A: np.ndarray) -> None:
        """Add every leaf's pullback at the kinematics' state into ``f``, ``A`` (the flow's order)."""
        T = kinematics.joint_placements()
        yielded = ()
        for run in self.runs:
            if run[0] == "leaf":
                run[1].pullback(kinematics, Pullback(f, A))
                continue
            start, stop = run[1], run[2]
            while start < stop:
                at = kernel.pullback_program(
                    T, kinematics.Jt, kinematics.dJt, kinematics.q, kinematics.v, kinematics.supports,
                    self.program, start, stop, self.F, self.I, f, A, self.out, self.pairs,
                )  # fmt: skip
                if at < stop:  # a self-collision entry left a pair to coal: the leaf's own path, then on
                    self.fused[at].pullback(kinematics, Pullback(f, A))
                    yielded += (at,)
                start = at + 1
        self._take(kinematics, yielded)

    def _take(self, kinematics, yielded: tuple) -> None:
        """Hand the compiled step's results to the fused maps (not to those of ``yielded`` entries)."""
        for e, o, start, size in self._collisions:
            self.fused[e].map.fused_result(self.out[o : o + 3], self.pairs[start : start + size])
        for e, o in self._self_collisions:
            if e not in yielded:
                self.fused[e].map.fused_result(self.out[o : o + 3], kinematics)
        self.stamp, self.q, self.v = kinematics.stamp, kinematics.q, kinematics.v


class Rebuild(Exception):
    """A fused leaf can no longer fuse (its obstacles now include a mesh or a cloud): make a new plan."""
