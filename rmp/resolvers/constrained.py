"""Constrained resolver: the least-squares centroid restricted to accelerations that keep the joint limits."""

from __future__ import annotations

import math
from ctypes import c_int

import daqp
import numpy as np
import qpsolvers

from rmp.algebra import regularized_solve
from rmp.errors import InfeasibleError, InvalidGain
from rmp.kernels.jit import njit
from rmp.resolvers.base import Problem
from rmp.resolvers.braking import braking_leaves, braking_rows, violated

#: daqp's infinity (an absent side of a constraint)
_DAQP_INF = 1e30
#: daqp's sense flag of a soft constraint (met as closely as the others allow)
_SOFT = 8


def acceleration_bounds(q, v, q_min, q_max, v_max, a_max, dt):
    r"""Box bounds on ``qdd`` that keep positions, velocities and accelerations within limits.

    The robot integrates by semi-implicit Euler over ``dt`` [s]: ``v' = v + qdd dt``, ``q' = q + v' dt``
    (MuJoCo's Euler). Bounds per joint:

    - acceleration: ``|qdd| <= a_max``;
    - velocity: ``|v'| <= v_max``;
    - position with braking (viability): ``v' dt + v'^2 / (2 a_max) <= q_max - q`` (and its mirror), i.e.
      ``v' <= a_max (sqrt(dt^2 + 2 (q_max - q) / a_max) - dt)``: after the step the joint can still stop
      before its limit at full deceleration, so ``q'`` stays inside ``[q_min, q_max]`` now and at every later
      step (braking with ``-a_max`` always satisfies the next step's bound).

    Returns:
        ``(lb, ub)`` [rad/s^2]. Where a state is not viable (``lb > ub``) the joint gets the braking
        acceleration that comes closest, ``lb = ub``.

    """
    return _bounds(
        np.asarray(q, dtype=float),
        np.asarray(v, dtype=float),
        np.asarray(q_min, dtype=float),
        np.asarray(q_max, dtype=float),
        np.asarray(v_max, dtype=float),
        np.asarray(a_max, dtype=float),
        float(dt),
    )


@njit
def _bounds(q, v, q_min, q_max, v_max, a_max, dt):
    """:func:`acceleration_bounds`, one joint at a time."""
    n = q.shape[0]
    lb, ub = np.empty(n), np.empty(n)
    for j in range(n):
        a = a_max[j]
        v_up = a * (math.sqrt(dt * dt + 2.0 * max(q_max[j] - q[j], 0.0) / a) - dt)
        v_down = a * (math.sqrt(dt * dt + 2.0 * max(q[j] - q_min[j], 0.0) / a) - dt)
        hi = min(a, (v_max[j] - v[j]) / dt, (v_up - v[j]) / dt)
        lo = max(-a, (-v_max[j] - v[j]) / dt, (-v_down - v[j]) / dt)
        if lo > hi:
            lo = hi = min(max(-v[j] / dt, -a), a)
        lb[j], ub[j] = lo, hi
    return lb, ub


class Constrained:
    r"""The deterministic centroid within limits.

    ``qdd = argmin_{lb <= qdd <= ub, G qdd >= b} 1/2 qdd^T A qdd - f^T qdd``.

    The bounds come from :func:`acceleration_bounds` over the control period ``dt`` [s]; the QP is solved with
    ``qpsolvers`` (``daqp`` by default, called directly). The metric is scaled and ridged as in
    :class:`~rmp.Deterministic`. With ``brake_mps2`` set, the rows ``G qdd >= b`` keep every approaching
    obstacle clearance of the flow's clearance leaves (``braking = True``, such as
    :class:`~rmp.leaves.CollisionAvoidance`) able to stop before contact at that deceleration
    (:mod:`rmp.resolvers.braking`): the box alone can clip the repulsion of an arm that comes in fast.

    Args:
        dt: control period the bounds look ahead [s].
        solver: a qpsolvers solver name (see ``qpsolvers.available_solvers``).
        ridge: Tikhonov term added to the scaled metric.
        metric_scale: metric magnitude above which ``(f, A)`` is scaled down.
        margin: the bounds keep the joints this far inside their position limits [rad] (``0``: the limits
            themselves); room for an error of the state the flow is given, such as sensor noise.
        brake_mps2: deceleration budget of the braking rows [m/s^2] (``None``: no rows, the box only).
        velocity_margin: the bounds keep the joint speeds this far below their limits [rad/s]; room for the
            noise of measured velocities.

    """

    name = "constrained"

    def __init__(
        self,
        dt: float = 0.001,
        solver: str = "daqp",
        ridge: float = 1e-6,
        metric_scale: float = 1e5,
        margin: float = 0.0,
        brake_mps2: float | None = None,
        velocity_margin: float = 0.0,
    ):
        if not np.isfinite(dt) or dt <= 0:
            raise InvalidGain(f"Constrained.dt must be a positive period [s], got {dt}")
        if solver not in qpsolvers.available_solvers:
            raise InvalidGain(
                f"unknown QP solver {solver!r}; available: {', '.join(qpsolvers.available_solvers)}"
            )
        self.dt, self.solver, self.ridge, self.metric_scale = (
            float(dt),
            solver,
            float(ridge),
            float(metric_scale),
        )
        if not np.isfinite(margin) or margin < 0:
            raise InvalidGain(f"Constrained.margin must be a non-negative angle [rad], got {margin}")
        self.margin = float(margin)
        if not np.isfinite(velocity_margin) or velocity_margin < 0:
            raise InvalidGain(
                f"Constrained.velocity_margin must be a non-negative speed [rad/s], got {velocity_margin}"
            )
        self.velocity_margin = float(velocity_margin)
        if brake_mps2 is not None and (not np.isfinite(brake_mps2) or brake_mps2 <= 0):
            raise InvalidGain(
                f"Constrained.brake_mps2 must be a positive deceleration [m/s^2] or None, got {brake_mps2}"
            )
        self.brake_mps2 = None if brake_mps2 is None else float(brake_mps2)
        self.limits = None

    def bind(self, robot) -> None:
        """Take position, velocity and acceleration limits from the robot."""
        q_min, q_max = np.asarray(robot.q_min, float), np.asarray(robot.q_max, float)
        if self.margin:  # a joint narrower than twice the margin is held at its middle
            low, high = q_min + self.margin, q_max - self.margin
            crossed = low > high
            low[crossed] = high[crossed] = 0.5 * (q_min + q_max)[crossed]
            q_min, q_max = low, high
        v_max = np.maximum(np.asarray(robot.v_max, float) - self.velocity_margin, 0.0)
        self.limits = (q_min, q_max, v_max, np.asarray(robot.a_max, float))

    def bounds(self, q: np.ndarray, v: np.ndarray):
        """The box ``(lb, ub)`` at state ``(q, v)``."""
        return _bounds(q, v, *self.limits, self.dt)

    def resolve(self, problem: Problem) -> np.ndarray:
        """Solve the QP; the unconstrained answer is used directly when it already meets every constraint."""
        lb, ub = self.bounds(problem.q, problem.v)
        M, f = problem.M, problem.f
        free = regularized_solve(M, f, self.metric_scale, self.ridge)  # raises on non-finite input
        if self.brake_mps2 is None:  # the box only: no rows to build or check
            return free if _inside(free, lb, ub) else self.solve_box(M, f, lb, ub)
        G, b = self.braking_rows(problem.leaves, problem.v)
        if _inside(free, lb, ub) and not violated(G, b, free, 1e-9):
            return free
        qdd = self.solve_box(M, f, lb, ub)
        if not violated(G, b, qdd, 1e-9):
            return qdd
        return self.solve_rows(M, f, lb, ub, G, b)

    def braking_rows(self, leaves, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The braking rows ``(G, b)`` of the clearance leaves at the last step, joint velocities ``v``.

        None without a budget (``brake_mps2``).
        """
        nv = self.limits[3].shape[0]
        if self.brake_mps2 is None:
            return np.zeros((0, nv)), np.zeros(0)
        return braking_rows(braking_leaves(leaves), v, self.limits[3], self.dt, self.brake_mps2)

    def solve_rows(self, M, f, lb, ub, G, b) -> np.ndarray:
        """The QP of the root RMP ``(f, M)`` within ``[lb, ub]`` and the rows ``G qdd >= b``.

        A row that no acceleration of the box can meet is first lowered to the most the box gives it
        (``max_{lb <= qdd <= ub} G_r qdd``: brake as hard as the joints allow). The rows then hold exactly
        when the box allows them all together, and are soft otherwise (met as closely as it allows).

        Raises:
            InfeasibleError: if the solver finds no solution.

        """
        P, c = _scaled_objective(M, f, self.metric_scale, self.ridge)
        R, nv = G.shape
        b = np.minimum(b, _row_reach(G, lb, ub))
        if self.solver == "daqp":
            upper = np.concatenate([ub, np.full(R, _DAQP_INF)])
            lower = np.concatenate([lb, b])
            sense = np.zeros(nv + R, dtype=c_int)
            qdd, _, exitflag, _ = daqp.solve(P, c, np.ascontiguousarray(G), upper, lower, sense)
            if exitflag <= 0:  # the box cannot meet every row: meet them as closely as it can
                sense[nv:] = _SOFT
                qdd, _, exitflag, _ = daqp.solve(P, c, np.ascontiguousarray(G), upper, lower, sense)
            qdd = qdd if exitflag > 0 else None
        else:
            qdd = qpsolvers.solve_qp(P, c, G=-G, h=-b, lb=lb, ub=ub, solver=self.solver)
            if qdd is None:  # the rows are hard here: when they cannot all hold, keep the box
                qdd = qpsolvers.solve_qp(P, c, lb=lb, ub=ub, solver=self.solver)
        if qdd is None or not _clip_finite(qdd, lb, ub):
            raise InfeasibleError(
                f"the braking QP had no solution (solver {self.solver}); bounds lb={lb}, ub={ub}"
            )
        return qdd

    def solve_box(self, M: np.ndarray, f: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """The box QP of the root RMP ``(f, M)`` within ``[lb, ub]`` (:meth:`resolve` without the free try).

        Raises:
            InfeasibleError: if the solver finds no solution.

        """
        P, c = _scaled_objective(M, f, self.metric_scale, self.ridge)
        if self.solver == "daqp":
            no_rows, box = np.zeros((0, len(f))), np.zeros(len(f), dtype=c_int)  # bounds only
            qdd, _, exitflag, _ = daqp.solve(P, c, no_rows, ub, lb, box)
            qdd = qdd if exitflag > 0 else None
        else:
            qdd = qpsolvers.solve_qp(P, c, lb=lb, ub=ub, solver=self.solver)
        if qdd is None or not _clip_finite(qdd, lb, ub):
            raise InfeasibleError(
                f"the box QP had no solution (solver {self.solver}); bounds lb={lb}, ub={ub}"
            )
        return qdd

    def __repr__(self) -> str:
        return f"Constrained(dt={self.dt}, solver={self.solver!r})"


@njit
def _inside(x, lb, ub):
    """Whether ``lb <= x <= ub`` holds for every entry."""
    for j in range(x.shape[0]):
        if not lb[j] <= x[j] <= ub[j]:
            return False
    return True


@njit
def _row_reach(G, lb, ub):
    """``max_{lb <= x <= ub} G_r x`` of each row, less a hair so that the lowered row stays feasible."""
    out = np.empty(G.shape[0])
    for r in range(G.shape[0]):
        s = 0.0
        for j in range(G.shape[1]):
            s += max(G[r, j] * lb[j], G[r, j] * ub[j])
        out[r] = s - 1e-9 * (abs(s) + 1.0)
    return out


@njit
def _scaled_objective(M, f, metric_scale, ridge):
    """``(P, c) = (M / s + ridge I, -f / s)`` with ``s = max(1, max|M| / metric_scale)``."""
    scale = max(1.0, np.abs(M).max() / metric_scale)
    P = M / scale
    for j in range(P.shape[0]):
        P[j, j] += ridge
    return P, -f / scale


@njit
def _clip_finite(x, lb, ub):
    """Clip ``x`` into ``[lb, ub]`` in place; ``False`` if an entry is not finite."""
    for j in range(x.shape[0]):
        if not math.isfinite(x[j]):
            return False
        x[j] = min(max(x[j], lb[j]), ub[j])
    return True
