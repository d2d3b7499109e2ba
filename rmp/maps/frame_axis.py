"""Frame axis map: the world direction of one or more of a frame's axes."""

from __future__ import annotations

import numpy as np

from rmp.errors import InvalidGain
from rmp.kernels.jit import njit
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState

AXES = {"x": 0, "y": 1, "z": 2}


class FrameAxes:
    """World directions ``u_i = R_f e_i`` of the frame axes ``axes`` (any of ``"x"``, ``"y"``, ``"z"``).

    Map ``x_i = R_f e_i`` (3,) per axis; since ``d/dt (R e) = omega x (R e)``:
    Jacobian ``J_i = -[x_i]_x J_w``, curvature ``Jdot_i q_dot = alpha x x_i + omega x (omega x x_i)``
    with ``alpha = Jdot_w q_dot`` the frame's angular acceleration at zero joint acceleration.
    Using all three axes gives a full-orientation task (9 coordinates) without any singular chart.
    ``R_f`` comes from the joint placement and the frame's fixed placement in its joint; ``J_w`` and ``alpha``
    from the angular rows of Pinocchio's joint Jacobian and its time derivative (:func:`frame_axes`).
    """

    def __init__(self, frame: str, axes: str = "z"):
        if not axes or any(a not in AXES for a in axes) or len(set(axes)) != len(axes):
            raise InvalidGain(f"axes must be distinct letters among 'x', 'y', 'z'; got {axes!r}")
        self.frame = frame
        self.axes = axes

    def bind(self, kinematics: Kinematics) -> None:
        """Resolve the frame name (raises :class:`rmp.errors.FrameNotFound`)."""
        self.frame_id = kinematics.frame_id(self.frame)
        frame = kinematics.model.frames[self.frame_id]
        self._joint = int(frame.parentJoint)
        self._rotation = np.ascontiguousarray(frame.placement.rotation)
        self._index = np.array([AXES[a] for a in self.axes], dtype=np.int64)
        A, nv = len(self.axes), kinematics.nv
        self._out = (np.empty((A, 3)), np.empty((A, 3)), np.empty((A, 3, nv)), np.empty((A, 3)))

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(len(axes), 3)`` task state (in buffers that the next step overwrites)."""
        frame_axes(
            kinematics.joint_placements()[self._joint],
            self._rotation,
            kinematics.Jt,
            kinematics.dJt,
            kinematics.v,
            kinematics.supports[self._joint],
            self._index,
            *self._out,
        )
        return TaskState(*self._out)

    def __repr__(self) -> str:
        return f"FrameAxes(frame={self.frame!r}, axes={self.axes!r})"


@njit
def frame_axes(T, R_local, Jt, dJt, v, mask, index, x, xd, J, jdv):
    """Write the :class:`FrameAxes` task state of axes ``index`` of the frame ``R = T[:3, :3] R_local``."""
    nv = Jt.shape[0]
    w0 = w1 = w2 = 0.0  # omega
    b0 = b1 = b2 = 0.0  # alpha
    for k in range(nv):
        if mask[k] != 0.0:
            w0 += Jt[k, 3] * v[k]
            w1 += Jt[k, 4] * v[k]
            w2 += Jt[k, 5] * v[k]
            b0 += dJt[k, 3] * v[k]
            b1 += dJt[k, 4] * v[k]
            b2 += dJt[k, 5] * v[k]
    for i in range(index.shape[0]):
        c = index[i]
        u0 = T[0, 0] * R_local[0, c] + T[0, 1] * R_local[1, c] + T[0, 2] * R_local[2, c]
        u1 = T[1, 0] * R_local[0, c] + T[1, 1] * R_local[1, c] + T[1, 2] * R_local[2, c]
        u2 = T[2, 0] * R_local[0, c] + T[2, 1] * R_local[1, c] + T[2, 2] * R_local[2, c]
        x[i, 0], x[i, 1], x[i, 2] = u0, u1, u2
        for k in range(nv):  # omega_k x u, with omega_k = mask_k w_k
            if mask[k] == 0.0:
                J[i, 0, k] = J[i, 1, k] = J[i, 2, k] = 0.0
            else:
                J[i, 0, k] = Jt[k, 4] * u2 - Jt[k, 5] * u1
                J[i, 1, k] = Jt[k, 5] * u0 - Jt[k, 3] * u2
                J[i, 2, k] = Jt[k, 3] * u1 - Jt[k, 4] * u0
        d0, d1, d2 = w1 * u2 - w2 * u1, w2 * u0 - w0 * u2, w0 * u1 - w1 * u0  # omega x u
        xd[i, 0], xd[i, 1], xd[i, 2] = d0, d1, d2
        jdv[i, 0] = b1 * u2 - b2 * u1 + w1 * d2 - w2 * d1
        jdv[i, 1] = b2 * u0 - b0 * u2 + w2 * d0 - w0 * d2
        jdv[i, 2] = b0 * u1 - b1 * u0 + w0 * d1 - w1 * d0
