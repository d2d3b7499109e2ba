"""Stacked point positions: ``P`` body points as one task ``x = (p_1, ..., p_P)`` in world coordinates [m]."""

from __future__ import annotations

import numpy as np

from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState


class StackedPoints:
    """Positions of points attached to joints, stacked into one task of dimension ``3P``.

    Map ``x = (p_1; ...; p_P)`` (``3P``,) with ``p_j`` the world position of point ``j`` (its parent joint's
    placement applied to its offset); Jacobian the stacked LOCAL_WORLD_ALIGNED linear point Jacobians
    ``(3P, nv)``; curvature the stacked ``Jdot_j q_dot``. One task (``P = 1`` in the task-state sense), so a
    policy may return one distribution over all the points.

    Args:
        joints: Parent joint index of each point, shape ``(P,)``.
        offsets: Point coordinates in the parent joint's frame [m], shape ``(P, 3)``.

    """

    def __init__(self, joints, offsets):
        self.joints = np.asarray(joints, dtype=int).reshape(-1)
        self.offsets = np.asarray(offsets, dtype=float).reshape(-1, 3)

    def bind(self, kinematics: Kinematics) -> None:
        """Allocate the buffers for ``kinematics.nv``."""
        P, nv = len(self.joints), kinematics.nv
        self._out = (np.empty((P, 3)), np.empty((P, 3)), np.empty((P, 3, nv)), np.empty((P, 3)))

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(1, 3P)`` task state (fresh arrays)."""
        p, pd, J, Jdv = kinematics.points(self.joints, self.offsets, self._out)
        P = len(self.joints)
        return TaskState(
            p.reshape(1, 3 * P).copy(),
            pd.reshape(1, 3 * P).copy(),
            J.reshape(1, 3 * P, -1).copy(),
            Jdv.reshape(1, 3 * P).copy(),
        )

    def __repr__(self) -> str:
        return f"StackedPoints(joints={self.joints.tolist()})"
