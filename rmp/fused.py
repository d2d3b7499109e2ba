"""The built-in leaves of a flow packed into one compiled program (the fast path of :class:`rmp.Flow`).

:class:`Plan` splits a flow's leaves, in order, into *runs*: consecutive built-in leaves on their own maps
(the kinds of :data:`rmp.fused_layout.FUSED`, packed by :mod:`rmp.fused_layout`) become one call of
:func:`rmp.kernels.fused.pullback_program`, and every other leaf (a user leaf, a leaf on a
:class:`rmp.maps.Node`, a stochastic leaf, a collision leaf with a user's own distance field) keeps its own
:meth:`rmp.leaves.Leaf.pullback`. The order of the leaves, and so every sum, is unchanged: the fast path
gives the same root RMP, bit for bit.

Parameters are packed when the plan is made and again whenever a leaf attribute or a leaf's obstacles
change (:data:`rmp.maps.base.EDITS` counts the edits). After a fused step each fused leaf's ``last``
(:class:`rmp.leaves.LeafTerms`) is computed only if someone reads it.
"""

from __future__ import annotations

import numpy as np

from rmp.algebra import Pullback, solve_error
from rmp.fused_layout import (
    FUSED,
    field_data,
    field_headers,
    flat_floats,
    flat_ints,
    fusible,
    fusible_kinds,
    obstacle_rows,
)
from rmp.geometry import distance
from rmp.kernels import fused as kernel
from rmp.kernels import solve
from rmp.maps.base import EDITS

__all__ = ["FUSED", "Plan", "Rebuild", "fusible", "fusible_kinds"]

#: the kinds whose entries write task pairs (and so hold a pair offset at ``ints[2]``)
COLLISIONS = (kernel.COLLISION, kernel.FIELD_COLLISION)


class Plan:
    """The packed program of one flow's leaves (see the module docstring).

    Attributes:
        runs: ``("fused", start, stop)`` program ranges and ``("leaf", leaf)`` entries, in flow order.
        fused: the leaves inside the program, in order.
        general: the leaves outside it.
        general_indices: their indices among the flow's leaves (the only leaves that may bring a
            distribution: every fused kind is deterministic).
        stamp: the kinematics stamp of the last fused step (0 before any).

    """

    def __init__(self, leaves, kinematics):
        self.kinematics = kinematics
        self.leaves = list(leaves)
        self.fused = [leaf for leaf in self.leaves if fusible(leaf)]
        self.general = [leaf for leaf in self.leaves if not fusible(leaf)]
        self.general_indices = tuple(i for i, leaf in enumerate(self.leaves) if not fusible(leaf))
        self.runs: list[tuple] = []
        index = 0
        for leaf in self.leaves:
            if fusible(leaf):
                if self.runs and self.runs[-1][0] == "fused":
                    self.runs[-1] = ("fused", self.runs[-1][1], index + 1)
                else:
                    self.runs.append(("fused", index, index + 1))
                index += 1
            else:
                self.runs.append(("leaf", leaf))
        self.stamp = 0
        self.q = self.v = None
        for leaf in self.leaves:
            leaf._source = self if fusible(leaf) else None
        self.pack()

    @property
    def complete(self) -> bool:
        """Whether every leaf is inside the program."""
        return not self.general

    def _edited(self, leaf) -> int:
        return max(getattr(leaf, "_edited", 0), getattr(leaf.map, "_edited", 0))

    def pack(self) -> None:
        """Pack every fused leaf's current parameters into the program's arrays."""
        self.segments = [FUSED[type(leaf)][1](leaf) for leaf in self.fused]
        self._lay_out()

    def _lay_out(self) -> None:
        """Lay the segments (and the fields' data) out into the program and its arrays."""
        rows, fo, io, outputs, pair_size = [], 0, 0, 0, 0
        self._collisions, self._self_collisions = [], []
        self._obstacle_layout: dict[int, tuple[int, int, int]] = {}  # id(leaf) -> (entry, params, velocities)
        for kind, floats, ints in self.segments:
            out = 0
            if kind == kernel.SELF_COLLISION:
                out = outputs
                self._self_collisions.append((len(rows), out))
                outputs += 3
            if kind in COLLISIONS:
                leaf = self.fused[len(rows)]
                self._obstacle_layout[id(leaf)] = (len(rows), *(fo + at for at in obstacle_rows(leaf)))
                ints[2] = pair_size
                out = outputs
                self._collisions.append((len(rows), out, pair_size, int(ints[0] * ints[1])))
                pair_size += int(ints[0] * ints[1])
                outputs += 3
            rows.append((kind, fo, io, out))
            fo, io = fo + len(floats), io + len(ints)
        self.program = np.array(rows, dtype=np.int64).reshape(-1, 4)
        data_floats, data_ints = self._place_fields(fo, io)
        self.F = flat_floats(np.zeros(0), *(floats for _, floats, _ in self.segments), *data_floats)
        self.I = flat_ints(np.zeros(0), *(ints for _, _, ints in self.segments), *data_ints)  # noqa: E741
        self.out = np.zeros(max(outputs, 1))
        self.pairs = np.zeros((max(pair_size, 1), 2), dtype=np.int64)
        self.packed = [self._edited(leaf) for leaf in self.fused]
        self.edits = EDITS[0]

    def _place_fields(self, fo: int, io: int) -> tuple[list, list]:
        """Place every field's data once after the segments (which end at ``fo``, ``io``).

        Writes the field collision entries' headers; returns the data parts in order. Each such entry's
        fields are remembered (``_fields``): an edit that keeps them repacks the entry in place.
        """
        floats, ints, placed = [], [], {}
        self._fields = {}
        for e, leaf in enumerate(self.fused):
            kind, _, segment = self.segments[e]
            if kind != kernel.FIELD_COLLISION:
                continue
            headers = segment[field_headers(segment)].reshape(-1, 3)
            for g, field in enumerate(leaf.map._field_list):
                if id(field) not in placed:
                    field_kind, float_parts, int_parts = field_data(field)
                    placed[id(field)] = (field_kind, fo, io)
                    floats += float_parts
                    ints += int_parts
                    fo += sum(np.size(part) for part in float_parts)
                    io += sum(np.size(part) for part in int_parts)
                field_kind, at_float, at_int = placed[id(field)]
                headers[g] = field_kind, at_float - self.program[e, 1], at_int - self.program[e, 2]
            self._fields[e] = list(leaf.map._field_list)  # the objects: a freed one's id may come back
        return floats, ints

    def refresh(self) -> None:
        """Repack the leaves edited since the last packing.

        In place when a leaf's sizes (and fields) stay; otherwise its new segment and the others' as they
        are are laid out afresh (a new cloud frame costs its own segment and the copies, not every packer).
        """
        lay_out = False
        for e, leaf in enumerate(self.fused):
            if self._edited(leaf) == self.packed[e]:
                continue
            if not fusible(leaf):
                raise Rebuild
            kind, floats, ints = FUSED[type(leaf)][1](leaf)
            old_kind, old_floats, old_ints = self.segments[e]
            self.segments[e], self.packed[e] = (kind, floats, ints), self._edited(leaf)
            if kind != old_kind or len(floats) != len(old_floats) or len(ints) != len(old_ints):
                lay_out = True
            elif kind == kernel.FIELD_COLLISION and not _same(self._fields[e], leaf.map._field_list):
                lay_out = True  # other fields: their data go where the old ones were
            if lay_out:
                continue
            if kind in COLLISIONS:
                ints[2] = old_ints[2]
            if kind == kernel.FIELD_COLLISION:  # the same fields: their data stay where they are
                at = field_headers(ints)
                ints[at] = old_ints[at]
            _, fo, io, _ = self.program[e]
            self.F[fo : fo + len(floats)] = floats
            self.I[io : io + len(ints)] = ints
        if lay_out:
            self._lay_out()
        self.edits = EDITS[0]

    def moved(self, leaf, index: int) -> None:
        """Copy obstacle ``index`` of the fused collision ``leaf`` from its map into the program, in place.

        After :meth:`rmp.maps.SphereObstacleDistance.replace_obstacle` (``index`` among all the obstacles,
        a primitive): its parameter row and velocity are the only floats of the leaf's segment that change
        (the layout of :func:`rmp.fused_layout._collision`, with fields or not).
        """
        e, params, velocities = self._obstacle_layout[id(leaf)]
        obstacles, width, at = leaf.map.obstacles, distance.PARAMS, leaf.map.primitive_row(index)
        p, v = params + width * at, velocities + 3 * at
        row, velocity = obstacles.params[at], obstacles.velocities[at]
        self.F[p : p + width], self.F[v : v + 3] = row, velocity
        fo, segment = self.program[e, 1], self.segments[e][1]  # the segment's copy too
        segment[p - fo : p - fo + width], segment[v - fo : v - fo + 3] = row, velocity

    def step(self, kinematics, q: np.ndarray, v: np.ndarray, resolver) -> np.ndarray | None:
        """A whole deterministic step in one compiled call: the kinematics, the program and the resolve.

        For a complete plan on a chain of 1-DoF joints with a :class:`rmp.Deterministic` resolver; the same
        calls as :meth:`rmp.Flow.pullback` then ``resolver.resolve``, so the same bits. Returns ``None``
        (nothing but the kinematics done) when a self-collision entry yields: the caller takes the general
        path. Raises the resolver's errors.
        """
        q, v = kinematics.checked(q, v)
        nv = kinematics.nv
        f, A = np.zeros(nv), np.zeros((nv, nv))
        qdd, status = kernel.step_state(
            q, v, *kinematics.chain, kinematics._T, kinematics.Jt, kinematics.dJt, kinematics.supports,
            self.program, self.F, self.I, f, A, self.out, self.pairs, resolver.metric_scale, resolver.ridge,
            resolver.max_accel,
        )  # fmt: skip
        kinematics.computed(q, v)
        if status == kernel.YIELDED:
            return None
        self._take(kinematics, ())
        if status != solve.OK:
            raise solve_error(status, resolver.ridge)
        return qdd

    def pullback(self, kinematics, f: np.ndarray, A: np.ndarray) -> None:
        """Add every leaf's pullback at the kinematics' state into ``f``, ``A`` (the flow's order)."""
        T = kinematics.joint_placements()
        yielded = ()
        for run in self.runs:
            if run[0] == "leaf":
                run[1].pullback(kinematics, Pullback(f, A))
                continue
            start, stop = run[1], run[2]
            while start < stop:
                at = kernel.pullback_program(
                    T, kinematics.Jt, kinematics.dJt, kinematics.q, kinematics.v, kinematics.supports,
                    self.program, start, stop, self.F, self.I, f, A, self.out, self.pairs,
                )  # fmt: skip
                if at < stop:  # a self-collision entry left a pair to coal: the leaf's own path, then on
                    self.fused[at].pullback(kinematics, Pullback(f, A))
                    yielded += (at,)
                start = at + 1
        self._take(kinematics, yielded)

    def _take(self, kinematics, yielded: tuple) -> None:
        """Hand the compiled step's results to the fused maps (not to those of ``yielded`` entries)."""
        for e, o, start, size in self._collisions:
            self.fused[e].map.fused_result(self.out[o : o + 3], self.pairs[start : start + size])
        for e, o in self._self_collisions:
            if e not in yielded:
                self.fused[e].map.fused_result(self.out[o : o + 3], kinematics)
        self.stamp, self.q, self.v = kinematics.stamp, kinematics.q, kinematics.v


def _same(these: list, those: list) -> bool:
    """Whether two lists hold the same objects, in order."""
    return len(these) == len(those) and all(a is b for a, b in zip(these, those, strict=True))


class Rebuild(Exception):
    """A fused leaf can no longer fuse (its obstacles now include a user's own distance field): a new plan."""
