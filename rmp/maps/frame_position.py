"""Frame position map: ``x = p_frame(q)`` in world coordinates [m]."""

from __future__ import annotations

import numpy as np

from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState


class FramePosition:
    """Position of a frame's origin, optionally offset by ``offset`` in the frame's coordinates.

    Map ``x = R_f offset + p_f`` (3,); Jacobian ``J`` = the point's LOCAL_WORLD_ALIGNED linear Jacobian
    (Pinocchio's ``getFrameJacobian`` for the origin); curvature ``Jdot q_dot`` = the point's classical
    acceleration at zero joint acceleration. All from the point formulas of :mod:`rmp.kinematics` on
    Pinocchio's joint Jacobians, in one compiled call.
    """

    def __init__(self, frame: str, offset=(0.0, 0.0, 0.0)):
        self.frame = frame
        self.offset = np.asarray(offset, dtype=float).reshape(3)

    def bind(self, kinematics: Kinematics) -> None:
        """Resolve the frame name (raises :class:`rmp.errors.FrameNotFound`)."""
        self.frame_id = kinematics.frame_id(self.frame)
        self._joints, self._offsets = kinematics.attach(np.array([self.frame_id]), self.offset[None, :])
        nv = kinematics.nv
        self._out = (np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3, nv)), np.empty((1, 3)))

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(1, 3)`` task state of the point (in buffers that the next step overwrites)."""
        return TaskState(*kinematics.points(self._joints, self._offsets, self._out))

    def __repr__(self) -> str:
        return f"FramePosition(frame={self.frame!r}, offset={self.offset.tolist()})"
