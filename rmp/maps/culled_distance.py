r"""Geometry pair distances behind a capsule broad phase, with a compiled narrow phase on polytopes.

The same task as :class:`rmp.maps.GeometryPairDistance` (the exact distances between the convex hulls of
link pairs, with the same Jacobian and curvature), at a fraction of the cost, in two compiled calls per step
(one when no pair is near):

1. broad phase (:func:`rmp.maps.capsule_bounds.capsule_bounds`): one capsule per geometry
   (:mod:`rmp.maps.capsule_bounds`) bounds the distance of every pair from below,

       d(G_a, G_b) >= |s_a - s_b| - r_a - r_b,

   and only the pairs whose bound is under the cutoff (plus :data:`BROAD_MARGIN_M`) are candidates. A pair
   that is skipped is farther than the cutoff, so it would not have been a task;
2. narrow phase (:func:`narrow_terms`): on candidate pairs of polytopes (convex hulls and boxes,
   :mod:`rmp.maps.convex_hulls`) the distance, witness points and normal come from a compiled GJK
   (:mod:`rmp.kernels.gjk`, converged to a duality gap of :data:`GJK_TOLERANCE_M`), and on overlapping
   polytopes the signed distance ``-depth`` from a compiled EPA (:mod:`rmp.kernels.epa`, to
   :data:`EPA_TOLERANCE_M`); pairs of other shapes, polytopes that touch (within :data:`CONTACT_M` without
   an overlap GJK could enclose) and the rare overlap EPA gives up on go to coal (``pin.computeDistance``)
   as in :class:`~rmp.maps.GeometryPairDistance`;
3. the task terms of the pairs within the cutoff (:func:`rmp.maps.coal_distance.pair_terms`).

The tasks are those of :class:`~rmp.maps.GeometryPairDistance` with the same cutoff; the distances agree
with coal's to about 1e-9 m (the witness points may differ where they are not unique, e.g. on parallel
faces). Near the home pose of an arm no capsule pair is within a few centimetres, and a step costs the broad
phase alone (about a microsecond for the Panda's 44 pairs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from rmp.errors import InvalidGain
from rmp.kernels.epa import CONVERGED, epa_penetration
from rmp.kernels.gjk import FAR, INSIDE, SEPARATED, gjk_distance
from rmp.kernels.jit import njit
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState, empty_state
from rmp.maps.capsule_bounds import bounding_capsule, capsule_bounds, segment_gap
from rmp.maps.coal_distance import pair_model, pair_terms_into, witness_state
from rmp.maps.convex_hulls import pack

BROAD_MARGIN_M = 1e-6
"""Pairs whose capsule bound is within this distance [m] over the cutoff are also measured (round-off)."""
GJK_TOLERANCE_M = 1e-10
"""Duality gap [m] at which the compiled GJK stops (its distance is within it of the exact one)."""
CONTACT_M = 1e-6
"""Polytopes closer than this [m] that GJK cannot enclose the origin of (touching) are measured by coal."""
EPA_TOLERANCE_M = 1e-9
"""Gap [m] at which the compiled EPA's depth of overlapping polytopes is final (as coal's tolerance)."""


class CulledPairDistance:
    """Signed distances ``x_k = d(G_a, G_b)`` [m] of geometry pairs, culled by bounding capsules.

    Task map, Jacobian ``J = n^T (J_{w_b} - J_{w_a})`` and curvature ``Jdot q_dot ~= n^T (Jdot_{w_b} q_dot -
    Jdot_{w_a} q_dot)`` as in :class:`rmp.maps.GeometryPairDistance` (``w_a, w_b`` the witness points,
    ``n`` the unit normal from ``a`` to ``b``; the rotation of ``n`` and the sliding of the witness points are
    neglected). Only pairs closer than ``cutoff`` [m] become tasks; only the pairs whose capsule bound
    (module docstring) does not already put them beyond the cutoff are measured: by the compiled GJK (and
    EPA where they overlap) on polytopes, by coal (GJK/EPA to ``tolerance`` [m]) on other shapes and on
    touching pairs.

    After :meth:`compute`, ``pairs`` holds the indices of the tasks (into ``pair_names``), ``witnesses``
    their rows ``w_a, w_b, n`` (A, 3, 3), ``candidates`` the pairs measured, ``bounds`` the capsule bound of
    every pair [m], ``min_bound`` the smallest of them, and ``min_distance`` the smallest distance over all
    pairs at that state (exact; when no pair is within the cutoff it is computed on first access, by coal on
    every pair, without touching the state of the control step).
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
        self._pairs = np.zeros(0, dtype=int)
        self._candidates = np.zeros(0, dtype=int)
        self._task_witnesses = np.zeros((0, 3, 3))
        self._min_bound = math.inf
        self._min, self._exact = math.inf, True
        self._fused: np.ndarray | None = None  # a compiled step's result, read when first needed

    def bind(self, kinematics: Kinematics) -> None:
        """Fit the bounding capsules and pack the polytopes in the parent joints' frames; create the data."""
        model, objects = self.geometry_model, self.geometry_model.geometryObjects
        self.geometry_data = self._data()
        self._check_data = self._data()  # min_distance's own, so reading it never changes a step
        self._pin_data = kinematics.model.createData()
        self._model = kinematics.model
        cps = model.collisionPairs
        self._first = np.array([cp.first for cp in cps], dtype=np.int64)
        self._second = np.array([cp.second for cp in cps], dtype=np.int64)
        self._joint_a = np.array([objects[cp.first].parentJoint for cp in cps], dtype=np.int64)
        self._joint_b = np.array([objects[cp.second].parentJoint for cp in cps], dtype=np.int64)
        G, P = len(objects), len(cps)
        self._joints = np.array([g.parentJoint for g in objects], dtype=np.int64)
        self._ends = np.empty((G, 2, 3))
        self._radii = np.empty(G)
        for g, obj in enumerate(objects):
            a, b, r = bounding_capsule(obj.geometry)
            self._ends[g, 0], self._ends[g, 1] = obj.placement.act(a), obj.placement.act(b)
            self._radii[g] = r
        self.hulls = pack(model)
        self._world = np.empty((G, 2, 3))
        self._index = np.zeros((3, P), dtype=np.int64)  # candidates, left to coal, tasks (pair indices)
        self._distances = np.zeros(P)
        self._witnesses = np.zeros((2, P, 3, 3))  # per candidate, per task
        self._terms = np.zeros((3, P, 1))  # x, x_dot, Jdot_v of the tasks
        self._J = np.zeros((P, 1, kinematics.nv))
        self.bounds = np.full(P, np.inf)
        h = self.hulls
        threshold = self.cutoff + BROAD_MARGIN_M
        self._broad = (  # the arguments of the two compiled calls after the kinematics, made once
            self._joints, self._ends, self._radii, self._first, self._second, threshold, self._world,
            self.bounds, self._index[0],
        )  # fmt: skip
        self._narrow = (
            self._joints, self._first, self._second, self._joint_a, self._joint_b, threshold, self.cutoff,
            h.hulls, h.table, h.centres, h.vertices, h.neighbours, h.offsets,
            self._world, self._index, self._distances, self._witnesses, self._terms, self._J,
        )  # fmt: skip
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
        self._fused = None
        T = kinematics.joint_placements()
        count, self._min_bound = capsule_bounds(T, *self._broad)
        self._candidates = self._index[0, :count]
        if count == 0:  # the common case: one compiled call, no pair near
            self._pairs, self._task_witnesses = self._candidates, self._witnesses[1, :0]
            self._min, self._exact = self._min_bound, False
            return self._empty
        missing, A, closest = narrow_terms(
            T, kinematics.Jt, kinematics.dJt, kinematics.v, kinematics.supports, count, *self._narrow
        )
        if missing:
            return self._with_coal(kinematics, count)
        # exact when the closest measured pair is nearer than every bound left unmeasured
        self._min, self._exact = closest, closest < self.cutoff + BROAD_MARGIN_M
        self._pairs, self._task_witnesses = self._index[2, :A], self._witnesses[1, :A]
        if A == 0:
            return self._empty
        terms = self._terms
        return TaskState(terms[0, :A], terms[1, :A], self._J[:A], terms[2, :A])

    def _with_coal(self, kinematics: Kinematics, count: int) -> TaskState:
        """:meth:`compute`'s end when some candidates are left to coal: coal measures them, then the terms."""
        pin.updateGeometryPlacements(
            kinematics.model, kinematics.data, self.geometry_model, self.geometry_data
        )
        results, candidates = self.geometry_data.distanceResults, self._candidates
        distances, witnesses = self._distances[:count], self._witnesses[0, :count]
        for i in np.flatnonzero(self._index[1, :count]).tolist():
            k = int(candidates[i])
            pin.computeDistance(self.geometry_model, self.geometry_data, k)
            result = results[k]
            distances[i] = result.min_distance
            w = witnesses[i]
            w[0], w[1], w[2] = result.getNearestPoint1(), result.getNearestPoint2(), result.normal
        closest = float(distances.min())
        self._min, self._exact = closest, closest < self.cutoff + BROAD_MARGIN_M
        inside = distances < self.cutoff
        self._pairs, self._task_witnesses = candidates[inside], witnesses[inside]
        if not len(self._pairs):
            return self._empty
        return witness_state(
            kinematics, self._task_witnesses, self._pairs, distances[inside], self._joint_a, self._joint_b
        )

    def fused_result(self, out: np.ndarray, kinematics: Kinematics) -> None:
        """Take the result of a compiled flow step (:mod:`rmp.kernels.fused`, ``SELF_COLLISION``).

        ``out`` is ``(smallest capsule bound, closest measured distance or nan, task count)``, read when
        :attr:`min_bound` or :attr:`min_distance` is; :attr:`pairs`, :attr:`witnesses` and
        :attr:`candidates`, which the compiled step does not keep, are recomputed at its state when read.
        """
        self._q[:] = kinematics.q
        self._fused, self._fused_at = out, (kinematics, kinematics.stamp)

    def _recompute(self) -> None:
        """:meth:`compute` at the state of the compiled step whose result is pending."""
        kinematics, stamp = self._fused_at
        if kinematics.stamp != stamp:  # the kinematics moved on: back to the step's configuration
            kinematics.compute(self._q.copy(), np.zeros(self._nv))
        self.compute(kinematics)

    @property
    def pairs(self) -> np.ndarray:
        """Indices (into ``pair_names``) of the tasks of the last computed state."""
        if self._fused is not None:
            self._recompute()
        return self._pairs

    @property
    def witnesses(self) -> np.ndarray:
        """Rows ``w_a, w_b, n`` (A, 3, 3) of the tasks of the last computed state (world frame) [m]."""
        if self._fused is not None:
            self._recompute()
        return self._task_witnesses

    @property
    def candidates(self) -> np.ndarray:
        """Indices of the pairs measured (not ruled out by their capsule bound) at the last computed state."""
        if self._fused is not None:
            self._recompute()
        return self._candidates

    def _take_fused(self) -> None:
        out, self._fused = self._fused, None
        self._min_bound, closest = float(out[0]), float(out[1])
        if math.isnan(closest):  # no candidate: as compute's common case
            self._min, self._exact = self._min_bound, False
        else:
            self._min, self._exact = closest, closest < self.cutoff + BROAD_MARGIN_M

    @property
    def min_bound(self) -> float:
        """Smallest capsule bound [m] over all pairs at the last computed state (``inf`` before the first)."""
        if self._fused is not None:
            self._take_fused()
        return self._min_bound

    @property
    def min_distance(self) -> float:
        """Smallest distance [m] over all pairs at the last computed state (``inf`` before the first)."""
        if self._fused is not None:
            self._take_fused()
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
def narrow_terms(
    T, Jt, dJt, v, supports, n, joints, first, second, joint_a, joint_b, threshold, cutoff,
    hulls, table, centres, vertices, neighbours, offsets, world, index, distances, witnesses, terms, J,
):  # fmt: skip
    """Compiled narrow phase and task terms of the ``n`` candidates of :func:`capsule_bounds` (``index[0]``).

    ``T`` holds the joint placements, ``Jt, dJt, v, supports`` the rest of the kinematics; ``joints``,
    ``first``, ``second`` and ``world`` are :func:`capsule_bounds`' (``world`` as it left it: the capsule
    segments, whose closest points give GJK's first direction), ``joint_a, joint_b`` the parent joints of
    every pair; ``hulls .. offsets`` the packed polytopes (:class:`rmp.maps.convex_hulls.PackedHulls`).
    Written for the candidates in their order: ``distances`` (P,) [m] (a lower bound above ``threshold``
    for a pair GJK stopped early), ``witnesses[0]`` (P, 3, 3) (rows ``w_a, w_b, n``) and ``index[1]`` (P,)
    (1: left to coal). Then, if no candidate was left to coal, the tasks (candidates within ``cutoff``
    [m]): their pair indices ``index[2]``, witnesses ``witnesses[1]`` and the terms of
    :func:`~rmp.maps.coal_distance.pair_terms`: ``terms`` (3, P, 1) ``x, x_dot, Jdot_v`` and ``J``
    (P, 1, nv).

    Returns:
        ``(left to coal, tasks A, smallest exact candidate distance [m])`` (``A`` and the distance only
        when none is left to coal).

    """
    candidates, fallback, tasks = index[0], index[1], index[2]
    work, pair, d0 = np.empty((4, 10)), np.empty((2, 4), dtype=np.int64), np.empty(3)
    missing, closest = 0, np.inf
    for i in range(n):
        k = candidates[i]
        a, b = first[k], second[k]
        fallback[i] = 1
        if hulls[a, 1] > 0 and hulls[b, 1] > 0:
            Ta, Tb = T[joints[a]], T[joints[b]]
            # first direction: between the closest points of the capsules' segments (or of the centres)
            g0, g1, g2 = segment_gap(world[a, 0], world[a, 1], world[b, 0], world[b, 1])
            d0[0], d0[1], d0[2] = -g0, -g1, -g2
            if g0 * g0 + g1 * g1 + g2 * g2 <= 1e-12:
                for r in range(3):
                    d0[r] = Tb[r, 3] - Ta[r, 3]
                    for c in range(3):
                        d0[r] += Tb[r, c] * centres[b, c] - Ta[r, c] * centres[a, c]
            status, d, _ = gjk_distance(
                vertices, neighbours, offsets, hulls, table, a, Ta, b, Tb, d0, CONTACT_M, threshold,
                GJK_TOLERANCE_M, witnesses[0, i], work, pair,
            )  # fmt: skip
            if status == INSIDE:  # overlapping: the penetration depth by EPA from GJK's tetrahedron
                status, d, _ = epa_penetration(
                    vertices, neighbours, offsets, hulls, table, a, Ta, b, Tb, work, pair, EPA_TOLERANCE_M,
                    witnesses[0, i],
                )  # fmt: skip
                status = SEPARATED if status == CONVERGED else INSIDE
            if status == SEPARATED or status == FAR:  # FAR: a lower bound beyond the threshold, no task
                distances[i] = d
                fallback[i] = 0
            if status == SEPARATED:
                closest = min(closest, d)
        missing += fallback[i]
    if missing:
        return missing, 0, np.nan
    A = 0
    for i in range(n):
        if distances[i] < cutoff:
            tasks[A] = candidates[i]
            witnesses[1, A] = witnesses[0, i]
            terms[0, A, 0] = distances[i]
            A += 1
    pair_terms_into(
        Jt, dJt, v, supports, joint_a[tasks[:A]], joint_b[tasks[:A]], witnesses[1, :A], terms[0, :A, 0],
        terms[0], terms[1], J, terms[2],
    )  # fmt: skip
    return 0, A, closest
