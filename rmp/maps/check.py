r"""Finite-difference checks of a user node: ``rmp.maps.check(node, q, v)`` in one line.

At the robot state ``(q, v)`` the node's input ``(x, x_dot)`` comes from its parent chain. For each of the
parent's tasks, with 5-point central differences (step ``h = 1e-4 max(1, |x|)``, truncation ``O(h^4)``):

- ``J``: the node's ``J(x)`` against the differences of ``psi`` along each input coordinate;
- ``J_dot x_dot``: the node's curvature term (its ``J_dot``, or the default difference of ``J``) against
  the difference of ``J`` along ``x_dot``: ``d/dt J(x + t x_dot) x_dot`` at ``t = 0``.

Each error is ``max |computed - reference| / max(1, max |reference|)``: relative for values above one,
absolute below. The whole chain is checked too, against differences in ``q`` of the node's output (its
Jacobian ``J_y`` (m_out, nv) and ``Jdot_y q_dot``); those numbers include the parents' own approximations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from rmp.errors import InvalidGain
from rmp.kinematics import Kinematics
from rmp.maps.node import Node, directional_curvature

#: default tolerance of :attr:`NodeCheck.ok`
TOLERANCE = 1e-6
_STENCIL = ((-2.0, 1.0 / 12.0), (-1.0, -8.0 / 12.0), (1.0, 8.0 / 12.0), (2.0, -1.0 / 12.0))


@dataclass(frozen=True)
class NodeCheck:
    """Worst finite-difference errors of a node at one state (see :mod:`rmp.maps.check`).

    Attributes:
        name: the node's name.
        tasks: number of tasks checked (the parent's ``P``).
        jacobian: worst error of the node's ``J`` against differences of ``psi``.
        curvature: worst error of its ``J_dot x_dot`` against differences of ``J``.
        chain_jacobian: worst error of the chained ``J_y`` against differences in ``q``.
        chain_curvature: worst error of the chained ``Jdot_y q_dot`` against differences along ``v``.
        tolerance: the bound of :attr:`ok`.

    """

    name: str
    tasks: int
    jacobian: float
    curvature: float
    chain_jacobian: float
    chain_curvature: float
    tolerance: float = TOLERANCE

    @property
    def worst(self) -> float:
        """The largest of the node's own two errors."""
        return max(self.jacobian, self.curvature)

    @property
    def ok(self) -> bool:
        """Whether the node's ``J`` and ``J_dot x_dot`` agree with the differences within the tolerance."""
        return bool(self.worst <= self.tolerance)

    def __bool__(self) -> bool:
        return self.ok

    def __repr__(self) -> str:
        verdict = "ok" if self.ok else f"FAILED (tolerance {self.tolerance:g})"
        return (
            f"NodeCheck({self.name!r}, {self.tasks} task(s): J {self.jacobian:.1e}, "
            f"J_dot x_dot {self.curvature:.1e}; chain J {self.chain_jacobian:.1e}, "
            f"chain Jdot q_dot {self.chain_curvature:.1e}: {verdict})"
        )


def check(node: Node, q, v, robot=None, tolerance: float = TOLERANCE) -> NodeCheck:
    """Compare a node's ``J`` and ``J_dot x_dot`` with finite differences at the robot state ``(q, v)``.

    Args:
        node: the node to check.
        q: configuration (nq,) [rad].
        v: velocity (nv,) [rad/s].
        robot: the robot (or its Pinocchio model); by default the model of the flow the node was added to.
            The chain is bound to a kinematics object of the check's own, so a flow's state and its leaves'
            last terms are left as they were (the flow keeps working: maps take the kinematics they are
            given at each step).
        tolerance: the bound of the result's ``ok``.

    Returns:
        a :class:`NodeCheck` (``print`` it, or ``assert check(...).ok``).

    Raises:
        rmp.errors.InvalidGain: if ``node`` is not a node, or is bound to no robot and none is given.

    """
    if not isinstance(node, Node):
        raise InvalidGain(f"rmp.maps.check takes an rmp.maps.Node, got {type(node).__name__}")
    if robot is not None:
        model = getattr(robot, "model", robot)
    elif getattr(node, "kinematics", None) is not None:
        model = node.kinematics.model
    else:
        raise InvalidGain(
            f"node {node.name!r} is not bound to a robot: add a leaf on it to a flow, or pass robot="
        )
    kinematics = Kinematics(model)  # its own: the flow's state and last terms stay as they were
    node.bind(kinematics)
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    kinematics.compute(q, v)
    parent = kinematics.task_state(node.parent)
    jacobian = curvature = 0.0
    for x, xd in zip(parent.x.copy(), parent.xd.copy(), strict=True):
        jacobian = max(jacobian, _node_jacobian_error(node, x))
        curvature = max(curvature, _node_curvature_error(node, x, xd))
    chain_jacobian, chain_curvature = _chain_errors(node, kinematics, q, v)
    return NodeCheck(
        node.name, parent.x.shape[0], jacobian, curvature, chain_jacobian, chain_curvature, tolerance
    )


def _error(computed: np.ndarray, reference: np.ndarray) -> float:
    reference = np.asarray(reference, dtype=float)
    scale = max(1.0, float(np.max(np.abs(reference), initial=0.0)))
    return float(np.max(np.abs(np.asarray(computed, dtype=float) - reference), initial=0.0)) / scale


def _difference(fn, x: np.ndarray, direction: np.ndarray, h: float) -> np.ndarray:
    """``d/ds fn(x + s direction)`` at ``s = 0`` by the 5-point stencil of step ``h``."""
    return sum(w * np.asarray(fn(x + k * h * direction), dtype=float) for k, w in _STENCIL) / h


def _step(x: np.ndarray) -> float:
    return 1e-4 * max(1.0, float(np.linalg.norm(x)))


def _node_jacobian_error(node: Node, x: np.ndarray) -> float:
    h = _step(x)
    eye = np.eye(x.shape[0])
    reference = np.stack([_difference(node.psi, x, eye[i], h).reshape(-1) for i in range(x.shape[0])], axis=1)
    return _error(np.asarray(node.J(x), dtype=float), reference)


def _node_curvature_error(node: Node, x: np.ndarray, xd: np.ndarray) -> float:
    computed = (
        directional_curvature(node.J, x, xd)
        if node.J_dot is None
        else np.asarray(node.J_dot(x, xd), dtype=float) @ xd
    )
    speed = float(np.linalg.norm(xd))
    if speed == 0.0:
        return _error(computed, np.zeros_like(computed))
    u = xd / speed
    reference = _difference(node.J, x, u, _step(x)) @ xd * speed
    return _error(computed, reference)


def _chain_errors(node: Node, kinematics: Kinematics, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Errors of the chained ``J_y`` and ``Jdot_y q_dot`` against differences in ``q``.

    ``nan`` when the parent's task count changes within the stencil (as with a distance cutoff).
    """
    model = kinematics.model

    def at(dq: np.ndarray):
        kinematics.compute(pin.integrate(model, q, dq), v)
        state = node.compute(kinematics)
        return state.x.copy(), state.J.copy()

    x0, J0 = at(np.zeros(model.nv))
    kinematics.compute(q, v)
    jdv0 = node.compute(kinematics).Jdv.copy()
    h = 1e-4
    try:
        columns = []
        for k in range(model.nv):
            dq = np.zeros(model.nv)
            dq[k] = 1.0
            columns.append(sum(w * at(s * h * dq)[0] for s, w in _STENCIL) / h)
        reference_J = np.stack(columns, axis=-1)
        J_along_v = sum(w * at(s * h * v)[1] for s, w in _STENCIL) / h
    except ValueError:  # stacked task count changed between the samples
        return float("nan"), float("nan")
    if reference_J.shape != J0.shape:
        return float("nan"), float("nan")
    return _error(J0, reference_J), _error(jdv0, np.einsum("pmn,n->pm", J_along_v, v))
