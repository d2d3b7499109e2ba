"""The leaf contract: a task map plus a policy ``(x, x_dot) -> (a, M)``; the base class does the rest.

A leaf owns all its tasks (points, pairs, joints) as stacked arrays. Subclasses set ``name`` (the production
RMPflow family name, e.g. ``"target_rmp"``), ``defaults`` (every parameter with its default value), optionally
``search_space`` (the parameters a tuner may vary, each with a ``(low, high)`` range around its default), and
implement :meth:`Leaf.policy`. A *vectorized* leaf receives ``x, x_dot`` of shape ``(P, m)`` and returns ``a``
(P, m) and ``M`` (P, m, m); a non-vectorized leaf (the default for user leaves) receives one task at a time,
shapes ``(m,)``, and returns ``a`` (m,) and ``M`` (m, m).

A leaf with one task may be *stochastic*: its policy returns a distribution
(:class:`rmp.distributions.Samples` or :class:`~rmp.distributions.Gaussian`) in place of ``a``. A policy may
also return ``None``: the leaf is inactive at this state and contributes nothing.

The task map may be a user-defined :class:`rmp.maps.Node` (a node of the RMP tree): a built-in leaf on a
node has its policy's output shapes checked at every step (they are trusted only on the leaf's own map).
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import numpy as np

from rmp.algebra import Pullback
from rmp.distributions import Distribution, Gaussian, Samples, check_distribution
from rmp.errors import InvalidGain, NonFiniteError, ShapeError
from rmp.kernels.checks import finite2
from rmp.kernels.pullback import accumulate
from rmp.kinematics import Kinematics
from rmp.maps.base import EDITS, TaskMap, TaskState
from rmp.maps.node import Node


class LeafTerms(NamedTuple):
    """Everything a leaf produced at one step.

    Its task state, its canonical RMPs (a, M), and its distribution.

    For a stochastic leaf (one task whose policy returned a :mod:`rmp.distributions` object), ``a`` holds the
    distribution's mean and ``distribution`` the distribution; otherwise ``distribution`` is ``None``.
    """

    task: TaskState
    a: np.ndarray
    M: np.ndarray
    distribution: Distribution | None = None


class Leaf:
    """Base class of every RMP leaf.

    Args:
        task_map: the leaf's task map (see :mod:`rmp.maps`).
        weight: scalar weight ``w`` of the leaf in the centroid (>= 0).
        name: this leaf's name in reports and errors (the class's family name by default); every built-in
            leaf passes it through, e.g. ``rmp.leaves.Target(node, [0.1], name="hover")``.
        **params: overrides of :attr:`defaults`; an unknown name raises :class:`~rmp.errors.InvalidGain`
            listing the valid ones.

    """

    name: ClassVar[str] = "leaf"
    defaults: ClassVar[dict[str, float]] = {}
    #: parameters a tuner may vary, each with its ``(low, high)`` range, searched on a log scale
    search_space: ClassVar[dict[str, tuple[float, float]]] = {}
    vectorized: ClassVar[bool] = False
    #: a stochastic leaf whose Gaussian covariance was validated once (skips the per-step PSD test)
    trusted_covariance: ClassVar[bool] = False

    def __init__(self, task_map: TaskMap, weight: float = 1.0, name: str | None = None, **params: Any):
        if name is not None:
            self.name = str(name)
        self.map = task_map
        self.weight = float(weight)
        if not np.isfinite(self.weight) or self.weight < 0.0:
            raise InvalidGain(f"{self.name}: weight must be finite and >= 0, got {weight}")
        unknown = sorted(set(params) - set(self.defaults))
        if unknown:
            valid = ", ".join(sorted(self.defaults)) or "(none)"
            raise InvalidGain(
                f"{self.name}: unknown parameter(s) {', '.join(unknown)}; valid parameters: {valid}"
            )
        self.params = {**self.defaults, **params}
        for key, value in self.params.items():
            if isinstance(value, int | float) and not np.isfinite(value):
                raise InvalidGain(f"{self.name}: parameter {key} must be finite, got {value}")
        for key, value in self.params.items():
            setattr(self, key, value)
        self.robot = None
        self._last: LeafTerms | None = None
        self._last_stamp = 0
        self._source = None
        self._pullback_into = None
        self._task = self._unbound
        self._trusted = True

    def __setattr__(self, name: str, value: Any) -> None:
        """Set an attribute; a public one (a parameter, a goal) counts as an edit (:data:`rmp.maps.EDITS`).

        A flow's compiled program repacks an edited leaf's parameters before its next step. Assign new
        values (``leaf.position = p``, :meth:`set_target`) rather than editing arrays in place.
        """
        object.__setattr__(self, name, value)
        if name[0] != "_":
            EDITS[0] += 1
            object.__setattr__(self, "_edited", EDITS[0])

    @property
    def last(self) -> LeafTerms | None:
        """The leaf's terms of the last step (``None`` before the first).

        After a compiled flow step (:mod:`rmp.fused`) they are computed when first read.
        """
        source = self._source
        if source is not None and source.stamp > self._last_stamp:
            kinematics = source.kinematics
            if kinematics.stamp != source.stamp:
                kinematics.compute(source.q, source.v)
            self.evaluate(kinematics)
            self._last_stamp = max(self._last_stamp, source.stamp)
        return self._last

    @last.setter
    def last(self, terms: LeafTerms | None) -> None:
        self._last = terms

    def bind(self, robot, kinematics: Kinematics) -> None:
        """Attach the leaf to a robot (called by :meth:`rmp.Flow.add`)."""
        self.robot = robot
        self.map.bind(kinematics)
        self._pullback_into = getattr(self.map, "pullback_into", None)
        self._task = self.map.compute
        self._trusted = not isinstance(self.map, Node)

    def share_map(self, shared: bool) -> None:
        """Compute the map through the kinematics' per-step memo when other members of the tree use it too.

        Called by :class:`rmp.Flow`; an unshared map is computed directly (no memo lookup).
        """
        self._task = self._shared_task if shared else self.map.compute

    def _shared_task(self, kinematics: Kinematics) -> TaskState:
        return kinematics.task_state(self.map)

    def check_task(self, task: TaskState) -> None:
        """Check that the leaf fits its map's task state (called once when a flow probes a node chain).

        The base accepts any task; a leaf with fixed dimensions raises :class:`~rmp.errors.ShapeError`.
        """

    def _unbound(self, kinematics: Kinematics) -> TaskState:
        raise InvalidGain(f"{self.name}: bind the leaf to a robot first (rmp.Flow.add does)")

    def policy(self, x: np.ndarray, xd: np.ndarray):
        """Return the desired task acceleration ``a`` and metric ``M`` at ``(x, x_dot)``."""
        raise NotImplementedError(f"{type(self).__name__} must implement policy(x, xd) -> (a, M)")

    def evaluate(self, kinematics: Kinematics) -> LeafTerms:
        """Compute the task state and the policy at the kinematics' state.

        Built-in (vectorized) leaves are trusted to return the documented shapes on their own maps; the root
        resolve still rejects non-finite values. A user leaf's outputs, and any leaf's on a
        :class:`rmp.maps.Node`, are checked for shape and finiteness here, naming the leaf.
        """
        task = self._task(kinematics)
        P, m = task.x.shape
        if P == 0:
            terms = self._inactive(task)
        elif self.vectorized:
            out = self.policy(task.x, task.xd)
            if out is None:
                terms = self._inactive(task)
            elif type(out[0]) is np.ndarray and out[0].ndim == 2 and self._trusted:  # the common case
                terms = LeafTerms(task, out[0], out[1])
            elif isinstance(out[0], Samples | Gaussian):
                terms = self._stochastic(task, out, P, m)
            else:
                a, M = out
                if m == 1 and a.ndim == 1:
                    a, M = a[:, None], M[:, None, None]
                if not self._trusted:
                    a, M = self._check(a, M, P, m)
                terms = LeafTerms(task, a, M)
        else:
            rows = [self.policy(task.x[p], task.xd[p]) for p in range(P)]
            if any(r is None for r in rows):
                if P != 1:
                    raise InvalidGain(f"{self.name}: only a single-task leaf may return None from its policy")
                terms = self._inactive(task)
            elif isinstance(rows[0][0], Samples | Gaussian):
                terms = self._stochastic(task, rows[0], P, m)
            else:
                a = np.array([np.asarray(r[0], dtype=float).reshape(-1) for r in rows])
                M = np.array([np.asarray(r[1], dtype=float) for r in rows])
                terms = LeafTerms(task, *self._check(a, M, P, m))
        self._last, self._last_stamp = terms, kinematics.stamp
        return terms

    def _inactive(self, task: TaskState) -> LeafTerms:
        m, nv = task.x.shape[1], task.J.shape[2]
        empty = TaskState(np.zeros((0, m)), np.zeros((0, m)), np.zeros((0, m, nv)), np.zeros((0, m)))
        return LeafTerms(empty, np.zeros((0, m)), np.zeros((0, m, m)))

    def _stochastic(self, task: TaskState, out, P: int, m: int) -> LeafTerms:
        if P != 1:
            raise InvalidGain(
                f"{self.name}: only a single-task leaf may return a distribution (it has {P} tasks)"
            )
        distribution = check_distribution(out[0], m, self.name, self.trusted_covariance)
        M = np.asarray(out[1], dtype=float)  # (m, m), or (1, m, m) from a vectorized policy
        a, M = self._check(distribution.mean[None], M[None] if M.shape == (m, m) else M, 1, m)
        return LeafTerms(task, a, M, distribution)

    def _check(self, a, M, P: int, m: int):
        a = np.asarray(a, dtype=float)
        M = np.asarray(M, dtype=float)
        if a.shape == (P,) and m == 1:
            a = a[:, None]
        if M.shape == (P,) and m == 1:
            M = M[:, None, None]
        if a.shape != (P, m):
            raise ShapeError(f"{self.name}: policy acceleration", (P, m), a.shape)
        if M.shape != (P, m, m):
            raise ShapeError(f"{self.name}: policy metric", (P, m, m), M.shape)
        if not finite2(a, M):
            raise NonFiniteError(f"{self.name}: policy returned a non-finite acceleration or metric")
        return a, M

    def pullback(self, kinematics: Kinematics, out: Pullback | None = None) -> Pullback:
        """Evaluate the leaf and pull its RMPs back to joint space, adding into ``out`` if given.

        The pullback goes through the map's own ``pullback_into`` if it has one (a structured Jacobian),
        else through :func:`rmp.kernels.pullback.accumulate`.
        """
        terms = self.evaluate(kinematics)
        if out is None:
            out = Pullback(np.zeros(kinematics.nv), np.zeros((kinematics.nv, kinematics.nv)))
        task = terms.task
        if task.x.shape[0] == 0:
            return out
        fast = self._pullback_into
        if fast is not None:
            fast(task, terms.a, terms.M, self.weight, out.f, out.M)
        else:
            accumulate(task.J, task.Jdv, terms.a, terms.M, self.weight, out.f, out.M)
        return out

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({self.map!r}, weight={self.weight}{', ' if params else ''}{params})"
