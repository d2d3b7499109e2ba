r"""Braking rows: keep every obstacle clearance able to stop before contact, within a deceleration budget.

The box of :func:`rmp.resolvers.constrained.acceleration_bounds` keeps the joints viable; it says nothing of
obstacles. A leaf that repels the arm from an obstacle asks for a deceleration, but if the arm comes in fast
the box can clip that deceleration (every joint at its acceleration limit) and the arm reaches the obstacle.
These rows ask the same viability of each approaching clearance: after the step the clearance can still stop
before ``0`` at a deceleration it can afford.

For a clearance task with value ``x`` [m], velocity ``x_dot`` [m/s], Jacobian ``J`` (1, nv) and curvature
``c = Jdot q_dot``, over the look-ahead ``dt`` [s] (semi-implicit Euler, as the joint bounds):

- next velocity ``x_dot' = x_dot + (J qdd + c) dt``, next clearance ``x' = x + x_dot' dt``;
- viability: ``x_dot'^2 / (2 alpha) <= x'`` when approaching, i.e.
  ``x_dot' >= -v_safe = -alpha (sqrt(dt^2 + 2 x_+ / alpha) - dt)``;
- the row ``J qdd >= b = (-v_safe - x_dot) / dt - c``.

The deceleration ``alpha`` [m/s^2] is the budget ``brake_mps2``, capped at half of what the joints could give
the clearance, ``alpha <= 1/2 sum_j |J_j| a_max_j``, so the braking it plans is one the box can carry out.
Only approaching pairs (``x_dot < 0``) give rows. A row the box cannot meet asks for the most the box gives
it; the rows are hard in the QP when the box allows them all together, and soft otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from rmp.kernels.jit import njit


def braking_leaves(leaves) -> list:
    """The leaves whose task values are clearances to obstacles (they set ``braking = True``)."""
    return [leaf for leaf in leaves if getattr(leaf, "braking", False)]


def braking_rows(leaves, v: np.ndarray, a_max: np.ndarray, dt: float, brake_mps2: float):
    """Stack the braking rows of ``leaves`` at the flow's last step.

    The approach speed is the arm's own, ``J q_dot``: an obstacle that moves toward the arm faster than it
    can get away is the collision leaf's to answer; the rows only keep the arm from driving into it. For
    static obstacles it is the clearance's velocity ``x_dot`` itself.

    Args:
        leaves: the clearance leaves (:func:`braking_leaves`); their ``last`` terms must be of this step.
        v: joint velocities [rad/s] (nv,).
        a_max: joint acceleration limits [rad/s^2] (nv,).
        dt: look-ahead [s].
        brake_mps2: deceleration budget ``alpha`` [m/s^2].

    Returns:
        ``(G, b)``, rows ``G qdd >= b`` (R, nv) and (R,), ``R = 0`` when no pair approaches.

    """
    blocks = []
    for leaf in leaves:
        terms = leaf.last
        if terms is None or terms.task.x.shape[0] == 0:
            continue
        task = terms.task
        J = task.J[:, 0, :]
        obstacles = getattr(leaf.map, "obstacles", None)
        xd = J @ v if getattr(obstacles, "moving", False) else task.xd[:, 0]
        rows = _rows(task.x[:, 0], xd, J, task.Jdv[:, 0], a_max, dt, brake_mps2)
        blocks.append(rows)
    if not blocks:
        return np.zeros((0, a_max.shape[0])), np.zeros(0)
    if len(blocks) == 1:
        return blocks[0]
    return np.concatenate([g for g, _ in blocks]), np.concatenate([b for _, b in blocks])


@njit
def _rows(x, xd, J, jdv, a_max, dt, brake):
    """The rows of the approaching pairs of one clearance task (see the module docstring)."""
    keep = np.flatnonzero(xd < 0.0)
    R, nv = keep.shape[0], J.shape[1]
    G, b = np.empty((R, nv)), np.empty(R)
    for r in range(R):
        p = keep[r]
        reach = 0.0
        for j in range(nv):
            G[r, j] = J[p, j]
            reach += abs(J[p, j]) * a_max[j]
        alpha = min(brake, 0.5 * reach)
        if alpha <= 0.0:
            b[r] = -np.inf
            continue
        v_safe = alpha * (math.sqrt(dt * dt + 2.0 * max(x[p], 0.0) / alpha) - dt)
        b[r] = (-v_safe - xd[p]) / dt - jdv[p]
    return G, b


@njit
def violated(G, b, qdd, tol):
    """Whether ``G qdd >= b - tol`` fails for any row."""
    for r in range(G.shape[0]):
        s = 0.0
        for j in range(G.shape[1]):
            s += G[r, j] * qdd[j]
        if s < b[r] - tol:
            return True
    return False
