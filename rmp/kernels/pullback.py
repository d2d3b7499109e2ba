r"""Pullbacks of stacked task RMPs, accumulated into the root RMP.

For ``P`` stacked tasks with Jacobians ``J_p`` (m, nv), curvatures ``c_p = Jdot_p q_dot``, accelerations
``a_p`` and metrics ``M_p``, and a leaf weight ``w``:
``f += w sum_p J_p^T M_p (a_p - c_p)`` and ``A += w sum_p J_p^T M_p J_p``.
"""

from __future__ import annotations

import numpy as np

from rmp.kernels.jit import inline, njit


@njit
def accumulate(J, Jdv, a, M, weight, f, A):
    """Add the pullback of tasks ``(J (P, m, nv), Jdv (P, m), a (P, m), M (P, m, m))`` into ``f``, ``A``."""
    P, m, nv = J.shape
    if m == 1:
        _accumulate_scalar(J, Jdv, a, M, weight, f, A)
        return
    JM = np.empty((nv, m))
    e = np.empty(m)
    for p in range(P):
        for j in range(m):
            e[j] = a[p, j] - Jdv[p, j]
        for i in range(nv):
            for j in range(m):
                s = 0.0
                for k in range(m):
                    s += J[p, k, i] * M[p, k, j]
                JM[i, j] = weight * s
        for i in range(nv):
            s = 0.0
            for j in range(m):
                s += JM[i, j] * e[j]
            f[i] += s
            for c in range(nv):
                s = 0.0
                for j in range(m):
                    s += JM[i, j] * J[p, j, c]
                A[i, c] += s


@inline
def _accumulate_scalar(J, Jdv, a, M, weight, f, A):
    """:func:`accumulate` for 1-D tasks: ``f += w sum_p m_p e_p J_p``, ``A += J^T W``, ``W_p = w m_p J_p``."""
    P, nv = J.shape[0], J.shape[2]
    rows = np.ascontiguousarray(J).reshape(P, nv)
    W = np.empty((P, nv))
    for p in range(P):
        wm = weight * M[p, 0, 0]
        we = wm * (a[p, 0] - Jdv[p, 0])
        for i in range(nv):
            W[p, i] = wm * rows[p, i]
            f[i] += we * rows[p, i]
    A += rows.T @ W


@njit
def accumulate_selected(index, a, M, weight, f, A):
    """Add the pullback of one task ``x = S q`` selecting the coordinates ``index`` (m,) of ``q``.

    ``J = S``, ``Jdot q_dot = 0``: ``f[index] += w M a``, ``A[index, index] += w M`` (``a`` (1, m), ``M``
    (1, m, m)).
    """
    m = index.shape[0]
    for j in range(m):
        s = 0.0
        for k in range(m):
            s += M[0, j, k] * a[0, k]
            A[index[j], index[k]] += weight * M[0, j, k]
        f[index[j]] += weight * s


@njit
def accumulate_limits(index, a, M, weight, f, A):
    """Add the pullback of the ``2 k`` bound distances ``[q - q_min; q_max - q]`` of joints ``index`` (k,).

    ``J = [S; -S]``: ``f_j += w (m_lo a_lo - m_hi a_hi)``, ``A_jj += w (m_lo + m_hi)``.
    """
    k = index.shape[0]
    for j in range(k):
        lo, hi = M[j, 0, 0], M[j + k, 0, 0]
        f[index[j]] += weight * (lo * a[j, 0] - hi * a[j + k, 0])
        A[index[j], index[j]] += weight * (lo + hi)


@njit
def accumulate_spheres(Jc, spheres, normals, Jdv, a, M, weight, f, A):
    r"""Add the pullback of 1-D clearance tasks ``x_p = phi_p(c_s)``, grouped by control sphere ``s``.

    Task ``p`` has Jacobian ``J_p = n_p^T J_{c,s}`` (``n_p`` (3,) its unit normal ``normals[p]``, ``J_{c,s}``
    (3, nv) the centre Jacobian ``Jc[s]`` of its sphere ``spheres[p]``), curvature ``Jdv[p]``, acceleration
    ``a[p]`` and metric ``M[p]`` (1, 1). The tasks of one sphere are consecutive; per sphere, with
    ``m_p = w M_p`` and ``e_p = a_p - Jdv_p``:
    ``g = sum_p m_p e_p n_p``, ``G = sum_p m_p n_p n_p^T`` (3, 3), then ``f += J_c^T g`` and
    ``A += J_c^T G J_c``: :func:`accumulate`'s sums regrouped (equal to round-off), with ``3 nv`` products
    per task instead of ``nv^2``.
    """
    P, nv = a.shape[0], f.shape[0]
    H = np.empty((3, nv))
    p = 0
    while p < P:
        s = spheres[p]
        g0 = g1 = g2 = 0.0
        G00 = G01 = G02 = G11 = G12 = G22 = 0.0
        while p < P and spheres[p] == s:
            wm = weight * M[p, 0, 0]
            we = wm * (a[p, 0] - Jdv[p, 0])
            n0, n1, n2 = normals[p, 0], normals[p, 1], normals[p, 2]
            g0 += we * n0
            g1 += we * n1
            g2 += we * n2
            G00 += wm * n0 * n0
            G01 += wm * n0 * n1
            G02 += wm * n0 * n2
            G11 += wm * n1 * n1
            G12 += wm * n1 * n2
            G22 += wm * n2 * n2
            p += 1
        J = Jc[s]
        for c in range(nv):
            j0, j1, j2 = J[0, c], J[1, c], J[2, c]
            f[c] += j0 * g0 + j1 * g1 + j2 * g2
            H[0, c] = G00 * j0 + G01 * j1 + G02 * j2
            H[1, c] = G01 * j0 + G11 * j1 + G12 * j2
            H[2, c] = G02 * j0 + G12 * j1 + G22 * j2
        for i in range(nv):
            j0, j1, j2 = J[0, i], J[1, i], J[2, i]
            if j0 == 0.0 and j1 == 0.0 and j2 == 0.0:
                continue  # a joint that does not move the sphere
            for c in range(nv):
                A[i, c] += j0 * H[0, c] + j1 * H[1, c] + j2 * H[2, c]
