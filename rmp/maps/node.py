r"""Nodes of the RMP tree: user-defined task maps ``y = psi(x)`` on the output ``x`` of another task map.

A node needs three small functions of its parent's task coordinates, and none of Pinocchio:
``psi(x) -> y`` (m_out,), its Jacobian ``J(x) = dpsi/dx`` (m_out, m_in), and optionally its time derivative
``J_dot(x, x_dot)`` (m_out, m_in). With the parent's task state ``(x, x_dot, J_x, c_x = Jdot_x q_dot)`` the
chain rule gives the node's own, task by task for a parent of ``P`` stacked tasks:

- ``y = psi(x)``, ``y_dot = J x_dot``;
- Jacobian ``J_y = J J_x`` (m_out, nv);
- curvature ``c_y = Jdot_y q_dot = J c_x + J_dot x_dot``.

Without ``J_dot``, ``J_dot x_dot`` is the directional derivative of ``J`` along ``x_dot`` by a central
difference (:func:`directional_curvature`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rmp.errors import InvalidNode, NonFiniteError, ShapeError
from rmp.kernels.jit import njit
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskMap, TaskState

#: relative step of the central difference of J: the cube root of the machine epsilon (about 6.1e-6)
CURVATURE_STEP = float(np.finfo(float).eps) ** (1.0 / 3.0)


def directional_curvature(J: Callable[[np.ndarray], np.ndarray], x: np.ndarray, xd: np.ndarray) -> np.ndarray:
    r"""``J_dot x_dot = (d/dt J(x + t x_dot)) x_dot`` at ``t = 0``, from two evaluations of ``J``.

    With ``u = x_dot / |x_dot|`` and a step ``h = eps^(1/3) max(1, |x|)`` in ``x`` (``eps`` the machine
    epsilon; the step in time is ``h / |x_dot|``):
    ``J_dot x_dot ~= |x_dot| (J(x + h u) - J(x - h u)) x_dot / (2 h)``.

    The truncation error is ``h^2 |d^3 J / du^3| |x_dot|^2 / 6`` and the rounding error about
    ``eps |J| |x_dot|^2 / h``: both near ``1e-10`` relative for a ``J`` that varies on the scale of
    ``max(1, |x|)``, so the result is accurate to ``1e-6`` relative unless ``J`` changes by more than
    its own size over ``1e-3 max(1, |x|)``. Exact (zero) for a constant ``J`` and for ``x_dot = 0``.
    """
    D, scale = jacobian_difference(J, x, xd)
    return D @ xd * scale


def jacobian_difference(J: Callable[[np.ndarray], np.ndarray], x: np.ndarray, xd: np.ndarray, J_x=None):
    """``(D, s)`` with ``J_dot x_dot ~= s D x_dot``: ``D = J(x + h u) - J(x - h u)``, ``s = |x_dot| / (2 h)``.

    See :func:`directional_curvature`; at ``x_dot = 0``, ``D = J(x)`` (``J_x`` if given) and ``s = 0``.
    """
    speed = math.sqrt(float(xd @ xd))
    if speed == 0.0:
        return (np.asarray(J(x), dtype=float) if J_x is None else J_x), 0.0
    h = CURVATURE_STEP * max(1.0, math.sqrt(float(x @ x)))
    u = xd * (h / speed)
    forward = np.asarray(J(x + u), dtype=float)
    return forward - np.asarray(J(x - u), dtype=float), speed / (2.0 * h)


class Node:
    r"""A task map ``y = psi(x)`` whose input is the output ``x`` of ``parent`` (built-in map or node).

    Task map ``y = psi(x(q))`` (m_out,) per task of the parent; Jacobian ``J(x) J_x`` (m_out, nv); velocity
    ``J(x) x_dot``; curvature ``J(x) Jdot_x q_dot + J_dot(x, x_dot) x_dot`` (see :mod:`rmp.maps.node`).
    A parent with ``P`` stacked tasks gives ``P`` stacked tasks, mapped one by one.

    Args:
        parent: the task map whose output is the input (shared parents are computed once per step).
        psi: ``x (m_in,) -> y (m_out,)``; a scalar is taken as one coordinate.
        J: ``x -> dpsi/dx``, shape (m_out, m_in).
        J_dot: ``(x, x_dot) -> dJ/dt``, shape (m_out, m_in); if omitted, ``J_dot x_dot`` comes from a
            central difference of ``J`` along ``x_dot`` (:func:`directional_curvature`).
        name: shown in reports and error messages; ``psi``'s own name by default.

    Raises:
        rmp.errors.InvalidNode: if ``parent`` is not a task map or ``psi``, ``J``, ``J_dot`` not functions.
        rmp.errors.ShapeError: (when computed) ``psi``, ``J`` or ``J_dot`` returned a wrong shape.
        rmp.errors.NonFiniteError: (when computed) one of them returned NaN or infinity.

    Both messages name the node. A flow probes the chain of each leaf it is given at the robot's home
    state; :func:`rmp.maps.check` compares ``J`` and ``J_dot x_dot`` with finite differences.

    Attributes:
        dim: the output dimension ``m_out``, known after the first computation (``None`` before).

    """

    def __init__(
        self,
        parent: TaskMap,
        psi: Callable[[np.ndarray], np.ndarray],
        J: Callable[[np.ndarray], np.ndarray],
        J_dot: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
        name: str | None = None,
    ):
        for label, fn in (("psi", psi), ("J", J)):
            if not callable(fn):
                raise InvalidNode(f"Node {label} must be a function of x, got {type(fn).__name__}")
        if J_dot is not None and not callable(J_dot):
            raise InvalidNode(
                f"Node J_dot must be a function of (x, x_dot) or None, got {type(J_dot).__name__}"
            )
        if not callable(getattr(parent, "compute", None)):
            raise InvalidNode(
                f"Node parent must be a task map (with bind and compute), got {type(parent).__name__}"
            )
        self.parent = parent
        self.psi, self.J, self.J_dot = psi, J, J_dot
        own = getattr(psi, "__name__", "")
        self.name = name if name is not None else (own if own and own != "<lambda>" else "node")
        self.dim: int | None = None
        self._stamp, self._state = -1, None

    @property
    def last(self) -> TaskState | None:
        """The task state of the last computation (``None`` before the first)."""
        return self._state

    @property
    def chain(self) -> list:
        """The node, its parent, its parent's parent... down to the built-in map at the root."""
        out, node = [], self
        while isinstance(node, Node):
            out.append(node)
            node = node.parent
        return [*out, node]

    def bind(self, kinematics: Kinematics) -> None:
        """Bind the parent chain (frames and joints resolved once)."""
        self.parent.bind(kinematics)
        self.kinematics = kinematics
        self._stamp, self._state = -1, None

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(P, m_out)`` task state; computed once per step however many users share it."""
        if self._stamp == kinematics.stamp and self._state is not None:
            return self._state
        state = self.evaluate(kinematics.task_state(self.parent))
        self._stamp, self._state = kinematics.stamp, state
        return state

    def evaluate(self, parent: TaskState) -> TaskState:
        """Map a parent task state through the chain rule (see the class docstring)."""
        P, m_in = parent.x.shape
        if P == 0:
            m = 0 if self.dim is None else self.dim
            nv = parent.J.shape[2]
            return TaskState(np.zeros((0, m)), np.zeros((0, m)), np.zeros((0, m, nv)), np.zeros((0, m)))
        if P == 1:  # the common case: no stacking
            y, Jn, D, scale = self._task(parent.x[0], parent.xd[0], m_in)
            y, Jn, D, scale = y[None], Jn[None], D[None], np.array([scale])
        else:
            rows = [self._task(parent.x[p], parent.xd[p], m_in) for p in range(P)]
            y = np.array([r[0] for r in rows])
            Jn = np.array([r[1] for r in rows])
            D = np.array([r[2] for r in rows])
            scale = np.array([r[3] for r in rows])
        xd, J, Jdv, status = chain_rule(y, Jn, D, scale, parent.xd, parent.J, parent.Jdv)
        if status:
            p, what = divmod(status - 1, 4)
            raise NonFiniteError(
                f"node {self.name!r}: {_WHAT[what]} is not finite at x = {parent.x[p]} (task {p} of {P})"
            )
        return TaskState(y, xd, J, Jdv)

    def _task(self, x: np.ndarray, xd: np.ndarray, m_in: int):
        """``(psi(x), J(x), D, s)`` of one task, shapes checked; ``J_dot x_dot = s D x_dot``."""
        y = np.asarray(self.psi(x), dtype=float)
        if y.ndim == 0:
            y = y.reshape(1)
        m = self.dim
        if m is None:
            if y.ndim != 1 or y.shape[0] == 0:
                raise ShapeError(f"node {self.name!r}: psi(x)", "(m_out,) with m_out >= 1", y.shape)
            m = y.shape[0]
        elif y.shape != (m,):
            raise ShapeError(f"node {self.name!r}: psi(x)", (m,), y.shape)
        Jn = np.asarray(self.J(x), dtype=float)
        if Jn.shape != (m, m_in):
            raise ShapeError(f"node {self.name!r}: J(x) (m_out, m_in)", (m, m_in), Jn.shape)
        if self.J_dot is None:
            D, scale = jacobian_difference(self.J, x, xd, Jn)
            if D.shape != (m, m_in):
                raise ShapeError(f"node {self.name!r}: J(x) near x (m_out, m_in)", (m, m_in), D.shape)
        else:
            D, scale = np.asarray(self.J_dot(x, xd), dtype=float), 1.0
            if D.shape != (m, m_in):
                raise ShapeError(f"node {self.name!r}: J_dot(x, x_dot) (m_out, m_in)", (m, m_in), D.shape)
        self.dim = m
        return y, Jn, D, scale

    def __repr__(self) -> str:
        dim = "?" if self.dim is None else self.dim
        return f"Node({self.name!r}, dim={dim}, parent={self.parent!r})"


_WHAT = ("psi(x)", "J(x)", "J_dot(x, x_dot) x_dot", "the chained task state")


@njit
def chain_rule(y, Jn, D, scale, xd_in, J_in, jdv_in):
    """The node's ``x_dot = J x_dot_in``, ``J = J J_in``, ``Jdot q_dot = J c_in + s D x_dot_in`` for P tasks.

    Shapes: ``y`` (P, m), ``Jn`` and ``D`` (P, m, k), ``scale`` (P,), ``xd_in`` (P, k), ``J_in`` (P, k, nv),
    ``jdv_in`` (P, k); ``s D`` is ``J_dot`` (given, ``s = 1``) or the scaled difference of ``J``
    (:func:`jacobian_difference`). Returns ``(x_dot (P, m), J (P, m, nv), Jdot_v (P, m), status)``;
    ``status`` is 0 when every entry is finite, else ``1 + 4 p + w`` for the first task ``p`` with a
    non-finite ``psi`` (``w = 0``), ``J`` (1), ``J_dot x_dot`` (2) or chained result (3).
    """
    P, m, k = Jn.shape
    nv = J_in.shape[2]
    xd, J, jdv = np.empty((P, m)), np.empty((P, m, nv)), np.empty((P, m))
    for p in range(P):
        for i in range(m):
            if not math.isfinite(y[p, i]):
                return xd, J, jdv, 1 + 4 * p
            for j in range(k):
                if not math.isfinite(Jn[p, i, j]):
                    return xd, J, jdv, 2 + 4 * p
            c = 0.0
            for j in range(k):
                c += D[p, i, j] * xd_in[p, j]
            c *= scale[p]
            if not math.isfinite(c):
                return xd, J, jdv, 3 + 4 * p
            s, t = 0.0, c
            for j in range(k):
                s += Jn[p, i, j] * xd_in[p, j]
                t += Jn[p, i, j] * jdv_in[p, j]
            xd[p, i], jdv[p, i] = s, t
            finite = math.isfinite(s) and math.isfinite(t)
            for n in range(nv):
                s = 0.0
                for j in range(k):
                    s += Jn[p, i, j] * J_in[p, j, n]
                J[p, i, n] = s
                finite = finite and math.isfinite(s)
            if not finite:
                return xd, J, jdv, 4 + 4 * p
    return xd, J, jdv, 0
