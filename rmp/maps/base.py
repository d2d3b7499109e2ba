"""The task-map contract: a map turns the kinematic state into task coordinates ``x`` and their terms."""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from rmp.kinematics import Kinematics

#: edits of leaf parameters and obstacles so far (one counter for the process): a compiled flow program
#: (:mod:`rmp.fused`) repacks its parameters when it moved; :func:`edited` moves it.
EDITS = [0]


def edited() -> int:
    """Count one edit and return its number (objects keep it as their ``_edited`` stamp)."""
    EDITS[0] += 1
    return EDITS[0]


class TaskState(NamedTuple):
    """Task coordinates of ``P`` stacked tasks of dimension ``m`` at one ``(q, q_dot)``.

    Built-in maps write into buffers of their own that the next :meth:`TaskMap.compute` overwrites, and
    constant Jacobians are read-only: copy what you keep across steps.

    Attributes:
        x: task values, shape ``(P, m)``.
        xd: task velocities ``J q_dot``, shape ``(P, m)``.
        J: task Jacobians, shape ``(P, m, nv)``.
        Jdv: curvature terms ``Jdot q_dot``, shape ``(P, m)``.

    """

    x: np.ndarray
    xd: np.ndarray
    J: np.ndarray
    Jdv: np.ndarray

    @property
    def count(self) -> int:
        """Number of stacked tasks ``P``."""
        return self.x.shape[0]


class TaskMap(Protocol):
    """A task map ``x = psi(q)``: ``bind`` once to a model, ``compute`` once per control step."""

    def bind(self, kinematics: Kinematics) -> None:
        """Resolve names (frames, joints) against the model; raise a typed error if one is unknown."""

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the stacked task state at the kinematics' current ``(q, q_dot)``."""


def empty_state(m: int, nv: int) -> TaskState:
    """A task state with no task (every leaf accepts it and contributes nothing)."""
    return TaskState(np.zeros((0, m)), np.zeros((0, m)), np.zeros((0, m, nv)), np.zeros((0, m)))
