r"""Forward kinematics of joint placements and the task terms of points rigidly attached to joints.

Joint placements (homogeneous ``T_j``, world from joint ``j``) of a chain of 1-DoF joints: with parent
``p(j)``, constant placement ``L_j`` in the parent and motion ``X(q_j)`` (rotation by ``q_j`` about the unit
axis ``u_j`` for a revolute joint, translation ``q_j u_j`` for a prismatic one),
``T_j = T_{p(j)} L_j X(q_j)``; rotations by Rodrigues' formula ``R = I + sin q [u]_x + (1 - cos q) [u]_x^2``.

Point terms from the WORLD joint Jacobian ``J`` (6, nv; column ``k`` is ``(v_k, w_k)``) and its time
derivative ``dJ`` (see :mod:`rmp.kinematics`), passed transposed (``Jt = J^T``, ``dJt = dJ^T``, (nv, 6):
C-ordered views of Pinocchio's column-major matrices). For a point ``p`` moving with a joint whose supporting
velocity indices have ``mask_k = 1``:

- ``J_p[:, k] = mask_k (v_k + w_k x p)``, ``p_dot = J_p q_dot``;
- ``Jdot_p q_dot = sum_k mask_k q_dot_k (dv_k + dw_k x p) + omega x p_dot``,
  ``omega = sum_k mask_k q_dot_k w_k``.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import inline, njit

REVOLUTE, PRISMATIC = 1, 2


@njit
def joint_placements(q, chain, axes, local, T):
    """Write the world placements ``T`` (njoints, 4, 4) of every joint at ``q`` (the universe: identity).

    Args:
        q: configuration (nq,) [rad or m].
        chain: per joint (njoints, 3): parent joint, :data:`REVOLUTE` or :data:`PRISMATIC`, configuration
            index (row 0, the universe, is ignored).
        axes: unit motion axis of each joint in its own frame (njoints, 3).
        local: constant placements ``L_j`` in the parent joint's frame (njoints, 4, 4).
        T: output (njoints, 4, 4).

    """
    n = chain.shape[0]
    T[0] = np.eye(4)
    X = np.eye(4)
    for j in range(1, n):
        angle = q[chain[j, 2]]
        ux, uy, uz = axes[j, 0], axes[j, 1], axes[j, 2]
        if chain[j, 1] == REVOLUTE:
            s, c1 = math.sin(angle), 1.0 - math.cos(angle)
            X[0, 0] = 1.0 - c1 * (uy * uy + uz * uz)
            X[0, 1] = c1 * ux * uy - s * uz
            X[0, 2] = c1 * ux * uz + s * uy
            X[1, 0] = c1 * ux * uy + s * uz
            X[1, 1] = 1.0 - c1 * (ux * ux + uz * uz)
            X[1, 2] = c1 * uy * uz - s * ux
            X[2, 0] = c1 * ux * uz - s * uy
            X[2, 1] = c1 * uy * uz + s * ux
            X[2, 2] = 1.0 - c1 * (ux * ux + uy * uy)
            X[0, 3] = X[1, 3] = X[2, 3] = 0.0
        else:
            for a in range(3):
                for b in range(3):
                    X[a, b] = 1.0 if a == b else 0.0
            X[0, 3], X[1, 3], X[2, 3] = angle * ux, angle * uy, angle * uz
        _compose(T[chain[j, 0]], local[j], X, T[j])


@njit
def joint_jacobians(T, chain, axes, v, Jt, dJt):
    r"""Write the WORLD joint Jacobian ``Jt`` (nv, 6) and its time derivative ``dJt`` of a 1-DoF chain.

    Column of joint ``j`` (axis ``u = R_j u_j`` in the world, origin ``p_j``): ``S_j = (p_j x u, u)`` for a
    revolute joint, ``(u, 0)`` for a prismatic one; with the body's spatial velocity at the world origin
    ``V_j = V_{p(j)} + S_j q_dot_j = (nu, omega)``, ``dS_j = V_j x S_j = (omega x s_v + nu x s_w,
    omega x s_w)`` (Pinocchio's ``computeJointJacobiansTimeVariation``). ``T`` holds the joint placements
    (:func:`~rmp.kernels.points.joint_placements`); ``chain`` and ``axes`` are its arguments.
    """
    n = chain.shape[0]
    V = np.zeros((n, 6))
    for j in range(1, n):
        k = chain[j, 2]
        Tj = T[j]
        a0, a1, a2 = axes[j, 0], axes[j, 1], axes[j, 2]
        u0 = Tj[0, 0] * a0 + Tj[0, 1] * a1 + Tj[0, 2] * a2
        u1 = Tj[1, 0] * a0 + Tj[1, 1] * a1 + Tj[1, 2] * a2
        u2 = Tj[2, 0] * a0 + Tj[2, 1] * a1 + Tj[2, 2] * a2
        if chain[j, 1] == PRISMATIC:
            s0, s1, s2, s3, s4, s5 = u0, u1, u2, 0.0, 0.0, 0.0
        else:
            p0, p1, p2 = Tj[0, 3], Tj[1, 3], Tj[2, 3]
            s0, s1, s2 = p1 * u2 - p2 * u1, p2 * u0 - p0 * u2, p0 * u1 - p1 * u0
            s3, s4, s5 = u0, u1, u2
        parent = chain[j, 0]
        vk = v[k]
        V[j, 0] = V[parent, 0] + s0 * vk
        V[j, 1] = V[parent, 1] + s1 * vk
        V[j, 2] = V[parent, 2] + s2 * vk
        V[j, 3] = V[parent, 3] + s3 * vk
        V[j, 4] = V[parent, 4] + s4 * vk
        V[j, 5] = V[parent, 5] + s5 * vk
        n0, n1, n2, w0, w1, w2 = V[j, 0], V[j, 1], V[j, 2], V[j, 3], V[j, 4], V[j, 5]
        Jt[k, 0], Jt[k, 1], Jt[k, 2], Jt[k, 3], Jt[k, 4], Jt[k, 5] = s0, s1, s2, s3, s4, s5
        dJt[k, 0] = w1 * s2 - w2 * s1 + n1 * s5 - n2 * s4
        dJt[k, 1] = w2 * s0 - w0 * s2 + n2 * s3 - n0 * s5
        dJt[k, 2] = w0 * s1 - w1 * s0 + n0 * s4 - n1 * s3
        dJt[k, 3] = w1 * s5 - w2 * s4
        dJt[k, 4] = w2 * s3 - w0 * s5
        dJt[k, 5] = w0 * s4 - w1 * s3


@njit
def chain_kinematics(q, v, chain, axes, local, T, Jt, dJt):
    """:func:`joint_placements` into ``T``, then :func:`joint_jacobians` into ``Jt``, ``dJt`` (nv, 6)."""
    joint_placements(q, chain, axes, local, T)
    joint_jacobians(T, chain, axes, v, Jt, dJt)


@inline
def _compose(A, B, C, out):
    """``out = A B C`` for homogeneous transforms (4, 4) (the last rows are ``0 0 0 1``)."""
    for r in range(3):
        b0 = A[r, 0] * B[0, 0] + A[r, 1] * B[1, 0] + A[r, 2] * B[2, 0]
        b1 = A[r, 0] * B[0, 1] + A[r, 1] * B[1, 1] + A[r, 2] * B[2, 1]
        b2 = A[r, 0] * B[0, 2] + A[r, 1] * B[1, 2] + A[r, 2] * B[2, 2]
        b3 = A[r, 0] * B[0, 3] + A[r, 1] * B[1, 3] + A[r, 2] * B[2, 3] + A[r, 3]
        for c in range(4):
            out[r, c] = b0 * C[0, c] + b1 * C[1, c] + b2 * C[2, c]
        out[r, 3] += b3
    out[3, 0] = out[3, 1] = out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit
def attached_positions(T, joints, offsets):
    """World positions ``(P, 3)`` of points at ``offsets`` (P, 3) in the frames of ``joints`` (P,)."""
    out = np.empty((joints.shape[0], 3))
    _positions_into(T, joints, offsets, out)
    return out


@inline
def _positions_into(T, joints, offsets, out):
    """Write ``out[i] = T[joints[i]] (offsets[i], 1)`` for every point ``i``."""
    for i in range(joints.shape[0]):
        attached_point(T, joints[i], offsets[i], out[i])


@inline
def attached_point(T, joint, offset, out):
    """Write ``out = T[joint] (offset, 1)`` (3,): the world position of a point fixed in a joint's frame."""
    Tj = T[joint]
    for a in range(3):
        out[a] = Tj[a, 0] * offset[0] + Tj[a, 1] * offset[1] + Tj[a, 2] * offset[2] + Tj[a, 3]


@inline
def point_terms_into(Jt, dJt, v, mask, p, Jp, p_dot, jdv):
    """Write one point's Jacobian ``Jp`` (3, nv), velocity ``p_dot`` (3,) and curvature ``jdv`` (3,).

    ``mask`` (nv,) flags the velocity indices that move the point, ``p`` (3,) is its world position.
    """
    nv = Jt.shape[0]
    px, py, pz = p[0], p[1], p[2]
    w0 = w1 = w2 = 0.0  # omega
    a0 = a1 = a2 = 0.0  # sum mask v (dv + dw x p)
    d0 = d1 = d2 = 0.0  # p_dot
    for k in range(nv):
        if mask[k] == 0.0:
            Jp[0, k] = Jp[1, k] = Jp[2, k] = 0.0
            continue
        wx, wy, wz = Jt[k, 3], Jt[k, 4], Jt[k, 5]
        c0 = Jt[k, 0] + wy * pz - wz * py
        c1 = Jt[k, 1] + wz * px - wx * pz
        c2 = Jt[k, 2] + wx * py - wy * px
        Jp[0, k], Jp[1, k], Jp[2, k] = c0, c1, c2
        vk = v[k]
        d0 += c0 * vk
        d1 += c1 * vk
        d2 += c2 * vk
        w0 += wx * vk
        w1 += wy * vk
        w2 += wz * vk
        ax, ay, az = dJt[k, 3], dJt[k, 4], dJt[k, 5]
        a0 += vk * (dJt[k, 0] + ay * pz - az * py)
        a1 += vk * (dJt[k, 1] + az * px - ax * pz)
        a2 += vk * (dJt[k, 2] + ax * py - ay * px)
    p_dot[0], p_dot[1], p_dot[2] = d0, d1, d2
    jdv[0] = a0 + w1 * d2 - w2 * d1
    jdv[1] = a1 + w2 * d0 - w0 * d2
    jdv[2] = a2 + w0 * d1 - w1 * d0


@njit
def point_terms(Jt, dJt, v, supports, joints, p):
    """Velocities (P, 3), Jacobians (P, 3, nv) and curvatures (P, 3) of world points ``p`` on ``joints``.

    ``supports[j, k] = 1`` when velocity index ``k`` moves joint ``j``.
    """
    P, nv = p.shape[0], Jt.shape[0]
    Jp = np.empty((P, 3, nv))
    p_dot = np.empty((P, 3))
    jdv = np.empty((P, 3))
    for i in range(P):
        point_terms_into(Jt, dJt, v, supports[joints[i]], p[i], Jp[i], p_dot[i], jdv[i])
    return p_dot, Jp, jdv


@njit
def attached_points(T, Jt, dJt, v, supports, joints, offsets, p, p_dot, Jp, jdv):
    """Write positions ``p`` (P, 3), velocities ``p_dot``, Jacobians ``Jp`` (P, 3, nv), curvatures ``jdv``.

    The points sit at ``offsets`` (P, 3) in the frames of ``joints`` (P,); ``T`` holds the joint placements.
    """
    _positions_into(T, joints, offsets, p)
    for i in range(joints.shape[0]):
        point_terms_into(Jt, dJt, v, supports[joints[i]], p[i], Jp[i], p_dot[i], jdv[i])
