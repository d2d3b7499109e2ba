"""Distances between pairs of geometries through coal.

Link hulls against link hulls, or against obstacles.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from rmp.errors import InvalidGain
from rmp.kernels.jit import njit
from rmp.kernels.points import point_terms_into
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState, empty_state


class GeometryPairDistance:
    """Signed distances ``x_k = d(G_a, G_b)`` [m] of geometry pairs of a Pinocchio ``GeometryModel``.

    One ``computeDistances`` call per step evaluates every pair (convex hulls make it a few microseconds);
    the results are read one by one only when the closest pair is within the cutoff.
    With witness points ``w_a, w_b`` and unit normal ``n`` from ``a`` to ``b``:

    - Jacobian ``J = n^T (J_{w_b} - J_{w_a})``: exact where the distance is differentiable, the witness points
      taken as points rigidly attached to their links;
    - curvature ``Jdot q_dot ~= n^T (Jdot_{w_b} q_dot - Jdot_{w_a} q_dot)``: the material-point term only; the
      rotation of ``n`` and the sliding of the witness points are neglected (they are second order in the
      relative velocity and vanish at contact between flat faces).

    GJK/EPA run to ``tolerance`` [m] (coal's default 1e-6 is too coarse to differentiate). Only pairs closer
    than ``cutoff`` [m] become tasks; ``min_distance`` is the smallest over all pairs.

    :class:`rmp.maps.CulledPairDistance` gives the same tasks, skips the pairs that bounding capsules put
    beyond the cutoff and measures the others by a compiled GJK (the self-collision leaf's default); this
    map, the reference, runs coal on every pair every step (pass it as
    ``SelfCollisionAvoidance(task_map=...)`` to use it).
    """

    def __init__(
        self,
        geometry_model: pin.GeometryModel,
        pairs: Sequence[tuple[str, str]],
        cutoff: float = np.inf,
        tolerance: float = 1e-9,
    ):
        self.geometry_model = pair_model(geometry_model, pairs)
        self.pair_names = tuple(pairs)
        self.cutoff = float(cutoff)
        self.tolerance = float(tolerance)
        self.min_distance = np.inf
        self.pairs = np.zeros(0, dtype=int)

    def bind(self, kinematics: Kinematics) -> None:
        """Create the geometry data and the parent joint of each pair member."""
        self.geometry_data = pin.GeometryData(self.geometry_model)
        for request in self.geometry_data.distanceRequests:
            request.gjk_tolerance = self.tolerance
            request.epa_tolerance = self.tolerance
        objects = self.geometry_model.geometryObjects
        cps = self.geometry_model.collisionPairs
        self._joint_a = np.array([objects[cp.first].parentJoint for cp in cps], dtype=int)
        self._joint_b = np.array([objects[cp.second].parentJoint for cp in cps], dtype=int)
        self._nv = kinematics.nv

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(A, 1)`` task state of the pairs closer than the cutoff."""
        if len(self._joint_a) == 0:
            return empty_state(1, self._nv)
        pin.updateGeometryPlacements(
            kinematics.model, kinematics.data, self.geometry_model, self.geometry_data
        )
        closest = pin.computeDistances(self.geometry_model, self.geometry_data)
        results = self.geometry_data.distanceResults
        self.min_distance = float(results[closest].min_distance)
        if self.min_distance >= self.cutoff:  # the common case: read one result, not all of them
            self.pairs = np.zeros(0, dtype=int)
            return empty_state(1, self._nv)
        distances = np.array([r.min_distance for r in results])
        active = np.flatnonzero(distances < self.cutoff)
        self.pairs = active
        if active.size == 0:
            return empty_state(1, self._nv)
        return pair_state(kinematics, results, active, distances[active], self._joint_a, self._joint_b)


def pair_state(
    kinematics: Kinematics, results, active: np.ndarray, x: np.ndarray, joint_a, joint_b
) -> TaskState:
    """The ``(A, 1)`` task state of the pairs ``active`` (A,) from coal's distance ``results`` (one per pair).

    ``x`` (A,) holds their distances [m], ``joint_a`` and ``joint_b`` the parent joint of each pair member
    (over all pairs). Jacobian and curvature as in :class:`GeometryPairDistance`.
    """
    chosen = [results[k] for k in active.tolist()]
    witnesses = np.concatenate(
        [w for r in chosen for w in (r.getNearestPoint1(), r.getNearestPoint2(), r.normal)]
    )
    return witness_state(kinematics, witnesses.reshape(-1, 3, 3), active, x, joint_a, joint_b)


def witness_state(kinematics: Kinematics, witnesses, active, x, joint_a, joint_b) -> TaskState:
    """:func:`pair_state` from the witnesses (A, 3, 3): per pair the rows ``w_a, w_b, n``."""
    terms = pair_terms(
        kinematics.Jt, kinematics.dJt, kinematics.v, kinematics.supports, joint_a[active], joint_b[active],
        witnesses, x,
    )  # fmt: skip
    return TaskState(*terms)


@njit
def pair_terms(Jt, dJt, v, supports, joints_a, joints_b, witnesses, x):
    """``(x, x_dot, J, Jdot_v)`` (A, 1), (A, 1), (A, 1, nv), (A, 1) of pairs with ``witnesses`` (A, 3, 3).

    Point terms of both witness points (:func:`rmp.kernels.points.point_terms_into`) projected on the
    normal, ``n . (b - a)``, each sum in the order ``np.einsum`` takes (the same bits as the numpy form).
    """
    A, nv = joints_a.shape[0], Jt.shape[0]
    X, xd, J, jdv = np.empty((A, 1)), np.empty((A, 1)), np.empty((A, 1, nv)), np.empty((A, 1))
    pair_terms_into(Jt, dJt, v, supports, joints_a, joints_b, witnesses, x, X, xd, J, jdv)
    return X, xd, J, jdv


@njit
def pair_terms_into(Jt, dJt, v, supports, joints_a, joints_b, witnesses, x, X, xd, J, jdv):
    """:func:`pair_terms` written into the first ``A = len(joints_a)`` rows of ``X, xd, J, jdv``."""
    A, nv = joints_a.shape[0], Jt.shape[0]
    Ja, Jb = np.empty((3, nv)), np.empty((3, nv))
    pa, pb, ca, cb = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    for a in range(A):
        point_terms_into(Jt, dJt, v, supports[joints_a[a]], witnesses[a, 0], Ja, pa, ca)
        point_terms_into(Jt, dJt, v, supports[joints_b[a]], witnesses[a, 1], Jb, pb, cb)
        n = witnesses[a, 2]
        X[a, 0] = x[a]
        for k in range(nv):
            s = 0.0
            for i in range(3):
                s += n[i] * (Jb[i, k] - Ja[i, k])
            J[a, 0, k] = s
        d0, d1, d2 = n[0] * (pb[0] - pa[0]), n[1] * (pb[1] - pa[1]), n[2] * (pb[2] - pa[2])
        c0, c1, c2 = n[0] * (cb[0] - ca[0]), n[1] * (cb[1] - ca[1]), n[2] * (cb[2] - ca[2])
        xd[a, 0], jdv[a, 0] = (d0 + d2) + d1, (c0 + c2) + c1  # the order of einsum's "ai,ai->a"


def pair_model(geometry_model: pin.GeometryModel, pairs: Sequence[tuple[str, str]]) -> pin.GeometryModel:
    """Return a copy of ``geometry_model`` whose collision pairs are exactly ``pairs`` (geometry names).

    Raises :class:`~rmp.errors.InvalidGain` for an unknown name, listing the valid ones.
    """
    model = geometry_model.copy()
    model.removeAllCollisionPairs()
    names = [g.name for g in model.geometryObjects]
    for a, b in pairs:
        for name in (a, b):
            if name not in names:
                raise InvalidGain(f"unknown geometry {name!r}; valid geometries: {', '.join(names)}")
        model.addCollisionPair(pin.CollisionPair(model.getGeometryId(a), model.getGeometryId(b)))
    return model
