r"""Compiled position IK with a clearance push, and the clearances of configurations, on 1-DoF chains.

The arithmetic of :func:`rmp.leaves.postures.solve_ik` and :func:`rmp.leaves.postures.clearances` (whose
docstrings state the math) for arms whose forward kinematics the compiled chain pass covers
(:func:`rmp.kernels.points.joint_placements`): every start's iterations run in one call, with the tool's
and the control spheres' Jacobians from the WORLD joint Jacobian (``J_p[:, k] = mask_k (v_k + w_k x p)``,
:func:`rmp.kernels.points.point_terms_into`) and the primitives' distances and normals from
:func:`rmp.geometry.distance.signed_distance` and :func:`rmp.geometry.distance.distance_terms`. The
damped ``3 x 3`` systems ``J J^T + lambda^2 I`` are solved by their Cholesky factor.

Arguments shared by the kernels: ``chain, axes, local`` (the chain pass's), ``supports`` (njoints, nv),
the tool as ``tool_joint`` and ``tool_offset`` (3,) in that joint's frame, the control spheres as
``joints`` (S,), ``offsets`` (S, 3) and ``radii`` (S,) [m], the obstacles as packed ``kinds`` (O,) and
``params`` (O, PARAMS) (:func:`rmp.geometry.distance.pack`).
"""

from __future__ import annotations

import math

import numpy as np

from rmp.geometry.distance import distance_terms, signed_distance
from rmp.kernels.jit import inline, njit
from rmp.kernels.points import attached_point, joint_jacobians, joint_placements, point_terms_into

#: largest joint step [rad] of one iteration
STEP_CAP = 0.5


@njit
def solve_positions(
    starts, target, chain, axes, local, supports, tool_joint, tool_offset, joints, offsets, radii, kinds,
    params, low, high, margin, iterations, clear_iterations, clear_gain, damping,
):  # fmt: skip
    """IK from every row of ``starts`` (N, nq): the solutions (N, nq) and their tool errors (N,) [m]."""
    N, nv = starts.shape
    out, errors = starts.copy(), np.empty(N)
    T = np.empty((chain.shape[0], 4, 4))
    Jt, dJt, zero = np.empty((nv, 6)), np.empty((nv, 6)), np.zeros(nv)
    J, Js, scratch, jdv = np.empty((3, nv)), np.empty((3, nv)), np.empty(3), np.empty(3)
    tool, e, y, dq, g = np.empty(3), np.empty(3), np.empty(3), np.empty(nv), np.empty(nv)
    centre, A = np.empty(3), np.empty((3, 3))
    lam2 = damping * damping
    avoid = kinds.shape[0] > 0 and clear_iterations > 0
    for n in range(N):
        q = out[n]
        for _ in range(iterations):
            joint_placements(q, chain, axes, local, T)
            _error(T, tool_joint, tool_offset, target, tool, e)
            if e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < 1e-8:
                break
            joint_jacobians(T, chain, axes, zero, Jt, dJt)
            point_terms_into(Jt, dJt, zero, supports[tool_joint], tool, J, scratch, jdv)
            _damped_gram(J, lam2, A)
            _cholesky_solve(A, e, y)
            for k in range(nv):
                dq[k] = J[0, k] * y[0] + J[1, k] * y[1] + J[2, k] * y[2]
            _step(q, dq, low, high)
        joint_placements(q, chain, axes, local, T)
        _error(T, tool_joint, tool_offset, target, tool, e)
        if avoid and math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) < 0.01:
            for _ in range(clear_iterations):
                joint_placements(q, chain, axes, local, T)
                joint_jacobians(T, chain, axes, zero, Jt, dJt)
                _error(T, tool_joint, tool_offset, target, tool, e)
                point_terms_into(Jt, dJt, zero, supports[tool_joint], tool, J, scratch, jdv)
                g[:] = 0.0
                pushed = False
                for s in range(joints.shape[0]):
                    attached_point(T, joints[s], offsets[s], centre)
                    d, nearest = _nearest(centre, kinds, params)
                    d -= radii[s]
                    if d >= margin:
                        continue
                    pushed = True
                    _, _, n0, n1, n2 = distance_terms(
                        kinds[nearest], params[nearest], centre[0], centre[1], centre[2], 0.0, 0.0, 0.0
                    )
                    point_terms_into(Jt, dJt, zero, supports[joints[s]], centre, Js, scratch, jdv)
                    w = margin - d
                    for k in range(nv):
                        g[k] += w * (n0 * Js[0, k] + n1 * Js[1, k] + n2 * Js[2, k])
                if not pushed:
                    break
                for k in range(nv):
                    g[k] *= clear_gain
                # dq = J^+ e + (I - J^+ J) g,  J^+ = J^T (J J^T + lambda^2 I)^-1
                for a in range(3):
                    s = 0.0
                    for k in range(nv):
                        s += J[a, k] * g[k]
                    scratch[a] = e[a] - s
                _damped_gram(J, lam2, A)
                _cholesky_solve(A, scratch, y)
                for k in range(nv):
                    dq[k] = J[0, k] * y[0] + J[1, k] * y[1] + J[2, k] * y[2] + g[k]
                _step(q, dq, low, high)
            joint_placements(q, chain, axes, local, T)
            _error(T, tool_joint, tool_offset, target, tool, e)
        errors[n] = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    return out, errors


@njit
def configuration_clearances(Q, chain, axes, local, joints, offsets, radii, kinds, params):
    """The smallest clearance ``min_so phi_o(c_s(q)) - r_s`` [m] (N,) of each row of ``Q`` (N, nq)."""
    out = np.empty(Q.shape[0])
    T = np.empty((chain.shape[0], 4, 4))
    centre = np.empty(3)
    for n in range(Q.shape[0]):
        joint_placements(Q[n], chain, axes, local, T)
        best = np.inf
        for s in range(joints.shape[0]):
            attached_point(T, joints[s], offsets[s], centre)
            d = _nearest(centre, kinds, params)[0] - radii[s]
            if d < best:
                best = d
        out[n] = best
    return out


@inline
def _error(T, tool_joint, tool_offset, target, tool, e):
    """The tool position into ``tool`` and ``e = target - tool``."""
    attached_point(T, tool_joint, tool_offset, tool)
    for a in range(3):
        e[a] = target[a] - tool[a]


@inline
def _nearest(p, kinds, params):
    """The smallest signed distance [m] of ``p`` (3,) to the primitives and the first that has it."""
    best, index = np.inf, 0
    for o in range(kinds.shape[0]):
        d = signed_distance(kinds[o], params[o], p[0], p[1], p[2])
        if d < best:
            best, index = d, o
    return best, index


@inline
def _damped_gram(J, lam2, A):
    """``A = J J^T + lam2 I`` (3, 3) for ``J`` (3, nv)."""
    for a in range(3):
        for b in range(a + 1):
            s = 0.0
            for k in range(J.shape[1]):
                s += J[a, k] * J[b, k]
            A[a, b] = A[b, a] = s + (lam2 if a == b else 0.0)


@inline
def _cholesky_solve(A, b, x):
    """``x = A^-1 b`` for a symmetric positive definite ``A`` (3, 3)."""
    l00 = math.sqrt(A[0, 0])
    l10 = A[1, 0] / l00
    l20 = A[2, 0] / l00
    l11 = math.sqrt(A[1, 1] - l10 * l10)
    l21 = (A[2, 1] - l20 * l10) / l11
    l22 = math.sqrt(A[2, 2] - l20 * l20 - l21 * l21)
    z0 = b[0] / l00
    z1 = (b[1] - l10 * z0) / l11
    z2 = (b[2] - l20 * z0 - l21 * z1) / l22
    x[2] = z2 / l22
    x[1] = (z1 - l21 * x[2]) / l11
    x[0] = (z0 - l10 * x[1] - l20 * x[2]) / l00


@inline
def _step(q, dq, low, high):
    """``q = clip(q + dq * min(1, STEP_CAP / |dq|), low, high)``."""
    norm = 0.0
    for k in range(dq.shape[0]):
        norm += dq[k] * dq[k]
    norm = math.sqrt(norm)
    scale = STEP_CAP / norm if norm > STEP_CAP else 1.0
    for k in range(dq.shape[0]):
        q[k] = min(max(q[k] + dq[k] * scale, low[k]), high[k])
