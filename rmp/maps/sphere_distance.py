"""Clearance of the robot's control spheres to obstacle primitives, for all sphere/obstacle pairs at once."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rmp.geometry.distance import distance_terms, signed_distance
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.geometry.primitives import Primitive
from rmp.kernels.jit import njit
from rmp.kernels.points import attached_positions, point_terms_into
from rmp.kernels.pullback import accumulate, accumulate_spheres
from rmp.kinematics import Kinematics
from rmp.maps.base import TaskState, edited, empty_state
from rmp.maps.field_distance import FieldTerms, field_rows, is_field


class SphereObstacleDistance:
    """Clearances ``x_so = phi_o(c_s) - r_s`` [m] of sphere ``s`` to obstacle ``o``.

    Sphere ``s`` has centre ``c_s`` and radius ``r_s``.

    One 1-D task per pair closer than ``cutoff`` [m]: the distances of all pairs are computed first (cheap),
    and Jacobians only for the pairs within the cutoff. With ``n`` the obstacle's distance gradient and ``H``
    its Hessian at ``c_s`` (:mod:`rmp.geometry.distance`), and ``u_o`` the obstacle velocity:

    - Jacobian ``J = n^T J_c`` (1, nv), ``J_c`` the linear Jacobian of the sphere centre;
    - velocity ``x_dot = n^T (c_dot - u_o)`` (includes the obstacle's own motion);
    - curvature ``Jdot q_dot = n^T Jdot_c q_dot + (c_dot - u_o)^T H (c_dot - u_o)`` (exact for an obstacle at
      constant velocity).

    Both phases and the sphere terms run in one compiled pass (:func:`clearances`). Meshes and point clouds
    (objects with ``field_query``, :mod:`rmp.maps.field_distance`) may be mixed in; their rows follow the
    primitives' rows, and all indices refer to the obstacles in the order given.

    After :meth:`compute`, ``pairs`` (A, 2) holds the ``(sphere, obstacle)`` indices of the tasks, and
    ``min_distance`` / ``min_pair`` the smallest clearance over all pairs (``inf`` / ``None`` without
    obstacles).
    """

    def __init__(self, spheres, obstacles: Sequence[Primitive] = (), cutoff: float = np.inf):
        self.spheres = spheres
        self.cutoff = float(cutoff)
        self.set_obstacles(obstacles)
        self._pair_buffer = np.zeros((0, 2), dtype=np.int64)
        self._count, self._flat = 0, -1
        self.min_distance = np.inf

    def set_obstacles(self, obstacles: Sequence[Primitive]) -> None:
        """Replace the obstacles (called when obstacles move or a new sensor frame arrives)."""
        obstacles = list(obstacles)
        self._edited = edited()
        fields = [i for i, ob in enumerate(obstacles) if is_field(ob)]
        self.all_obstacles = obstacles
        self._fields, self._field_list = None, []  # no field kept alive once gone
        if fields:
            self._primitive_index = np.array([i for i in range(len(obstacles)) if i not in set(fields)])
            self._field_list = [obstacles[i] for i in fields]
            self._field_index = np.array(fields, dtype=np.int64)
            obstacles = [obstacles[i] for i in self._primitive_index]
            if hasattr(self, "_radii"):
                self._fields = FieldTerms(self._field_list, self._field_index, len(self._radii))
        self.obstacles = ObstacleSet(obstacles)
        self._size = len(self.obstacles) * len(getattr(self, "_radii", ()))
        self._has_fields = bool(fields)

    def replace_obstacle(self, index: int, obstacle: Primitive) -> bool:
        """Replace obstacle ``index`` by a primitive of the same kind, in place (e.g. a moved copy).

        The same state as :meth:`set_obstacles` with the list that has ``obstacle`` at ``index``, without
        rebuilding the packed arrays; it does not count as an edit (:data:`rmp.maps.EDITS`), so the caller
        copies the obstacle into a compiled program that holds it (:meth:`rmp.fused.Plan.moved`).

        Returns:
            Whether it was done (``False``, nothing changed: obstacle ``index`` is a mesh or a cloud,
            ``index`` is out of range or the kinds differ).

        """
        row = self.primitive_row(index)
        if row is None or not self.obstacles.replace(row, obstacle):
            return False
        self.all_obstacles[index] = obstacle
        return True

    def primitive_row(self, index: int) -> int | None:
        """The row of obstacle ``index`` among the primitives (``obstacles``); ``None`` for a field."""
        if not self._has_fields:
            return index
        rows = np.flatnonzero(self._primitive_index == index)
        return int(rows[0]) if len(rows) else None

    def bind(self, kinematics: Kinematics) -> None:
        """Attach the sphere centres to their parent joints."""
        self._joints, self._offsets = kinematics.attach(self.spheres.frame_ids, self.spheres.centers)
        self._radii = np.asarray(self.spheres.radii, dtype=float)
        self._size = len(self.obstacles) * len(self._radii)
        self._nv = kinematics.nv
        if self._has_fields:
            self._fields = FieldTerms(self._field_list, self._field_index, len(self._radii))

    def compute(self, kinematics: Kinematics) -> TaskState:
        """Return the ``(A, 1)`` task state of the active pairs."""
        if self._has_fields:
            return self._compute_with_fields(kinematics)
        size = self._size
        if size == 0:
            self._count, self._flat, self.min_distance = 0, -1, np.inf
            return empty_state(1, self._nv)
        if self._pair_buffer.shape[0] < size:
            self._pair_buffer = np.zeros((size, 2), dtype=np.int64)
        x, xd, J, jdv, self.min_distance, self._flat, self._normals, self._centers = clearances(
            kinematics.joint_placements(),
            self._joints,
            self._offsets,
            self._radii,
            kinematics.supports,
            kinematics.Jt,
            kinematics.dJt,
            kinematics.v,
            self.obstacles.kinds,
            self.obstacles.params,
            self.obstacles.velocities,
            self.cutoff,
            self._pair_buffer,
        )
        self._count = x.shape[0]
        return TaskState(x, xd, J, jdv)

    def _compute_with_fields(self, kinematics: Kinematics) -> TaskState:
        """:meth:`compute` with meshes or clouds: the fields' rows, then the primitives' rows if any."""
        terms = self._fields
        T = kinematics.joint_placements()
        centers = attached_positions(T, self._joints, self._offsets)
        terms.query(centers)
        x, xd, J, jdv, best, s, f = field_rows(
            centers,
            self._radii,
            self._joints,
            kinematics.supports,
            kinematics.Jt,
            kinematics.dJt,
            kinematics.v,
            terms.phi,
            terms.n,
            terms.k,
            terms.t,
            self.cutoff,
            terms.pairs,
            terms.index,
        )
        total = len(self.all_obstacles)
        count = x.shape[0]
        flat = -1 if s < 0 else s * total + int(terms.index[f])
        pairs = terms.pairs[:count]
        if self._size:
            self._has_fields = False
            try:
                px, pxd, pJ, pjdv = self.compute(kinematics)
            finally:
                self._has_fields = True
            primitive_pairs = self._pair_buffer[: self._count].copy()
            primitive_pairs[:, 1] = self._primitive_index[primitive_pairs[:, 1]]
            if self.min_distance < best:
                sphere, local = divmod(int(self._flat), len(self.obstacles))
                best, flat = self.min_distance, sphere * total + int(self._primitive_index[local])
            x, xd = np.concatenate((px, x)), np.concatenate((pxd, xd))
            J, jdv = np.concatenate((pJ, J)), np.concatenate((pjdv, jdv))
            pairs = np.concatenate((primitive_pairs, pairs))
        if self._pair_buffer.shape[0] < len(pairs):
            self._pair_buffer = np.zeros((len(pairs), 2), dtype=np.int64)
        self._pair_buffer[: len(pairs)] = pairs
        self._count, self._flat, self.min_distance = len(pairs), flat, best
        return TaskState(x, xd, J, jdv)

    def pullback_into(self, task: TaskState, a, M, weight: float, f: np.ndarray, A: np.ndarray) -> None:
        """Add the pullback of ``task`` (this map's last :meth:`compute`), sphere by sphere.

        :func:`rmp.kernels.pullback.accumulate_spheres` on the tasks' normals and the spheres' centre
        Jacobians (:func:`rmp.kernels.pullback.accumulate` on the rows when meshes or clouds are mixed in).
        """
        if self._has_fields:
            accumulate(task.J, task.Jdv, a, M, weight, f, A)
        else:
            accumulate_spheres(
                self._centers, self._pair_buffer[:, 0], self._normals, task.Jdv, a, M, weight, f, A
            )

    def fused_result(self, out: np.ndarray, pairs: np.ndarray) -> None:
        """Take the result of a compiled flow step (:mod:`rmp.kernels.fused`).

        ``out`` is ``(min clearance, flat index of its pair, task count)``, ``pairs`` the task pairs.
        """
        self.min_distance, self._flat, self._count = float(out[0]), int(out[1]), int(out[2])
        self._pair_buffer = pairs

    @property
    def min_pair(self) -> tuple[int, int] | None:
        """``(sphere, obstacle)`` of the smallest clearance of the last step (``None`` without obstacles)."""
        return None if self._flat < 0 else divmod(int(self._flat), len(self.all_obstacles))

    @property
    def sphere_index(self) -> np.ndarray:
        """Sphere index (A,) of each task of the last step."""
        return self._pair_buffer[: self._count, 0]

    @property
    def obstacle_index(self) -> np.ndarray:
        """Obstacle index (A,) of each task of the last step."""
        return self._pair_buffer[: self._count, 1]

    @property
    def pairs(self) -> np.ndarray:
        """``(sphere, obstacle)`` indices (A, 2) of the tasks of the last step."""
        return self._pair_buffer[: self._count].copy()


@njit
def clearances(
    T, joints, offsets, radii, supports, Jt, dJt, v, kinds, params, velocities, cutoff, pairs, rows=True
):
    """The task state of :class:`SphereObstacleDistance`, all pairs in one pass.

    Returns:
        ``(x, x_dot, J, Jdot_v)`` of the pairs closer than ``cutoff`` (shapes (A, 1), (A, 1), (A, 1, nv),
        (A, 1); ``J`` is (0, 1, nv) unless ``rows``), the smallest clearance over all pairs and its flat index
        ``s O + o``, the unit normals (A, 3) of the tasks and the centre Jacobians (S, 3, nv) of the spheres
        (written for the spheres with tasks): :func:`rmp.kernels.pullback.accumulate_spheres` takes them.
        The sphere and obstacle indices of the pairs go to ``pairs[:A]`` (at least (S O, 2)).

    """
    S, O, nv = joints.shape[0], kinds.shape[0], Jt.shape[0]  # noqa: E741
    c = attached_positions(T, joints, offsets)
    gap = np.empty((S, O))
    count, best, best_flat = 0, np.inf, 0
    for s in range(S):
        for o in range(O):
            g = signed_distance(kinds[o], params[o], c[s, 0], c[s, 1], c[s, 2]) - radii[s]
            gap[s, o] = g
            if g < best:
                best, best_flat = g, s * O + o
            if g < cutoff:
                count += 1
    x, xd, jdv = np.empty((count, 1)), np.empty((count, 1)), np.empty((count, 1))
    Jx = np.empty((count if rows else 0, 1, nv))
    normals, Jcs = np.empty((count, 3)), np.empty((S, 3, nv))
    c_dot, jdv_c = np.empty(3), np.empty(3)
    a = 0
    for s in range(S):
        ready = False
        Jc = Jcs[s]
        for o in range(O):
            if gap[s, o] >= cutoff:
                continue
            if not ready:
                point_terms_into(Jt, dJt, v, supports[joints[s]], c[s], Jc, c_dot, jdv_c)
                ready = True
            r0, r1, r2 = c_dot[0] - velocities[o, 0], c_dot[1] - velocities[o, 1], c_dot[2] - velocities[o, 2]
            quad, phi, n0, n1, n2 = distance_terms(kinds[o], params[o], c[s, 0], c[s, 1], c[s, 2], r0, r1, r2)
            x[a, 0] = phi - radii[s]
            xd[a, 0] = n0 * r0 + n1 * r1 + n2 * r2
            jdv[a, 0] = n0 * jdv_c[0] + n1 * jdv_c[1] + n2 * jdv_c[2] + quad
            normals[a, 0], normals[a, 1], normals[a, 2] = n0, n1, n2
            if rows:
                for k in range(nv):
                    Jx[a, 0, k] = n0 * Jc[0, k] + n1 * Jc[1, k] + n2 * Jc[2, k]
            pairs[a, 0], pairs[a, 1] = s, o
            a += 1
    return x, xd, Jx, jdv, best, best_flat, normals, Jcs
