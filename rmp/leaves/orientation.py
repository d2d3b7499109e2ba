"""Orientation leaf (``axis_target_rmp``).

Align one tool axis, or the whole frame, with a goal orientation.
"""

from __future__ import annotations

import numpy as np

from rmp.errors import InvalidGain, ShapeError
from rmp.kernels.jit import njit
from rmp.leaves.base import Leaf
from rmp.maps.frame_axis import AXES, FrameAxes


class OrientationTarget(Leaf):
    r"""Align frame axes with goal directions.

    Either ``rotation`` (3, 3) world-from-goal (full orientation: the frame's x, y and z axes are driven to
    the goal's columns) or ``axis`` (3,) with ``frame_axis`` in ``{"x", "y", "z"}`` (that one axis is driven
    to ``axis``, e.g. ``axis=[0, 0, -1]``, ``frame_axis="z"`` for tool-down).

    Task map: ``x_i = R_f e_i`` (unit vectors, :class:`rmp.maps.FrameAxes`), Jacobian ``-[x_i]_x J_w``.
    Per axis: acceleration ``a_i = k_p (u*_i - x_i) - k_d x_dot_i`` (``k_p = accel_p_gain`` [1/s^2],
    ``k_d = accel_d_gain`` [1/s]); metric ``M_i = mu I`` (``mu = metric_scalar``).
    """

    name = "axis_target_rmp"
    search_space = {"accel_p_gain": (50.0, 800.0), "accel_d_gain": (8.0, 120.0)}
    vectorized = True
    defaults = {"accel_p_gain": 200.0, "accel_d_gain": 30.0, "metric_scalar": 30.0}

    def __init__(
        self, frame: str, rotation=None, axis=None, frame_axis: str = "z", weight: float = 1.0, **params
    ):
        if (rotation is None) == (axis is None):
            raise InvalidGain("OrientationTarget needs exactly one of rotation= (3x3) or axis= (3,)")
        if frame_axis not in AXES:
            raise InvalidGain(f"frame_axis must be one of 'x', 'y', 'z'; got {frame_axis!r}")
        axes = "xyz" if rotation is not None else frame_axis
        super().__init__(FrameAxes(frame, axes), weight, **params)
        self.set_target(rotation=rotation, axis=axis)

    def set_target(self, rotation=None, axis=None) -> None:
        """Set the goal: a rotation (full orientation) or one axis direction, as at construction."""
        if rotation is not None:
            rotation = np.asarray(rotation, dtype=float)
            if rotation.shape != (3, 3):
                raise ShapeError("OrientationTarget.rotation", (3, 3), rotation.shape)
            if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6):
                raise InvalidGain("OrientationTarget.rotation must be a rotation matrix")
            self.goal = rotation.T.copy()  # rows: goal directions of the frame's x, y, z axes
        else:
            axis = np.asarray(axis, dtype=float)
            if axis.shape != (3,) or np.linalg.norm(axis) < 1e-9:
                raise ShapeError("OrientationTarget.axis (non-zero)", (3,), axis.shape)
            self.goal = (axis / np.linalg.norm(axis))[None, :]

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Spring-damper on each axis direction with an isotropic metric."""
        return axis_policy(self.goal, x, xd, self.accel_p_gain, self.accel_d_gain, self.metric_scalar)

    def error_rad(self) -> float:
        """Largest angle between a driven axis and its goal at the last step [rad]."""
        if self.last is None:
            return float("nan")
        cosines = np.clip(np.einsum("pi,pi->p", self.last.task.x, self.goal), -1.0, 1.0)
        return float(np.arccos(cosines).max())


@njit
def axis_policy(goal, x, xd, k_p, k_d, mu):
    """:meth:`OrientationTarget.policy` for axes ``x``, ``xd`` (A, 3): ``a`` (A, 3), ``M = mu I``."""
    A = x.shape[0]
    a, M = np.empty((A, 3)), np.zeros((A, 3, 3))
    for i in range(A):
        for j in range(3):
            a[i, j] = k_p * (goal[i, j] - x[i, j]) - k_d * xd[i, j]
            M[i, j, j] = mu
    return a, M
