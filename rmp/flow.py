"""The RMP flow: push the state forward to every leaf, pull forces and metrics back, resolve at the root."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rmp.algebra import Pullback, pullback
from rmp.errors import InvalidGain, NonFiniteError
from rmp.kinematics import Kinematics
from rmp.leaves.base import Leaf
from rmp.resolvers.base import Problem
from rmp.resolvers.deterministic import Deterministic


@dataclass(frozen=True)
class LeafReport:
    """One leaf's pulled-back contribution at one state."""

    name: str
    tasks: int
    f: np.ndarray
    M: np.ndarray
    qdd_alone: np.ndarray | None

    @property
    def force_norm(self) -> float:
        """``|f_i|`` of the pulled-back force."""
        return float(np.linalg.norm(self.f))

    @property
    def metric_trace(self) -> float:
        """``tr(M_i)`` of the pulled-back metric."""
        return float(np.trace(self.M))


@dataclass(frozen=True)
class FlowReport:
    """Per-leaf contributions and the resolved command; ``print`` shows a table."""

    leaves: list[LeafReport]
    f: np.ndarray
    M: np.ndarray
    qdd: np.ndarray

    @property
    def dominant(self) -> str | None:
        """Name of the leaf with the largest pulled-back metric trace.

        The one the centroid listens to most.
        """
        active = [leaf for leaf in self.leaves if leaf.tasks]
        return max(active, key=lambda leaf: leaf.metric_trace).name if active else None

    def __str__(self) -> str:
        total = sum(leaf.metric_trace for leaf in self.leaves) or 1.0
        lines = [f"{'leaf':<24}{'tasks':>6}{'|f|':>12}{'tr(M)':>12}{'share':>8}"]
        for leaf in self.leaves:
            share = leaf.metric_trace / total
            lines.append(
                f"{leaf.name:<24}{leaf.tasks:>6}{leaf.force_norm:>12.4g}{leaf.metric_trace:>12.4g}{share:>8.1%}"
            )
        lines.append(f"qdd = {np.array2string(self.qdd, precision=3, suppress_small=True)} rad/s^2")
        return "\n".join(lines)


class Flow:
    """An RMP tree of leaves over one robot, resolved by a policy centroid.

    Args:
        robot: a :class:`robots.Robot` (anything with ``model``, limits, ``home``, ``spheres``).
        resolver: the centroid; :class:`rmp.Deterministic` by default.
        leaves: leaves to add right away.

    """

    def __init__(self, robot, resolver=None, leaves=()):
        self.robot = robot
        self.kinematics = Kinematics(robot.model)
        self.resolver = Deterministic() if resolver is None else resolver
        self.resolver.bind(robot)
        self.leaves: list[Leaf] = []
        self.last_qdd: np.ndarray | None = None
        for leaf in leaves:
            self.add(leaf)

    def add(self, leaf: Leaf) -> Leaf:
        """Bind ``leaf`` to the robot and add it; returns the leaf (so it can be kept for updates)."""
        if not isinstance(leaf, Leaf):
            raise InvalidGain(f"Flow.add takes an rmp.leaves.Leaf, got {type(leaf).__name__}")
        leaf.bind(self.robot, self.kinematics)
        self.leaves.append(leaf)
        return leaf

    def leaf(self, name: str) -> Leaf:
        """Return the first leaf called ``name``.

        Raises :class:`~rmp.errors.InvalidGain` listing the names.
        """
        for leaf in self.leaves:
            if leaf.name == name:
                return leaf
        raise InvalidGain(f"no leaf {name!r}; leaves: {', '.join(leaf.name for leaf in self.leaves)}")

    def pullback(self, q: np.ndarray, v: np.ndarray) -> Problem:
        """Compute the kinematics once and return the summed pulled-back root RMP."""
        self.kinematics.compute(q, v)
        nv = self.kinematics.nv
        total = Pullback(np.zeros(nv), np.zeros((nv, nv)))
        for leaf in self.leaves:
            leaf.pullback(self.kinematics, total)
        return Problem(total.f, total.M, self.kinematics.q, self.kinematics.v, self.leaves)

    def step(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Return the joint acceleration ``qdd`` (nv,) [rad/s^2] at state ``(q, v)``.

        Raises:
            rmp.errors.ShapeError: if ``q`` or ``v`` has the wrong shape.
            rmp.errors.NonFiniteError: if the state, a leaf's output or the result is not finite.
            rmp.errors.SingularError: if the root metric cannot be inverted.

        """
        qdd = self.resolver.resolve(self.pullback(q, v))
        if not math.isfinite(float(qdd @ qdd)):
            raise NonFiniteError(f"resolver {self.resolver!r} returned a non-finite acceleration")
        self.last_qdd = qdd
        return qdd

    def evaluate(self, q: np.ndarray, v: np.ndarray) -> FlowReport:
        """Per-leaf pulled-back ``(f_i, M_i)``, each leaf's own resolve where defined, and the command."""
        problem = self.pullback(q, v)
        reports = []
        for leaf in self.leaves:
            terms = leaf.last
            pb: Pullback = pullback(terms.task.J, terms.task.Jdv, terms.a, terms.M, leaf.weight)
            try:
                alone = np.linalg.lstsq(pb.M, pb.f, rcond=1e-9)[0] if terms.task.count else None
            except np.linalg.LinAlgError:
                alone = None
            reports.append(LeafReport(leaf.name, terms.task.count, pb.f, pb.M, alone))
        qdd = self.resolver.resolve(problem)
        return FlowReport(reports, problem.f, problem.M, qdd)

    def __repr__(self) -> str:
        return (
            f"Flow(robot={self.robot.name!r}, resolver={self.resolver!r}, "
            f"leaves={[leaf.name for leaf in self.leaves]})"
        )
