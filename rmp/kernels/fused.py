r"""The pullback of every built-in leaf of a flow in one compiled call, and whole batched steps.

A flow of built-in leaves spends most of a step between its kernels: a Python method call, a policy call
and a pullback call per leaf cost a few microseconds each, more than the arithmetic. :class:`rmp.fused.Plan`
packs the leaves it knows into a *program* and this module runs it. Each entry of the program calls the
same kernels as the leaf's own path, in the flow's order, on the same numbers, so the root RMP ``(f, A)`` is
the same bit for bit:

- ``TARGET`` (:class:`rmp.leaves.Target` on a frame): :func:`~rmp.kernels.points.attached_points`,
  :func:`~rmp.leaves.target.target_policy`, :func:`~rmp.kernels.pullback.accumulate`;
- ``AXES`` (:class:`rmp.leaves.OrientationTarget`): :func:`~rmp.maps.frame_axis.frame_axes`,
  :func:`~rmp.leaves.orientation.axis_policy`, :func:`~rmp.kernels.pullback.accumulate`;
- ``LIMITS`` (:class:`rmp.leaves.JointLimits`): :func:`~rmp.maps.joints.limit_state`,
  :func:`~rmp.leaves.joint_limits.limit_policy`, :func:`~rmp.kernels.pullback.accumulate_limits`;
- ``DAMPING``, ``CSPACE``, ``VELOCITY_CAP`` (:class:`rmp.leaves.Damping`, :class:`~rmp.leaves.CSpaceTarget`,
  :class:`~rmp.leaves.JointVelocityCap`): :func:`~rmp.maps.joints.selected_state`, the leaf's policy,
  :func:`~rmp.kernels.pullback.accumulate_selected`;
- ``COLLISION`` (:class:`rmp.leaves.CollisionAvoidance` on primitives):
  :func:`~rmp.maps.sphere_distance.clearances` (without the task rows),
  :func:`~rmp.leaves.collision.barrier_policy`, :func:`~rmp.kernels.pullback.accumulate_spheres` (the map's
  own ``pullback_into``);
- ``FIELD_COLLISION`` (:class:`rmp.leaves.CollisionAvoidance` with :class:`rmp.geometry.Mesh` or
  :class:`rmp.geometry.PointCloud` obstacles among its primitives): :mod:`rmp.kernels.fields`;
- ``SELF_COLLISION`` (:class:`rmp.leaves.SelfCollisionAvoidance` on :class:`rmp.maps.CulledPairDistance`):
  :func:`~rmp.maps.capsule_bounds.capsule_bounds`, :func:`~rmp.maps.culled_distance.narrow_terms`,
  :func:`~rmp.leaves.collision.barrier_policy`, :func:`~rmp.kernels.pullback.accumulate`. A state where a
  candidate pair is left to coal (touching polytopes, another shape) *yields*: the program
  stops before adding anything of that entry and returns its index, the caller runs the leaf's own pullback
  and resumes the program after it, so the order of the sums stays the flow's.

Layout. ``program[e] = (kind, float offset, int offset, output offset)`` into the flat parameter arrays
``F`` (float64) and ``I`` (int64); each entry's floats start with its weight. The per-kind layouts are
written by :mod:`rmp.fused_layout` (one function per kind) and read by the ``_run_*`` helpers below (and
:func:`rmp.kernels.fields.run`), field by field in the same order. A collision entry, with fields or not,
writes ``(min clearance, its flat pair index, task count)`` to ``out[o:o + 3]`` and its pairs to
``pairs[I[io + 2]:]``; a self-collision entry ``(smallest capsule bound, closest measured distance or nan,
task count)`` to ``out[o:o + 3]``.

Batches (:func:`batch_step`) run, per state, the joint placements, the WORLD joint Jacobian and its time
derivative (:func:`rmp.kernels.points.chain_kinematics`, as in :class:`rmp.Kinematics`), the program and the
regularized Cholesky resolve, all inside one call.
"""

from __future__ import annotations

import numpy as np

from rmp.kernels import fields
from rmp.kernels.jit import inline, njit
from rmp.kernels.points import attached_points, chain_kinematics
from rmp.kernels.pullback import accumulate, accumulate_limits, accumulate_selected, accumulate_spheres
from rmp.kernels.solve import regularized_cholesky_solve
from rmp.kernels.sphere_head import sphere_head
from rmp.leaves.collision import barrier_policy
from rmp.leaves.cspace import posture_policy
from rmp.leaves.damping import damping_policy
from rmp.leaves.joint_limits import limit_policy
from rmp.leaves.orientation import axis_policy
from rmp.leaves.target import target_policy
from rmp.leaves.velocity_cap import cap_policy
from rmp.maps.capsule_bounds import capsule_bounds
from rmp.maps.culled_distance import narrow_terms
from rmp.maps.frame_axis import frame_axes
from rmp.maps.joints import limit_state, selected_state
from rmp.maps.sphere_distance import clearances

TARGET, AXES, LIMITS, DAMPING, CSPACE, VELOCITY_CAP, COLLISION, SELF_COLLISION, FIELD_COLLISION = range(9)
#: :func:`batch_step`'s status of a state whose self-collision entry yields (after :mod:`rmp.kernels.solve`'s)
YIELDED = 4


@njit
def pullback_program(T, Jt, dJt, q, v, supports, program, start, stop, F, I, f, A, out, pairs):  # noqa: E741
    """Add the pullbacks of program entries ``start:stop`` into ``f`` (nv,) and ``A`` (nv, nv).

    Returns ``stop``, or the index of a self-collision entry that yields (module docstring): the entries
    before it are added, nothing of it.
    """
    for e in range(start, stop):
        kind, fo, io, oo = program[e, 0], program[e, 1], program[e, 2], program[e, 3]
        if kind == TARGET:
            _run_target(T, Jt, dJt, v, supports, F, I, fo, io, f, A)
        elif kind == AXES:
            _run_axes(T, Jt, dJt, v, supports, F, I, fo, io, f, A)
        elif kind == LIMITS:
            _run_limits(q, v, F, I, fo, io, f, A)
        elif kind == COLLISION:
            _run_collision(T, Jt, dJt, v, supports, F, I, fo, io, oo, f, A, out, pairs)
        elif kind == FIELD_COLLISION:
            fields.run(T, Jt, dJt, v, supports, F, I, fo, io, oo, f, A, out, pairs)
        elif kind == SELF_COLLISION:
            if not _run_self_collision(T, Jt, dJt, v, supports, F, I, fo, io, oo, f, A, out):
                return e
        else:
            _run_joint_space(kind, q, v, F, I, fo, io, f, A)
    return stop


@inline
def _run_target(T, Jt, dJt, v, supports, F, I, fo, io, f, A):  # noqa: E741
    nv = Jt.shape[0]
    joints = I[io : io + 1]
    offsets = F[fo + 1 : fo + 4].reshape(1, 3)
    x, xd, J, jdv = np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3, nv)), np.empty((1, 3))
    attached_points(T, Jt, dJt, v, supports, joints, offsets, x, xd, J, jdv)
    p = F[fo + 7 : fo + 16]
    a, M = target_policy(F[fo + 4 : fo + 7], x, xd, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8])
    accumulate(J, jdv, a, M, F[fo], f, A)


@inline
def _run_axes(T, Jt, dJt, v, supports, F, I, fo, io, f, A):  # noqa: E741
    nv = Jt.shape[0]
    joint, count = I[io], I[io + 1]
    index = I[io + 2 : io + 2 + count]
    x, xd, J, jdv = np.empty((count, 3)), np.empty((count, 3)), np.empty((count, 3, nv)), np.empty((count, 3))
    frame_axes(T[joint], F[fo + 1 : fo + 10].reshape(3, 3), Jt, dJt, v, supports[joint], index, x, xd, J, jdv)
    g = fo + 10 + 3 * count
    a, M = axis_policy(F[fo + 10 : g].reshape(count, 3), x, xd, F[g], F[g + 1], F[g + 2])
    accumulate(J, jdv, a, M, F[fo], f, A)


@inline
def _run_limits(q, v, F, I, fo, io, f, A):  # noqa: E741
    k = I[io]
    if k == 0:
        return
    index = I[io + 1 : io + 1 + k]
    x, xd = np.empty((2 * k, 1)), np.empty((2 * k, 1))
    limit_state(q, v, index, F[fo + 1 : fo + 1 + k], F[fo + 1 + k : fo + 1 + 2 * k], x, xd)
    p = F[fo + 1 + 2 * k : fo + 9 + 2 * k]
    a, M = limit_policy(x, xd, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7])
    accumulate_limits(index, a, M, F[fo], f, A)


@inline
def _run_joint_space(kind, q, v, F, I, fo, io, f, A):  # noqa: E741
    m = I[io]
    index = I[io + 1 : io + 1 + m]
    x, xd = np.empty((1, m)), np.empty((1, m))
    selected_state(q, v, index, x, xd)
    if kind == DAMPING:
        a, M = damping_policy(xd, F[fo + 1], F[fo + 2])
    elif kind == CSPACE:
        n = I[io + 1 + m]
        p = F[fo + 1 + n : fo + 5 + n]
        a, M = posture_policy(F[fo + 1 : fo + 1 + n], x, xd, p[0], p[1], p[2], p[3])
    else:
        n = I[io + 1 + m]
        p = F[fo + 1 + n : fo + 5 + n]
        a, M = cap_policy(xd, F[fo + 1 : fo + 1 + n], p[0], p[1], p[2], p[3])
    accumulate_selected(index, a, M, F[fo], f, A)


@inline
def _run_collision(T, Jt, dJt, v, supports, F, I, fo, io, oo, f, A, out, pairs):  # noqa: E741
    S, O = I[io], I[io + 1]  # noqa: E741
    if S * O == 0:
        out[oo], out[oo + 1], out[oo + 2] = np.inf, -1.0, 0.0
        return
    joints, kinds = I[io + 3 : io + 3 + S], I[io + 3 + S : io + 3 + S + O]
    cutoff, p, radii, offsets, params, velocities = sphere_head(F, fo, S, O)
    start = I[io + 2]
    mine = pairs[start : start + S * O]
    x, xd, _, jdv, best, flat, normals, centers = clearances(
        T, joints, offsets, radii, supports, Jt, dJt, v, kinds, params, velocities, cutoff, mine, False
    )
    out[oo], out[oo + 1], out[oo + 2] = best, flat, x.shape[0]
    if x.shape[0] == 0:
        return
    a, M = barrier_policy(x, xd, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9])
    accumulate_spheres(centers, mine[:, 0], normals, jdv, a, M, F[fo], f, A)


@inline
def _run_self_collision(T, Jt, dJt, v, supports, F, I, fo, io, oo, f, A, out):  # noqa: E741
    """The self-collision entry; ``False`` when a candidate is left to coal (then nothing is added)."""
    G, P, V, E, C = I[io], I[io + 1], I[io + 2], I[io + 3], I[io + 4]
    i = io + 5
    joints, first, second = I[i : i + G], I[i + G : i + G + P], I[i + G + P : i + G + 2 * P]
    i += G + 2 * P
    joint_a, joint_b = I[i : i + P], I[i + P : i + 2 * P]
    i += 2 * P
    hulls, table = I[i : i + 3 * G].reshape(G, 3), I[i + 3 * G : i + 3 * G + C * G].reshape(G, C)
    i += 3 * G + C * G
    neighbours, offsets = I[i : i + E], I[i + E : i + E + V + 1]
    threshold, cutoff, p = F[fo + 1], F[fo + 2], F[fo + 3 : fo + 13]
    r = fo + 13
    ends, radii = F[r : r + 6 * G].reshape(G, 2, 3), F[r + 6 * G : r + 7 * G]
    r += 7 * G
    centres, vertices = F[r : r + 3 * G].reshape(G, 3), F[r + 3 * G : r + 3 * G + 3 * V].reshape(V, 3)
    world, bounds, index = np.empty((G, 2, 3)), np.empty(P), np.empty((3, P), dtype=np.int64)
    count, smallest = capsule_bounds(
        T, joints, ends, radii, first, second, threshold, world, bounds, index[0]
    )
    out[oo], out[oo + 1], out[oo + 2] = smallest, np.nan, 0.0
    if count == 0:
        return True
    nv = Jt.shape[0]
    # scratch: the kernels write every entry they read (as into the map's own arrays on its path)
    distances, witnesses, terms = np.empty(P), np.empty((2, P, 3, 3)), np.empty((3, P, 1))
    J = np.empty((P, 1, nv))
    missing, tasks, closest = narrow_terms(
        T, Jt, dJt, v, supports, count, joints, first, second, joint_a, joint_b, threshold, cutoff,
        hulls, table, centres, vertices, neighbours, offsets, world, index, distances, witnesses, terms, J,
    )  # fmt: skip
    if missing:
        return False
    out[oo + 1], out[oo + 2] = closest, tasks
    if tasks:
        a, M = barrier_policy(
            terms[0, :tasks], terms[1, :tasks], p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]
        )
        accumulate(J[:tasks], terms[2, :tasks], a, M, F[fo], f, A)
    return True


@njit
def step_state(q, v, chain, axes, local, T, Jt, dJt, supports, program, F, I, f, A, out, pairs, scale, ridge, max_norm):  # noqa: E501, E741  # fmt: skip
    """One state's whole step: ``(qdd (nv,), status)``.

    Its kinematics go into ``T, Jt, dJt``, the program into ``f, A`` (zeroed by the caller), then the
    regularized resolve; the status is :data:`YIELDED` if an entry yields (nothing resolved).
    """
    chain_kinematics(q, v, chain, axes, local, T, Jt, dJt)
    stop = program.shape[0]
    if pullback_program(T, Jt, dJt, q, v, supports, program, 0, stop, F, I, f, A, out, pairs) < stop:
        return np.zeros(f.shape[0]), YIELDED
    return regularized_cholesky_solve(A, f, scale, ridge, max_norm)


@njit
def batch_step(Q, V, chain, axes, local, supports, program, F, I, out, pairs, scale, ridge, max_norm, qdd):  # noqa: E741
    """Resolve the program at every state ``(Q[b], V[b])``: ``qdd[b]`` (B, nv), a status per state (B,).

    The status is :mod:`rmp.kernels.solve`'s, or :data:`YIELDED` where a self-collision entry yields (the
    caller steps that state on its own); ``qdd[b]`` is meaningful only where it is ``OK``. Each state's
    root RMP ``(f, A)`` goes to the returned ``(B, nv)`` and ``(B, nv, nv)`` arrays (the constrained resolver
    solves its QP from them where the free answer leaves the box).
    """
    B, nv = V.shape
    status = np.zeros(B, dtype=np.int64)
    fs, As = np.zeros((B, nv)), np.zeros((B, nv, nv))
    T = np.empty((chain.shape[0], 4, 4))
    Jt, dJt = np.empty((nv, 6)), np.empty((nv, 6))
    for b in range(B):
        qdd[b], status[b] = step_state(
            Q[b], V[b], chain, axes, local, T, Jt, dJt, supports, program, F, I, fs[b], As[b], out, pairs,
            scale, ridge, max_norm,
        )  # fmt: skip
    return status, fs, As
