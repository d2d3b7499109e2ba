"""Batched flows: ``B`` states of one flow resolved in one compiled call (:meth:`rmp.Flow.step_batch`).

For dataset generation and learning, a flow is often evaluated at many states that have nothing to do
with each other. :func:`step_batch` runs, for every state ``(Q[b], V[b])``, the joint placements, the WORLD
joint Jacobian and its time derivative (:func:`rmp.kernels.fused.joint_jacobians`, equal to Pinocchio's to
about 1e-15), the flow's compiled program (:mod:`rmp.fused`) and the resolve, inside one call
(:func:`rmp.kernels.fused.batch_step`). Row ``b`` equals ``flow.step(Q[b], V[b])`` to 1e-12 (where coal
measures a link pair, to coal's round-off: its GJK/EPA start from its previous calls).

What batches: every leaf of :data:`rmp.fused_layout.FUSED` (``Target`` on a frame, ``OrientationTarget``,
``JointLimits``, ``Damping``, ``CSpaceTarget``, ``JointVelocityCap``, ``CollisionAvoidance`` on primitives,
meshes and point clouds (not on a user's own distance field), ``SelfCollisionAvoidance`` on its culled
map: a state where two link polytopes touch, or two links of other shapes are near, is stepped on its own,
through coal), the ``Deterministic`` and
``Constrained`` resolvers (the constrained one solves the box QP, state by state, where the free answer
leaves the box), robots whose joints are all 1-DoF revolute or prismatic. Anything else raises
:class:`rmp.errors.BatchError` naming it and listing what batches.
A batch leaves the flow as it was: ``leaf.last``, ``last_min_distance`` and ``flow.last_qdd`` keep the
values of the last :meth:`rmp.Flow.step`.
"""

from __future__ import annotations

import functools
import itertools
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from rmp.algebra import solve_error
from rmp.errors import BatchError, InvalidGain, NonFiniteError, ShapeError
from rmp.fused import fusible_kinds
from rmp.kernels import fused as kernel
from rmp.kernels import solve
from rmp.kernels.checks import finite2
from rmp.resolvers.braking import braking_leaves
from rmp.resolvers.constrained import Constrained, _bounds
from rmp.resolvers.deterministic import Deterministic

#: resolvers whose flows batch
BATCH_RESOLVERS = (Deterministic, Constrained)
#: with ``threads=None``, one thread per this many states at most: waking a second thread costs about
#: 0.1-0.25 ms on a 2-vCPU virtual machine, and below about 500 states each (5 ms at 10 us a state) the
#: split gained nothing there (docs/speed.md)
ROWS_PER_THREAD = 512
#: states per compiled call when several threads share a batch
BLOCK_ROWS = 64


def step_batch(flow, Q, V, threads: int | None = 1) -> np.ndarray:
    """Joint accelerations ``(B, nv)`` [rad/s^2] of ``flow`` at the states ``Q`` (B, nq), ``V`` (B, nv).

    ``threads`` threads take blocks of :data:`BLOCK_ROWS` states in turn (the compiled kernel releases the
    GIL); ``None`` takes one per available core, with at least :data:`ROWS_PER_THREAD` states each. Every
    state's arithmetic is the same whatever the split, so the result is too, bit for bit. One thread is the
    default: processes that already fill the cores (one sweep worker per core) gain nothing from more.

    Raises:
        rmp.errors.ShapeError: if ``Q`` or ``V`` has the wrong shape.
        rmp.errors.NonFiniteError: if a state or a result is not finite (the message gives its row).
        rmp.errors.SingularError: if a state's root metric cannot be inverted.
        rmp.errors.InfeasibleError: if a constrained state's QP has no solution.
        rmp.errors.BatchError: if a leaf, the resolver or the robot cannot batch.
        rmp.errors.InvalidGain: if ``threads`` is not a positive integer or ``None``.

    """
    kinematics = flow.kinematics
    nq, nv = kinematics.model.nq, kinematics.nv
    Q = np.ascontiguousarray(Q, dtype=float)
    V = np.ascontiguousarray(V, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != nq:
        raise ShapeError("Q", f"(B, {nq})", Q.shape)
    if V.shape != (Q.shape[0], nv):
        raise ShapeError("V", (Q.shape[0], nv), V.shape)
    if not finite2(Q, V):
        rows = np.flatnonzero(~(np.isfinite(Q).all(axis=1) & np.isfinite(V).all(axis=1)))
        raise NonFiniteError(f"states must be finite: row(s) {rows.tolist()} hold NaN or infinity")
    resolver = flow.resolver
    if type(resolver) not in BATCH_RESOLVERS:
        names = ", ".join(cls.__name__ for cls in BATCH_RESOLVERS)
        raise BatchError(f"resolver {type(resolver).__name__} cannot batch; resolvers that batch: {names}")
    plan = flow.plan()
    if plan.general:
        names = ", ".join(
            f"{leaf.name!r} ({type(leaf).__name__} on {type(leaf.map).__name__})" for leaf in plan.general
        )
        raise BatchError(f"leaves that cannot batch: {names}; leaves that batch: {fusible_kinds()}")
    chain = kinematics.chain
    if chain is None:
        raise BatchError(
            f"robot {flow.robot.name!r} cannot batch: only chains of 1-DoF revolute or prismatic joints do"
        )
    B = Q.shape[0]
    workers = _threads(threads, B)
    qdd = np.empty((B, nv))
    if B == 0:
        return qdd
    if isinstance(resolver, Constrained) and resolver.brake_mps2 is not None and braking_leaves(flow.leaves):
        for b in range(B):  # the braking rows need each state's clearance terms: one step per state
            qdd[b] = flow.step(Q[b], V[b])
        return qdd
    if isinstance(resolver, Deterministic):
        settings = (resolver.metric_scale, resolver.ridge, resolver.max_accel)
    else:
        settings = (resolver.metric_scale, resolver.ridge, np.inf)

    def rows(lo: int, hi: int):
        return kernel.batch_step(
            Q[lo:hi], V[lo:hi], *chain, kinematics.supports, plan.program, plan.F, plan.I,
            np.zeros_like(plan.out), np.zeros_like(plan.pairs), *settings, qdd[lo:hi],
        )  # fmt: skip

    if workers == 1:
        status, fs, As = rows(0, B)
    else:
        status, fs, As = _in_threads(rows, B, workers)
    alone = np.flatnonzero(status == kernel.YIELDED)
    if alone.size:
        _step_alone(flow, Q, V, alone, qdd, fs, As)
        status[alone] = solve.OK
    bad = np.flatnonzero(status != solve.OK)
    if bad.size:
        _raise(int(status[bad[0]]), int(bad[0]), resolver.ridge)
    if isinstance(resolver, Constrained):
        lb, ub = (
            x.reshape(B, nv) for x in _bounds(Q.reshape(-1), V.reshape(-1), *_tiled(resolver, B), resolver.dt)
        )
        for b in np.flatnonzero(~((lb <= qdd) & (qdd <= ub)).all(axis=1)).tolist():
            qdd[b] = resolver.solve_box(As[b], fs[b], lb[b], ub[b])
    return qdd


def _step_alone(flow, Q, V, rows, qdd, fs, As) -> None:
    """Rows whose self-collision leaf left a pair to coal: one flow step each, then the flow as it was.

    Each row's root RMP goes to ``fs``, ``As`` and its resolve to ``qdd`` (as :meth:`rmp.Flow.step`); the
    flow's per-step state is then recomputed at its last step's state (or cleared if it has not stepped).
    """
    plan, last_qdd = flow.plan(), flow.last_qdd
    q, v = plan.q, plan.v
    for b in rows.tolist():
        problem = flow.pullback(Q[b], V[b])
        fs[b], As[b] = problem.f, problem.M
        qdd[b] = flow.resolver.resolve(problem)
    if q is not None:
        flow.pullback(q, v)
    else:
        plan.stamp, plan.q, plan.v = 0, None, None
        for leaf in flow.leaves:
            leaf._last, leaf._last_stamp = None, 0
    flow.last_qdd = last_qdd


def _threads(threads: int | None, B: int) -> int:
    """The number of threads for ``B`` states: ``threads`` (at most ``B``), or for ``None`` one per core."""
    if threads is None:
        return max(1, min(available_cores(), B // ROWS_PER_THREAD))
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise InvalidGain(f"threads must be a positive integer or None (one per core), got {threads!r}")
    return int(min(threads, max(B, 1)))


def available_cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _in_threads(rows, B: int, workers: int):
    """``rows(lo, hi)`` over blocks of :data:`BLOCK_ROWS` states on ``workers`` threads; outputs in row order.

    The calling thread and ``workers - 1`` pool threads take the blocks in turn (the kernel releases the
    GIL): a thread that starts late takes fewer, so a slow wake-up never holds the call back.
    """
    blocks = [(lo, min(lo + BLOCK_ROWS, B)) for lo in range(0, B, BLOCK_ROWS)]
    done: list = [None] * len(blocks)
    taken = itertools.count()  # next() on a count is atomic under the GIL

    def work() -> None:
        k = next(taken)
        while k < len(blocks):
            done[k] = rows(*blocks[k])
            k = next(taken)

    others = [_pool(workers - 1).submit(work) for _ in range(workers - 1)]
    work()
    for other in others:
        other.result()
    return (np.concatenate(arrays) for arrays in zip(*done, strict=True))


@functools.cache
def _pool(workers: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="rmp-batch")


def _tiled(resolver: Constrained, B: int):
    return tuple(np.tile(limit, B) for limit in resolver.limits)


def _raise(status: int, row: int, ridge: float):
    """The error :func:`rmp.algebra.regularized_solve` raises for ``status``, with the state's row."""
    raise solve_error(status, ridge, f"state {row}: ")
