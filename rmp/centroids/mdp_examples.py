"""The three decision problems of the policy-centroid paper, as :class:`~rmp.centroids.mdp.TabularMdp`.

- :func:`three_state`: one start state, two goals, one objective per goal (the first attractor diagram);
- :func:`pacboy`: an open grid with three pellets, one objective per pellet (the second attractor diagram);
- :func:`tyranny`: one safety objective against ``n`` goal objectives that each lose a little on the safe
  detour (the tyranny of the majority).

Solve them with :func:`rmp.centroids.mdp.value_iteration` and roll out the centroid policy with
:func:`rmp.centroids.mdp.rollout`.
"""

from __future__ import annotations

import numpy as np

from rmp.centroids.tabular_mdp import TabularMdp
from rmp.errors import InvalidGain


def _deterministic(next_state: np.ndarray, A: int, S: int) -> np.ndarray:
    """Transition tensor ``(A, S, S)`` from a table ``next_state[s, a]``."""
    P = np.zeros((A, S, S))
    s = np.arange(S)
    for a in range(A):
        P[a, s, next_state[:, a]] = 1.0
    return P


def three_state(reward: float = 1.0) -> TabularMdp:
    """Build the three-state example: from ``s0``, ``a0`` stays, ``a1`` / ``a2`` end in goal ``g1`` / ``g2``.

    Objective ``i`` (``i = 1, 2``) receives ``reward`` on the action that enters ``g_i`` and nothing else;
    both goals are terminal. Egocentrically ``Q_i(s0) = (gamma R, R, 0)`` up to the order of the actions, so
    with ``beta = 1`` the centroid stays in ``s0`` (stuck) exactly when ``2 (1 - gamma) < 1``, that is
    ``gamma > 1/2``.

    Args:
        reward: The goal reward ``R > 0``.

    """
    if not reward > 0:
        raise InvalidGain(f"reward must be > 0, got {reward}")
    S, A = 3, 3  # states s0, g1, g2; actions a0 (stay), a1, a2
    next_state = np.array([[0, 1, 2], [1, 1, 1], [2, 2, 2]])
    R = np.zeros((2, S, A))
    R[0, 0, 1] = reward
    R[1, 0, 2] = reward
    return TabularMdp(
        P=_deterministic(next_state, A, S),
        R=R,
        terminal=np.array([False, True, True]),
        start=0,
        state_names=("s0", "g1", "g2"),
        action_names=("a0", "a1", "a2"),
        objective_names=("goal 1", "goal 2"),
    )


#: Actions of :func:`pacboy` and their grid displacements ``(dx, dy)`` (``y`` points up).
PACBOY_MOVES = {"up": (0, 1), "down": (0, -1), "left": (-1, 0), "right": (1, 0)}


def pacboy(distance: int = 3, reward: float = 1.0) -> TabularMdp:
    """Build the PacBoy attractor example: an open grid with a pellet up, left and right of the agent.

    The grid is ``2 k + 1`` cells wide and ``k + 1`` high (``k = distance``); the agent starts at the middle
    of the bottom row, ``(k, 0)``, and the pellets lie at ``(k, k)`` (up), ``(0, 0)`` (left) and ``(2 k, 0)``
    (right), each ``k`` moves away. Actions move one cell; a move off the grid keeps the agent in place, so
    at the start ``down`` stays. Objective ``i`` receives ``reward`` for the move that eats pellet ``i``;
    eating any pellet ends the episode (pellet cells are terminal).

    Args:
        distance: ``k >= 1``, moves from the start to each pellet.
        reward: Pellet reward ``> 0``.

    """
    k = int(distance)
    if k < 1 or k != distance:
        raise InvalidGain(f"distance must be an integer >= 1, got {distance}")
    if not reward > 0:
        raise InvalidGain(f"reward must be > 0, got {reward}")
    W, H = 2 * k + 1, k + 1
    S, A = W * H, len(PACBOY_MOVES)

    def index(x: int, y: int) -> int:
        return y * W + x

    pellets = [index(k, k), index(0, 0), index(2 * k, 0)]
    next_state = np.empty((S, A), dtype=int)
    for y in range(H):
        for x in range(W):
            for a, (dx, dy) in enumerate(PACBOY_MOVES.values()):
                nx, ny = x + dx, y + dy
                next_state[index(x, y), a] = index(nx, ny) if 0 <= nx < W and 0 <= ny < H else index(x, y)
    terminal = np.zeros(S, dtype=bool)
    terminal[pellets] = True
    next_state[terminal] = np.arange(S)[terminal, None]
    R = np.zeros((3, S, A))
    for i, pellet in enumerate(pellets):
        R[i] = np.where((next_state == pellet) & ~terminal[:, None], reward, 0.0)
    return TabularMdp(
        P=_deterministic(next_state, A, S),
        R=R,
        terminal=terminal,
        start=index(k, 0),
        state_names=tuple(f"({x},{y})" for y in range(H) for x in range(W)),
        action_names=tuple(PACBOY_MOVES),
        objective_names=("pellet up", "pellet left", "pellet right"),
    )


def tyranny(n: int, d: float = 1.0, eps_ratio: float = 0.1) -> TabularMdp:
    """Build the tyranny-of-the-majority example: one safety objective against ``n`` goal objectives.

    From ``s0`` the agent takes ``safe`` (to terminal ``safe end``) or ``unsafe`` (to terminal
    ``unsafe end``). The safety objective loses ``d`` on ``unsafe``; each goal objective loses
    ``eps = eps_ratio d`` on ``safe`` (the detour). Egocentrically the safety objective's regret of ``unsafe``
    is ``d`` and each goal objective's regret of ``safe`` is ``eps``, so with ``beta = 1`` the centroid is
    unsafe exactly when ``n eps > d``.

    Args:
        n: Number of goal objectives ``>= 1``.
        d: Safety disadvantage ``> 0`` (reward units).
        eps_ratio: ``eps / d > 0``.

    """
    if int(n) != n or n < 1:
        raise InvalidGain(f"n must be an integer >= 1, got {n}")
    if not (d > 0 and eps_ratio > 0):
        raise InvalidGain(f"d and eps_ratio must be > 0, got {d}, {eps_ratio}")
    n = int(n)
    S, A = 3, 2  # states s0, safe end, unsafe end; actions safe, unsafe
    next_state = np.array([[1, 2], [1, 1], [2, 2]])
    R = np.zeros((1 + n, S, A))
    R[0, 0, 1] = -d
    R[1:, 0, 0] = -eps_ratio * d
    return TabularMdp(
        P=_deterministic(next_state, A, S),
        R=R,
        terminal=np.array([False, True, True]),
        start=0,
        state_names=("s0", "safe end", "unsafe end"),
        action_names=("safe", "unsafe"),
        objective_names=("safety",) + tuple(f"goal {j + 1}" for j in range(n)),
    )
