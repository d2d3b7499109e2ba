"""The resolver contract: turn the pulled-back root RMP (and, if needed, the leaves' terms) into ``qdd``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np


class Problem(NamedTuple):
    """What a resolver sees at one control step.

    Attributes:
        f: summed pulled-back force ``sum_i w_i J_i^T M_i (a_i - Jdot_i q_dot)`` (nv,).
        M: summed pulled-back metric ``A = sum_i w_i J_i^T M_i J_i`` (nv, nv).
        q: joint positions [rad].
        v: joint velocities [rad/s].
        leaves: the flow's leaves; each holds its terms of this step in ``leaf.last``.
        samplers: the indices (into ``leaves``) of the leaves that may bring a distribution this step;
            ``None``: any of them. A flow passes the leaves outside its compiled program: a resolver that
            looks for stochastic leaves reads only their ``last`` (reading a compiled leaf's ``last`` makes
            it compute its terms, which the step did not need).

    """

    f: np.ndarray
    M: np.ndarray
    q: np.ndarray
    v: np.ndarray
    leaves: Sequence
    samplers: Sequence[int] | None = None

    def candidates(self):
        """``(index, leaf)`` of the leaves that may bring a distribution (:attr:`samplers`), in flow order."""
        if self.samplers is None:
            return enumerate(self.leaves)
        return ((i, self.leaves[i]) for i in self.samplers)


class Resolver(Protocol):
    """A policy centroid in joint space."""

    name: str

    def bind(self, robot) -> None:
        """Take what the resolver needs from the robot (limits)."""

    def resolve(self, problem: Problem) -> np.ndarray:
        """Return the joint acceleration [rad/s^2], finite, or raise a typed :mod:`rmp.errors` error."""
