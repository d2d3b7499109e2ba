r"""Task rows of the control spheres against *field* obstacles: meshes and point clouds.

A field obstacle answers, for all sphere centres ``c_s`` at once, its signed distance ``phi`` [m], unit
gradient ``n`` and Hessian ``H = k (I - n n^T - t t^T)`` (a factor ``k`` and a unit or zero direction ``t``)
through ``field_query(centers, phi, n, k, t)``
(:class:`rmp.geometry.Mesh`, :class:`rmp.geometry.PointCloud`). The clearance task of sphere ``s`` is
``x = phi(c_s) - r_s`` with, for a static obstacle,

- Jacobian ``J = n^T J_c``, velocity ``x_dot = n^T c_dot``,
- curvature ``Jdot q_dot = n^T Jdot_c q_dot + k (|c_dot|^2 - (n . c_dot)^2 - (t . c_dot)^2)``.
"""

from __future__ import annotations

import numpy as np

from rmp.kernels.jit import njit
from rmp.kernels.points import point_terms_into


def is_field(obstacle) -> bool:
    """Whether ``obstacle`` is a field obstacle (has ``field_query``) rather than a primitive."""
    return hasattr(obstacle, "field_query")


@njit
def field_rows(c, radii, joints, supports, Jt, dJt, v, phi, n, k, t, cutoff, pairs, obstacle_index):
    """Task rows of the (sphere, field) pairs closer than ``cutoff``.

    ``phi``, ``k`` are (F, S), ``n``, ``t`` (F, S, 3).

    Returns ``(x, x_dot, J, Jdot_v)`` like :func:`rmp.maps.sphere_distance.clearances`, the smallest clearance
    and its ``(sphere, field)`` indices; ``pairs[:A]`` get ``(sphere, obstacle_index[field])``.
    """
    F, S, nv = phi.shape[0], phi.shape[1], Jt.shape[0]  # noqa: E741
    count, best, best_s, best_f = 0, np.inf, -1, -1
    for f in range(F):
        for s in range(S):
            g = phi[f, s] - radii[s]
            if g < best:
                best, best_s, best_f = g, s, f
            if g < cutoff:
                count += 1
    x, xd, jdv = np.empty((count, 1)), np.empty((count, 1)), np.empty((count, 1))
    Jx = np.empty((count, 1, nv))
    Jc, c_dot, jdv_c = np.empty((3, nv)), np.empty(3), np.empty(3)
    a = 0
    for s in range(S):
        ready = False
        for f in range(F):
            if phi[f, s] - radii[s] >= cutoff:
                continue
            if not ready:
                point_terms_into(Jt, dJt, v, supports[joints[s]], c[s], Jc, c_dot, jdv_c)
                ready = True
            n0, n1, n2 = n[f, s, 0], n[f, s, 1], n[f, s, 2]
            nr = n0 * c_dot[0] + n1 * c_dot[1] + n2 * c_dot[2]
            tr = t[f, s, 0] * c_dot[0] + t[f, s, 1] * c_dot[1] + t[f, s, 2] * c_dot[2]
            quad = k[f, s] * (
                c_dot[0] * c_dot[0] + c_dot[1] * c_dot[1] + c_dot[2] * c_dot[2] - nr * nr - tr * tr
            )
            x[a, 0] = phi[f, s] - radii[s]
            xd[a, 0] = nr
            jdv[a, 0] = n0 * jdv_c[0] + n1 * jdv_c[1] + n2 * jdv_c[2] + quad
            for j in range(nv):
                Jx[a, 0, j] = n0 * Jc[0, j] + n1 * Jc[1, j] + n2 * Jc[2, j]
            pairs[a, 0], pairs[a, 1] = s, obstacle_index[f]
            a += 1
    return x, xd, Jx, jdv, best, best_s, best_f


class FieldTerms:
    """Buffers for the field queries of ``F`` fields at ``S`` sphere centres, reused every step."""

    def __init__(self, fields, index: np.ndarray, spheres: int):
        self.fields = list(fields)
        self.index = np.asarray(index, dtype=np.int64)
        F = len(self.fields)
        self.phi, self.n, self.k = np.empty((F, spheres)), np.empty((F, spheres, 3)), np.empty((F, spheres))
        self.t = np.zeros((F, spheres, 3))
        self.pairs = np.zeros((F * spheres, 2), dtype=np.int64)

    def query(self, centers: np.ndarray) -> None:
        """Ask every field for its terms at the centres."""
        for f, field in enumerate(self.fields):
            field.field_query(centers, self.phi[f], self.n[f], self.k[f], self.t[f])
