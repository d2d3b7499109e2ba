"""One kinematics pass per control step, and vectorized point/frame quantities derived from it.

:class:`Kinematics` computes once per ``(q, v)`` the WORLD joint Jacobian ``J`` (6 x n, columns
``S_k = (v_k, w_k)``: the spatial twist of joint ``k``'s unit motion at the world origin) and its time
derivative ``dJ`` (Pinocchio's ``computeJointJacobiansTimeVariation``). Every task quantity of a point ``p``
rigidly attached to joint ``j`` follows in closed form, for all points at once (``mask[k] = 1`` when joint
``k`` supports ``j``):

- Jacobian: ``J_p[:, k] = mask_k (v_k + w_k x p)``.
- Velocity: ``p_dot = J_p q_dot``.
- Curvature: ``Jdot_p q_dot = sum_k mask_k q_dot_k (dv_k + dw_k x p) + omega x p_dot``,
  with ``omega = sum_k mask_k q_dot_k w_k`` the body's angular velocity.

On a chain of 1-DoF revolute or prismatic joints (every arm here) the joint placements, ``J`` and ``dJ`` come
from one compiled forward pass (:func:`rmp.kernels.points.chain_kinematics`), checked against Pinocchio's
``oMi``, ``J`` and ``dJ`` when the object is made; Pinocchio's own data (:attr:`Kinematics.data`) is then
computed only when asked for. Other models run Pinocchio's pass and read ``data.oMi``. The point formulas
above are compiled too (:mod:`rmp.kernels.points`).
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin

from rmp.errors import FrameNotFound, NonFiniteError, ShapeError
from rmp.kernels import points as kernels
from rmp.kernels.checks import finite2

#: step stamps, unique across every Kinematics object of the process
_STAMPS = itertools.count(1)


class Kinematics:
    """Kinematic state of a model at ``(q, v)``, computed once and shared by every leaf.

    Attributes:
        model: the Pinocchio model.
        data: its Pinocchio data.
        q: configuration of the last :meth:`compute` [rad].
        v: velocity of the last :meth:`compute` [rad/s].
        J: WORLD joint Jacobian, shape ``(6, nv)`` (linear rows first).
        dJ: its time derivative, shape ``(6, nv)``.
        Jt: ``J.T`` (nv, 6), the C-ordered view the compiled kernels take.
        dJt: ``dJ.T`` (nv, 6).
        stamp: a number unique to the last :meth:`compute` (across every ``Kinematics`` object).

    """

    def __init__(self, model: pin.Model):
        self.model = model
        self._data = model.createData()
        self._data_fresh = True
        self.nv = model.nv
        # supports[j, k] = 1 when velocity index k moves joint j (joint 0 is the universe).
        self.supports = np.zeros((model.njoints, model.nv))
        for joint in range(1, model.njoints):
            for parent in model.supports[joint].tolist()[1:]:
                idx_v, nv = model.joints[parent].idx_v, model.joints[parent].nv
                self.supports[joint, idx_v : idx_v + nv] = 1.0
        self.q = np.zeros(model.nq)
        self.v = np.zeros(model.nv)
        self._q_shape, self._v_shape = (model.nq,), (model.nv,)
        self._placements: np.ndarray | None = None
        self._chain = _chain(model)
        self._T = np.empty((model.njoints, 4, 4))
        if self._chain is None:  # views of the Pinocchio data's own matrices, which compute() overwrites
            self.J, self.dJ = self._data.J, self._data.dJ
            self.Jt, self.dJt = self.J.T, self.dJ.T
        else:  # compute() writes the compiled chain's Jacobians here
            self.Jt, self.dJt = np.zeros((model.nv, 6)), np.zeros((model.nv, 6))
            self.J, self.dJ = self.Jt.T, self.dJt.T
        self.stamp = 0
        self._memo: dict[int, tuple] = {}

    def compute(self, q: np.ndarray, v: np.ndarray) -> None:
        """Run the Pinocchio pass at ``(q, v)``.

        Raises:
            ShapeError: if ``q`` is not ``(nq,)`` or ``v`` not ``(nv,)``.
            NonFiniteError: if either holds NaN or infinity.

        """
        q, v = self.checked(q, v)
        if self._chain is None:
            self.q, self.v = q, v
            pin.computeJointJacobiansTimeVariation(self.model, self._data, q, v)  # fills self.J, self.dJ
            self._placements = None
            self.stamp = next(_STAMPS)
        else:
            kernels.chain_kinematics(q, v, *self._chain, self._T, self.Jt, self.dJt)
            self.computed(q, v)

    def checked(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` as float arrays, checked as :meth:`compute` checks them (nothing is computed)."""
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        if q.shape != self._q_shape:
            raise ShapeError("q", self._q_shape, q.shape)
        if v.shape != self._v_shape:
            raise ShapeError("v", self._v_shape, v.shape)
        if not finite2(q, v):
            raise NonFiniteError(f"state must be finite: q={q}, v={v}")
        return q, v

    def computed(self, q: np.ndarray, v: np.ndarray) -> None:
        """Take the state ``(q, v)`` whose compiled chain pass was just written into ``_T``, ``Jt``, ``dJt``.

        For a compiled call that runs :func:`rmp.kernels.points.chain_kinematics` itself (a flow's one-call
        step, :meth:`rmp.fused.Plan.step`) on a chain of 1-DoF joints.
        """
        self.q, self.v = q, v
        self._placements = self._T
        self._data_fresh = False
        self.stamp = next(_STAMPS)

    @property
    def chain(self):
        """The compiled chain pass's ``(chain, axes, local)`` (:func:`rmp.kernels.points.joint_placements`).

        ``None`` when the model is not a chain of 1-DoF joints about fixed axes (Pinocchio's pass runs then).
        """
        return self._chain

    @property
    def data(self) -> pin.Data:
        """Pinocchio's data at the last :meth:`compute` (``oMi``, ``J``, ``dJ``), for calls into Pinocchio.

        On a chain of 1-DoF joints :meth:`compute` runs the compiled pass only, and this runs Pinocchio's
        ``computeJointJacobiansTimeVariation`` at the same state when first asked for.
        """
        if not self._data_fresh:
            pin.computeJointJacobiansTimeVariation(self.model, self._data, self.q, self.v)
            self._data_fresh = True
        return self._data

    def task_state(self, task_map):
        """``task_map.compute(self)``, computed once per step for each map object (identity decides).

        A map shared by several nodes or leaves is computed by its first user; the others get the same
        :class:`rmp.maps.TaskState` until the next :meth:`compute`.
        """
        hit = self._memo.get(id(task_map))
        if hit is not None and hit[0] is task_map and hit[1] == self.stamp:
            return hit[2]
        state = task_map.compute(self)
        self._memo[id(task_map)] = (task_map, self.stamp, state)
        return state

    def joint_placements(self) -> np.ndarray:
        """World placements of every joint as homogeneous matrices ``(njoints, 4, 4)``.

        Computed once per step into a buffer that the next step overwrites.
        """
        if self._placements is None:
            self._placements = np.array([placement.homogeneous for placement in self._data.oMi])
        return self._placements

    def frame_id(self, name: str) -> int:
        """Return the index of frame ``name``.

        Raises:
            FrameNotFound: listing every valid frame name.

        """
        if not self.model.existFrame(name):
            raise FrameNotFound(name, [frame.name for frame in self.model.frames])
        return self.model.getFrameId(name)

    def attach(self, frame_ids: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Express points given in frame coordinates as ``(parent joint, offset in the joint frame)``.

        Args:
            frame_ids: frame index of each point, shape ``(P,)``.
            offsets: point coordinates in its frame [m], shape ``(P, 3)``.

        Returns:
            ``(joints (P,), joint_offsets (P, 3))``.

        """
        frames = self.model.frames
        joints = np.array([frames[int(f)].parentJoint for f in frame_ids], dtype=int)
        joint_offsets = np.array(
            [
                frames[int(f)].placement.act(np.asarray(c, dtype=float))
                for f, c in zip(frame_ids, offsets, strict=True)
            ]
        ).reshape(-1, 3)
        return joints, joint_offsets

    def points(self, joints: np.ndarray, offsets: np.ndarray, out: tuple[np.ndarray, ...] | None = None):
        """Position, velocity, Jacobian and curvature of points attached to joints.

        Args:
            joints: parent joint of each point, shape ``(P,)``.
            offsets: point coordinates in its joint frame [m], shape ``(P, 3)``.
            out: arrays to write into (same shapes as the result); new arrays if ``None``.

        Returns:
            ``(p (P, 3) [m], p_dot (P, 3) [m/s], J (P, 3, nv), Jdot_v (P, 3) [m/s^2])``.

        """
        if out is None:
            P = len(joints)
            out = (np.empty((P, 3)), np.empty((P, 3)), np.empty((P, 3, self.nv)), np.empty((P, 3)))
        kernels.attached_points(
            self.joint_placements(), self.Jt, self.dJt, self.v, self.supports, joints, offsets, *out
        )
        return out

    def positions(self, joints: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """World positions ``(P, 3)`` [m] of points given by parent joint and offset in the joint frame."""
        return kernels.attached_positions(self.joint_placements(), joints, offsets)

    def point_terms(self, joints: np.ndarray, p: np.ndarray):
        """Velocity, Jacobian and curvature of world points ``p`` (P, 3).

        The points move rigidly with ``joints`` (P,).
        """
        return kernels.point_terms(self.Jt, self.dJt, self.v, self.supports, joints, p)


def _chain(model: pin.Model):
    """Arguments of :func:`rmp.kernels.points.joint_placements` for ``model`` (``None`` if it does not apply).

    It applies when every joint is 1-DoF revolute or prismatic about a fixed axis of its frame; the result
    is checked against Pinocchio's own placements at a few configurations.
    """
    n = model.njoints
    kinds, axes = np.zeros(n, dtype=np.int64), np.zeros((n, 3))
    for j in range(1, n):
        joint = model.joints[j]
        if joint.nq != 1 or joint.nv != 1 or joint.idx_q != joint.idx_v:
            return None
        joint_data = joint.createData()
        joint.calc(joint_data, np.zeros(model.nq))
        S = np.asarray(joint_data.S, dtype=float).reshape(6)
        if np.allclose(S[:3], 0.0) and np.isclose(np.linalg.norm(S[3:]), 1.0):
            kinds[j], axes[j] = kernels.REVOLUTE, S[3:]
        elif np.allclose(S[3:], 0.0) and np.isclose(np.linalg.norm(S[:3]), 1.0):
            kinds[j], axes[j] = kernels.PRISMATIC, S[:3]
        else:
            return None
    indices = np.array([joint.idx_q for joint in model.joints], dtype=np.int64)
    chain = (
        np.stack([np.array(model.parents, dtype=np.int64), kinds, np.maximum(indices, 0)], axis=1),
        axes,
        np.array([placement.homogeneous for placement in model.jointPlacements]),
    )
    data = model.createData()
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, model.nq)
        T = np.empty((model.njoints, 4, 4))
        v = rng.uniform(-2.0, 2.0, model.nv)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        expected = np.array([placement.homogeneous for placement in data.oMi])
        T, Jt, dJt = np.empty((model.njoints, 4, 4)), np.empty((model.nv, 6)), np.empty((model.nv, 6))
        kernels.chain_kinematics(q, v, *chain, T, Jt, dJt)
        if not (
            np.allclose(T, expected, atol=1e-12)
            and np.allclose(Jt, data.J.T, atol=1e-12)
            and np.allclose(dJt, data.dJ.T, atol=1e-11)
        ):
            return None
    return chain
