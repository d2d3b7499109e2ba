"""What a flow reports at one state: each leaf's pulled-back RMP, arranged as the RMP tree.

The tree's vertices are task maps and its leaves are the flow's leaves. A map gets a row of its own when it
is a :class:`rmp.maps.Node` or feeds more than one user (nodes or leaves) or a node; a leaf alone on its
built-in map is a row at the top, as in a flat table. A map's row sums what hangs under it: the norm of
the summed pulled-back force, the summed metric trace and its share.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from rmp.maps.node import Node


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
class MapReport:
    """A task map of the tree (a node, or a built-in map with several users) and what hangs under it.

    Attributes:
        name: the map's label (a node's name and output dimension, or a built-in map's class and frame).
        tasks: stacked tasks ``P`` of the map at this state (``None`` if unknown).
        children: the nodes and leaves that take this map's output, in the order they were added.

    """

    name: str
    tasks: int | None
    children: tuple[MapReport | LeafReport, ...]

    def leaves(self) -> Iterator[LeafReport]:
        """Every leaf under this map, depth first."""
        for child in self.children:
            if isinstance(child, MapReport):
                yield from child.leaves()
            else:
                yield child

    @property
    def f(self) -> np.ndarray:
        """Sum of the pulled-back forces of the leaves under this map."""
        forces = [leaf.f for leaf in self.leaves()]
        return np.sum(forces, axis=0) if forces else np.zeros(0)

    @property
    def force_norm(self) -> float:
        """``|sum_i f_i|`` over the leaves under this map."""
        return float(np.linalg.norm(self.f))

    @property
    def metric_trace(self) -> float:
        """``sum_i tr(M_i)`` over the leaves under this map."""
        return float(sum(leaf.metric_trace for leaf in self.leaves()))


@dataclass(frozen=True)
class FlowReport:
    """Per-leaf contributions and the resolved command; ``print`` shows the tree (or a table)."""

    leaves: list[LeafReport]
    f: np.ndarray
    M: np.ndarray
    qdd: np.ndarray
    tree: tuple[MapReport | LeafReport, ...] = field(default=())

    @property
    def dominant(self) -> str | None:
        """Name of the leaf with the largest pulled-back metric trace.

        The one the centroid listens to most.
        """
        active = [leaf for leaf in self.leaves if leaf.tasks]
        return max(active, key=lambda leaf: leaf.metric_trace).name if active else None

    def rows(self) -> list[tuple[str, MapReport | LeafReport]]:
        """``(indented label, entry)`` of every row of the printed tree, top to bottom."""
        out: list[tuple[str, MapReport | LeafReport]] = []

        def visit(entry, prefix: str, tail: str) -> None:
            out.append((prefix + entry.name, entry))
            if isinstance(entry, MapReport):
                for k, child in enumerate(entry.children):
                    last = k == len(entry.children) - 1
                    visit(child, tail + ("└─ " if last else "├─ "), tail + ("   " if last else "│  "))

        for entry in self.tree or self.leaves:
            visit(entry, "", "")
        return out

    def __str__(self) -> str:
        total = sum(leaf.metric_trace for leaf in self.leaves) or 1.0
        rows = self.rows()
        width = max([24, *(len(label) + 2 for label, _ in rows)])
        head = "tree" if any(isinstance(entry, MapReport) for entry in self.tree) else "leaf"
        lines = [f"{head:<{width}}{'tasks':>6}{'|f|':>12}{'tr(M)':>12}{'share':>8}"]
        for label, entry in rows:
            tasks = "" if entry.tasks is None else entry.tasks
            trace = entry.metric_trace
            lines.append(
                f"{label:<{width}}{tasks:>6}{entry.force_norm:>12.4g}{trace:>12.4g}{trace / total:>8.1%}"
            )
        lines.append(f"qdd = {np.array2string(self.qdd, precision=3, suppress_small=True)} rad/s^2")
        return "\n".join(lines)


def consumers(leaves: Sequence) -> dict[int, tuple[object, list]]:
    """Every map of the tree under ``leaves``, keyed by ``id``: ``(map, [its users: nodes and leaves])``.

    In the order of first use; identity, not equality, makes two users share a map.
    """
    out: dict[int, tuple[object, list]] = {}
    for leaf in leaves:
        user, task_map = leaf, leaf.map
        while True:
            entry = out.setdefault(id(task_map), (task_map, []))
            if any(u is user for u in entry[1]):
                break
            entry[1].append(user)
            if not isinstance(task_map, Node) or len(entry[1]) > 1:
                break  # a built-in map, or a node whose own chain is already recorded
            user, task_map = task_map, task_map.parent
    return out


def label(task_map) -> str:
    """A short name of a map in the printed tree."""
    if isinstance(task_map, Node):
        return f"{task_map.name} (node, {'?' if task_map.dim is None else task_map.dim}-D)"
    frame = getattr(task_map, "frame", None)
    return f"{type(task_map).__name__}({frame})" if frame else type(task_map).__name__


def tree(leaves: Sequence, reports: Sequence[LeafReport]) -> tuple[MapReport | LeafReport, ...]:
    """Arrange the leaf reports (one per leaf, same order) as the RMP tree (see the module docstring)."""
    users = consumers(leaves)
    report_of = {id(leaf): report for leaf, report in zip(leaves, reports, strict=True)}

    def shown(task_map) -> bool:
        entries = users[id(task_map)][1]
        return isinstance(task_map, Node) or len(entries) > 1 or any(isinstance(u, Node) for u in entries)

    def entry(user) -> MapReport | LeafReport:
        if id(user) in report_of and not isinstance(user, Node):
            return report_of[id(user)]
        return vertex(user)

    def vertex(task_map) -> MapReport:
        state = task_map.last if isinstance(task_map, Node) else None
        tasks = None if state is None else state.x.shape[0]
        return MapReport(label(task_map), tasks, tuple(entry(u) for u in users[id(task_map)][1]))

    top: list[MapReport | LeafReport] = []
    for task_map, entries in users.values():
        if isinstance(task_map, Node):
            continue  # reached from its root map
        if shown(task_map):
            top.append(vertex(task_map))
        else:
            top.extend(entry(u) for u in entries)
    return tuple(top)
