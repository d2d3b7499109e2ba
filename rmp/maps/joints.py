"""Joint-space maps: a subset of the joints, or signed distances to their position limits."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rmp.errors import InvalidGain
from rmp.kernels.jit import njit
from rmp.kernels.pullback import accumulate_limits, accumulate_selected
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState


class JointSpace:
    """The coordinates of a subset of joints (all of them by default), as one task of dimension ``m``.

    Map ``x = S q`` with ``S`` the selection matrix (m, nv); Jacobian ``J = S``; curvature ``Jdot q_dot = 0``.
    Only for models whose configuration and velocity coordinates coincide (revolute and prismatic joints).
    """

    def __init__(self, joints: Sequence[str] | None = None):
        self.joints = None if joints is None else list(joints)

    def bind(self, kinematics: Kinematics) -> None:
        """Resolve joint names (raises :class:`rmp.errors.InvalidGain` listing valid ones)."""
        model = kinematics.model
        if model.nq != model.nv:
            raise InvalidGain("JointSpace needs nq == nv (no free-flyer or continuous joints)")
        names = list(model.names)[1:]
        if self.joints is None:
            self.index = np.arange(model.nv)
        else:
            unknown = [j for j in self.joints if j not in names]
            if unknown:
                raise InvalidGain(f"unknown joints {unknown}; valid joints: {', '.join(names)}")
            self.index = np.array([model.joints[model.getJointId(j)].idx_v for j in self.joints])
        self.selection = np.eye(model.nv)[self.index]
        m = len(self.index)
        self._J, self._zeros = _constant(self.selection[None]), _constant(np.zeros((1, m)))
        self._x, self._xd = np.empty((1, m)), np.empty((1, m))
        self._nv = model.nv

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(1, m)`` task state (in buffers that the next step overwrites)."""
        selected_state(kinematics.q, kinematics.v, self.index, self._x, self._xd)
        return TaskState(self._x, self._xd, self._J, self._zeros)

    def pullback_into(self, task: TaskState, a, M, weight: float, f: np.ndarray, A: np.ndarray) -> None:
        """Add ``w S^T M a`` to ``f`` and ``w S^T M S`` to ``A`` without products with the selection ``S``."""
        accumulate_selected(self.index, a, M, weight, f, A)

    def __repr__(self) -> str:
        return f"JointSpace(joints={self.joints})"


class JointLimitDistance:
    """Distances of every joint to both its position limits, as ``2 nv`` stacked 1-D tasks.

    Map ``x = [q - q_min; q_max - q]`` (2 nv, 1); Jacobian ``J = [I; -I]``; curvature ``0``.
    Joints whose limits are infinite or wider than ``max_range`` [rad] are left out.
    """

    def __init__(self, q_min=None, q_max=None, max_range: float = 2.0 * np.pi * 1.999):
        self._q_min, self._q_max, self.max_range = q_min, q_max, max_range

    def bind(self, kinematics: Kinematics) -> None:
        """Take the limits from the model unless given."""
        model = kinematics.model
        q_min = model.lowerPositionLimit if self._q_min is None else np.asarray(self._q_min, float)
        q_max = model.upperPositionLimit if self._q_max is None else np.asarray(self._q_max, float)
        keep = np.isfinite(q_min) & np.isfinite(q_max) & (q_max - q_min < self.max_range)
        self.index = np.flatnonzero(keep)
        self.q_min, self.q_max = q_min[self.index], q_max[self.index]
        eye = np.eye(model.nv)[self.index]
        self.J = _constant(np.concatenate([eye, -eye])[:, None, :])
        k = len(self.index)
        self._zeros = _constant(np.zeros((2 * k, 1)))
        self._x, self._xd = np.empty((2 * k, 1)), np.empty((2 * k, 1))
        self._nv = model.nv

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(2 k, 1)`` task state (in buffers that the next step overwrites)."""
        limit_state(kinematics.q, kinematics.v, self.index, self.q_min, self.q_max, self._x, self._xd)
        return TaskState(self._x, self._xd, self.J, self._zeros)

    def pullback_into(self, task: TaskState, a, M, weight: float, f: np.ndarray, A: np.ndarray) -> None:
        """Diagonal pullback: ``f_j += w (m_lo a_lo - m_hi a_hi)``, ``A_jj += w (m_lo + m_hi)``."""
        accumulate_limits(self.index, a, M, weight, f, A)

    def __repr__(self) -> str:
        return "JointLimitDistance()"


def _constant(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@njit
def selected_state(q, v, index, x, xd):
    """Write ``x = q[index]`` and ``x_dot = v[index]`` (1, m)."""
    for j in range(index.shape[0]):
        x[0, j], xd[0, j] = q[index[j]], v[index[j]]


@njit
def limit_state(q, v, index, q_min, q_max, x, xd):
    """Write the bound distances ``x = [q - q_min; q_max - q]`` and their velocities (2 k, 1)."""
    k = index.shape[0]
    for j in range(k):
        qj, vj = q[index[j]], v[index[j]]
        x[j, 0], x[j + k, 0] = qj - q_min[j], q_max[j] - qj
        xd[j, 0], xd[j + k, 0] = vj, -vj
