r"""Geometry pair distances through coal, for the pairs that bounding capsules cannot rule out.

The same task as :class:`rmp.maps.GeometryPairDistance` (coal's exact distances between the convex hulls
of link pairs, with the same Jacobian and curvature), at a fraction of the cost: a compiled broad phase
(:func:`capsule_bounds`) bounds the distance of every pair from below with one capsule per geometry
(:mod:`rmp.maps.capsule_bounds`),

    d(G_a, G_b) >= |s_a - s_b| - r_a - r_b,

and coal runs only on the pairs whose bound is under the cutoff (plus :data:`BROAD_MARGIN_M`). A pair that
is skipped is farther than the cutoff, so it would not have been a task: the tasks are exactly those of
:class:`~rmp.maps.GeometryPairDistance` with the same cutoff. Near the home pose of an arm no capsule pair
is within a few centimetres, and a step costs the broad phase alone (about a microsecond for the Panda's 44
pairs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from rmp.errors import InvalidGain
from rmp.kernels.jit import inline, njit
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState, empty_state
from rmp.maps.capsule_bounds import bounding_capsule
from rmp.maps.coal_distance import pair_model, witness_state

BROAD_MARGIN_M = 1e-6
"""Pairs whose capsule bound is within this distance [m] over the cutoff also go to coal (round-off)."""


class CulledPairDistance:
    """Signed distances ``x_k = d(G_a, G_b)`` [m] of geometry pairs, culled by bounding capsules.

    Task map, Jacobian ``J = n^T (J_{w_b} - J_{w_a})`` and curvature ``Jdot q_dot ~= n^T (Jdot_{w_b} q_dot -
    Jdot_{w_a} q_dot)`` as in :class:`rmp.maps.GeometryPairDistance` (``w_a, w_b`` coal's witness points,
    ``n`` the unit normal from ``a`` to ``b``; the rotation of ``n`` and the sliding of the witness points are
    neglected). Only pairs closer than ``cutoff`` [m] become tasks; coal (GJK/EPA to ``tolerance`` [m]) runs
    only on the pairs whose capsule bound (module docstring) does not already put them beyond the cutoff.

    After :meth:`compute`, ``pairs`` holds the indices of the tasks (into ``pair_names``), ``candidates`` the
    pairs coal measured, ``bounds`` the capsule bound of every pair [m], ``min_bound`` the smallest of them,
    and ``min_distance`` the smallest distance over all pairs at that state (exact; when no pair is within
    the cutoff it is computed on first access, by coal on every pair, without touching the state of the
    control step).
    """

    def __init__(
        self,
        geometry_model: pin.GeometryModel,
        pairs: Sequence[tuple[str, str]],
        cutoff: float = 0.05,
        tolerance: float = 1e-9,
    ):
        self.cutoff = float(cutoff)
        if not math.isfinite(self.cutoff):
            raise InvalidGain(f"cutoff must be a finite distance [m], got {cutoff}")
        self.geometry_model = pair_model(geometry_model, pairs)
        self.pair_names = tuple(pairs)
        self.tolerance = float(tolerance)
        self.pairs = np.zeros(0, dtype=int)
        self.candidates = np.zeros(0, dtype=int)
        self.min_bound = math.inf
        self._min, self._exact = math.inf, True

    def bind(self, kinematics: Kinematics) -> None:
        """Fit the bounding capsules in the parent joints' frames; create the geometry data."""
        model, objects = self.geometry_model, self.geometry_model.geometryObjects
        self.geometry_data = self._data()
        self._check_data = self._data()  # min_distance's own, so reading it never changes a step
        self._pin_data = kinematics.model.createData()
        self._model = kinematics.model
        cps = model.collisionPairs
        self._first = np.array([cp.first for cp in cps], dtype=np.int64)
        self._second = np.array([cp.second for cp in cps], dtype=np.int64)
        self._joint_a = np.array([objects[cp.first].parentJoint for cp in cps], dtype=int)
        self._joint_b = np.array([objects[cp.second].parentJoint for cp in cps], dtype=int)
        G = len(objects)
        self._joints = np.array([g.parentJoint for g in objects], dtype=np.int64)
        self._ends = np.empty((G, 2, 3))
        self._radii = np.empty(G)
        for g, obj in enumerate(objects):
            a, b, r = bounding_capsule(obj.geometry)
            self._ends[g, 0], self._ends[g, 1] = obj.placement.act(a), obj.placement.act(b)
            self._radii[g] = r
        self._world = np.empty((G, 2, 3))
        self._buffer = np.zeros(len(cps), dtype=np.int64)
        self.bounds = np.full(len(cps), np.inf)
        self._q = np.zeros(kinematics.model.nq)
        self._nv = kinematics.nv
        self._empty = empty_state(1, self._nv)

    def _data(self) -> pin.GeometryData:
        data = pin.GeometryData(self.geometry_model)
        for request in data.distanceRequests:
            request.gjk_tolerance = self.tolerance
            request.epa_tolerance = self.tolerance
        return data

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(A, 1)`` task state of the pairs closer than the cutoff."""
        if not len(self._first):
            return self._empty
        self._q[:] = kinematics.q
        count, self.min_bound = capsule_bounds(
            kinematics.joint_placements(),
            self._joints,
            self._ends,
            self._radii,
            self._first,
            self._second,
            self.cutoff + BROAD_MARGIN_M,
            self._world,
            self.bounds,
            self._buffer,
        )
        if count == 0:
            self.pairs = self.candidates = self._buffer[:0]
            self._min, self._exact = self.min_bound, False
            return self._empty
        candidates = self._buffer[:count].copy()
        self.candidates = candidates
        pin.updateGeometryPlacements(
            kinematics.model, kinematics.data, self.geometry_model, self.geometry_data
        )
        results, model, data, cutoff = (
            self.geometry_data.distanceResults,
            self.geometry_model,
            self.geometry_data,
            self.cutoff,
        )
        distances, witnesses = np.empty(count), []
        for i, k in enumerate(candidates.tolist()):
            pin.computeDistance(model, data, k)
            result = results[k]
            distances[i] = distance = result.min_distance
            if distance < cutoff:  # a task: its witness points and normal
                witnesses += (result.getNearestPoint1(), result.getNearestPoint2(), result.normal)
        closest = float(distances.min())
        # exact when the closest measured pair is nearer than every bound left unmeasured
        self._min, self._exact = closest, closest < self.cutoff + BROAD_MARGIN_M
        inside = distances < cutoff
        self.pairs = candidates[inside]
        if not witnesses:
            return self._empty
        return witness_state(
            kinematics,
            np.concatenate(witnesses).reshape(-1, 3, 3),
            self.pairs,
            distances[inside],
            self._joint_a,
            self._joint_b,
        )

    @property
    def min_distance(self) -> float:
        """Smallest distance [m] over all pairs at the last computed state (``inf`` before the first)."""
        if not self._exact:
            pin.updateGeometryPlacements(
                self._model, self._pin_data, self.geometry_model, self._check_data, self._q
            )
            closest = pin.computeDistances(self.geometry_model, self._check_data)
            self._min = float(self._check_data.distanceResults[closest].min_distance)
            self._exact = True
        return self._min

    def __repr__(self) -> str:
        return f"CulledPairDistance({len(self.pair_names)} pairs, cutoff={self.cutoff})"


@njit
def capsule_bounds(T, joints, ends, radii, first, second, threshold, world, bounds, candidates):
    """Capsule lower bounds of every pair; write the pairs under ``threshold`` [m] into ``candidates``.

    Args:
        T: joint placements (njoints, 4, 4).
        joints: parent joint of each geometry (G,).
        ends: capsule segment ends in the parent joint's frame (G, 2, 3) [m].
        radii: capsule radii (G,) [m].
        first: geometry index of each pair's first member (P,).
        second: geometry index of each pair's second member (P,).
        threshold: pairs whose bound is below it are candidates [m].
        world: buffer (G, 2, 3) for the segment ends in the world frame.
        bounds: output (P,), the bound of each pair [m].
        candidates: output (P,), the candidate pair indices in increasing order.

    Returns:
        ``(count, smallest bound)``: the number of candidates and the smallest bound over all pairs
        (``inf`` without pairs).

    """
    for g in range(joints.shape[0]):
        Tj = T[joints[g]]
        for e in range(2):
            for i in range(3):
                world[g, e, i] = (
                    Tj[i, 0] * ends[g, e, 0] + Tj[i, 1] * ends[g, e, 1] + Tj[i, 2] * ends[g, e, 2] + Tj[i, 3]
                )
    count, best = 0, np.inf
    for k in range(first.shape[0]):
        a, b = first[k], second[k]
        bound = segment_distance(world[a, 0], world[a, 1], world[b, 0], world[b, 1]) - radii[a] - radii[b]
        bounds[k] = bound
        if bound < best:
            best = bound
        if bound < threshold:
            candidates[count] = k
            count += 1
    return count, best


@inline
def segment_distance(p1, q1, p2, q2):
    """Distance [m] between the segments ``[p1, q1]`` and ``[p2, q2]`` (closest points by clamped lines)."""
    d10, d11, d12 = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d20, d21, d22 = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    r0, r1, r2 = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = d10 * d10 + d11 * d11 + d12 * d12
    e = d20 * d20 + d21 * d21 + d22 * d22
    f = d20 * r0 + d21 * r1 + d22 * r2
    if a <= 0.0 and e <= 0.0:
        s = t = 0.0
    elif a <= 0.0:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d10 * r0 + d11 * r1 + d12 * r2
        if e <= 0.0:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d10 * d20 + d11 * d21 + d12 * d22
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    w0 = r0 + d10 * s - d20 * t
    w1 = r1 + d11 * s - d21 * t
    w2 = r2 + d12 * s - d22 * t
    return math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
