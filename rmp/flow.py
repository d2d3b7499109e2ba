"""The RMP flow: push the state forward to every leaf, pull forces and metrics back, resolve at the root.

The leaves may hang on user-defined :class:`rmp.maps.Node` maps, nodes on nodes: the flow is then a tree,
and a map that several nodes or leaves take as input is computed once per step (the kinematics' memo).
"""

from __future__ import annotations

import math

import numpy as np

from rmp.algebra import Pullback, pullback
from rmp.batch import step_batch
from rmp.errors import InvalidGain, NonFiniteError
from rmp.fused import Plan, Rebuild
from rmp.kinematics import Kinematics
from rmp.leaves.base import Leaf
from rmp.maps.base import EDITS
from rmp.maps.node import Node
from rmp.report import FlowReport, LeafReport, consumers, tree
from rmp.resolvers.base import Problem
from rmp.resolvers.deterministic import Deterministic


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
        self._plan: Plan | None = None
        for leaf in leaves:
            self.add(leaf)

    def add(self, leaf: Leaf) -> Leaf:
        """Bind ``leaf`` to the robot and add it; returns the leaf (so it can be kept for updates).

        A leaf on a :class:`rmp.maps.Node` has its chain computed once at the robot's home state (zero
        velocity): a node whose ``psi``, ``J`` or ``J_dot`` returns a wrong shape or a non-finite value raises
        here (:class:`~rmp.errors.ShapeError`, :class:`~rmp.errors.NonFiniteError`, naming the node), and the
        leaf is not added.
        """
        if not isinstance(leaf, Leaf):
            raise InvalidGain(f"Flow.add takes an rmp.leaves.Leaf, got {type(leaf).__name__}")
        leaf.bind(self.robot, self.kinematics)
        if isinstance(leaf.map, Node):
            self._probe(leaf)
        self.leaves.append(leaf)
        self._share()
        self._plan = None
        return leaf

    def _probe(self, leaf: Leaf) -> None:
        """Compute the leaf's node chain at ``(home, 0)`` and let the leaf check the task it gets."""
        try:
            self.kinematics.compute(self.robot.home, np.zeros(self.kinematics.nv))
            leaf.check_task(leaf.map.compute(self.kinematics))
        except Exception as error:
            error.add_note(f"(probing leaf {leaf.name!r} on its nodes at the robot's home state)")
            raise

    def _share(self) -> None:
        """Route every built-in map that several users take through the per-step memo (nodes always are)."""
        users = consumers(self.leaves)
        for leaf in self.leaves:
            if not isinstance(leaf.map, Node):
                leaf.share_map(len(users[id(leaf.map)][1]) > 1)

    def leaf(self, name: str) -> Leaf:
        """Return the first leaf called ``name``.

        Raises :class:`~rmp.errors.InvalidGain` listing the names.
        """
        for leaf in self.leaves:
            if leaf.name == name:
                return leaf
        raise InvalidGain(f"no leaf {name!r}; leaves: {', '.join(leaf.name for leaf in self.leaves)}")

    def pullback(self, q: np.ndarray, v: np.ndarray) -> Problem:
        """Compute the kinematics once and return the summed pulled-back root RMP.

        The built-in leaves run as one compiled program (:mod:`rmp.fused`), with the same result as their
        own pullbacks, bit for bit; each of their ``last`` is computed when read. The other leaves (user
        leaves, leaves on nodes, stochastic leaves, collision leaves with a user's own distance field) run
        their own pullback, and only they may bring a distribution: the problem lists them
        (``Problem.samplers``) for the stochastic resolvers.
        """
        kinematics = self.kinematics
        kinematics.compute(q, v)
        nv = kinematics.nv
        f, M = np.zeros(nv), np.zeros((nv, nv))
        plan = self.plan()
        plan.pullback(kinematics, f, M)
        return Problem(f, M, kinematics.q, kinematics.v, self.leaves, plan.general_indices)

    def plan(self) -> Plan:
        """The compiled program of the flow's built-in leaves (made on first use, again after an ``add``)."""
        plan = self._plan
        if plan is None or plan.edits != EDITS[0]:
            try:
                if plan is not None:
                    plan.refresh()
            except Rebuild:
                plan = None
            if plan is None:
                plan = self._plan = Plan(self.leaves, self.kinematics)
        return plan

    def step(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Return the joint acceleration ``qdd`` (nv,) [rad/s^2] at state ``(q, v)``.

        Raises:
            rmp.errors.ShapeError: if ``q`` or ``v`` has the wrong shape.
            rmp.errors.NonFiniteError: if the state, a leaf's output or the result is not finite.
            rmp.errors.SingularError: if the root metric cannot be inverted.

        """
        qdd = None
        if type(self.resolver) is Deterministic and self.kinematics.chain is not None:
            plan = self.plan()
            if plan.complete:  # every leaf built in: the whole step in one compiled call
                qdd = plan.step(self.kinematics, q, v, self.resolver)
        if qdd is None:
            qdd = self.resolver.resolve(self.pullback(q, v))
        if not math.isfinite(float(qdd @ qdd)):
            raise NonFiniteError(f"resolver {self.resolver!r} returned a non-finite acceleration")
        self.last_qdd = qdd
        return qdd

    def step_batch(self, Q: np.ndarray, V: np.ndarray, threads: int | None = 1) -> np.ndarray:
        """Return the joint accelerations ``(B, nv)`` [rad/s^2] at ``B`` states ``Q`` (B, nq), ``V`` (B, nv).

        Row ``b`` equals ``step(Q[b], V[b])`` to 1e-12, faster per state (compiled calls over blocks of
        states, on ``threads`` threads at once; ``None``: one per core, at least 16 states each; the same
        result bit for bit whatever the split); the flow's per-step state (``leaf.last``, ``last_qdd``) is
        left as it was. Built-in leaves and the deterministic and constrained resolvers batch; see
        :mod:`rmp.batch`.

        Raises:
            rmp.errors.BatchError: if a leaf, the resolver or the robot cannot batch (the message lists what
                can).
            rmp.errors.InvalidGain: if ``threads`` is not a positive integer or ``None``.
            rmp.errors.ShapeError, rmp.errors.NonFiniteError, rmp.errors.SingularError: as :meth:`step`.

        """
        return step_batch(self, Q, V, threads)

    def evaluate(self, q: np.ndarray, v: np.ndarray) -> FlowReport:
        """Per-leaf pulled-back ``(f_i, M_i)``, each leaf's own resolve where defined, and the command.

        ``print`` the report for the tree: nodes and leaves indented under the maps they take, each row with
        its pulled-back force norm, metric trace and share of the total trace (:mod:`rmp.report`).
        """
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
        return FlowReport(reports, problem.f, problem.M, qdd, tree(self.leaves, reports))

    def __repr__(self) -> str:
        return (
            f"Flow(robot={self.robot.name!r}, resolver={self.resolver!r}, "
            f"leaves={[leaf.name for leaf in self.leaves]})"
        )
