"""Small multi-objective decision problems, egocentric value iteration, and rollouts of utility centroids.

A tabular MDP has ``S`` states, ``A`` actions, transitions ``P[a, s, s'] = Pr(s' | s, a)``, terminal
(absorbing, zero-value) states, and ``T`` objectives with expected rewards ``R[i, s, a]``. Each objective is
*egocentric*: it evaluates actions as if it alone controlled the agent from the next step on,

    Q_i(s, a) = R_i(s, a) + gamma sum_s' P(s' | s, a) V_i(s'),   V_i(s) = max_a Q_i(s, a),  V_i(terminal) = 0,

computed by value iteration per objective. The composite agent acts with the utility centroid of the
``Q_i(s, .)`` in each state (:func:`rmp.centroids.utility.utility_centroid`); rolling it out decides
whether it reaches a terminal (goal) state or stays stuck.

The problem type is :class:`~rmp.centroids.tabular_mdp.TabularMdp`; the three examples of the
policy-centroid paper (:func:`three_state`, :func:`pacboy`, :func:`tyranny`) are built in
:mod:`rmp.centroids.mdp_examples`. Both are re-exported here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rmp.centroids.mdp_examples import PACBOY_MOVES, pacboy, three_state, tyranny
from rmp.centroids.tabular_mdp import TabularMdp
from rmp.centroids.utility import argmin_first, centroid_keys, check_weights
from rmp.errors import InvalidGain, NonFiniteError, ShapeError


def _check_gamma(gamma) -> float:
    gamma = float(gamma)
    if not 0.0 <= gamma < 1.0:
        raise InvalidGain(f"discount factor gamma must be in [0, 1), got {gamma}")
    return gamma


def _evaluate(mdp: TabularMdp, gamma: float, policy: np.ndarray) -> np.ndarray:
    """Exact ``Q`` of each objective following its own deterministic ``policy[i]`` (shape ``(T, S)``)."""
    S = mdp.n_states
    live = ~mdp.terminal
    Q = np.empty(mdp.R.shape)
    for i in range(mdp.n_objectives):
        P_pi = mdp.P[policy[i], np.arange(S)]  # (S, S): row s is P[pi(s), s]
        r_pi = mdp.R[i, np.arange(S), policy[i]]
        V = np.zeros(S)
        M = np.eye(int(live.sum())) - gamma * P_pi[np.ix_(live, live)]
        V[live] = np.linalg.solve(M, r_pi[live])
        Q[i] = mdp.R[i] + gamma * np.einsum("ast,t->sa", mdp.P, V)
    return Q


def value_iteration(mdp: TabularMdp, gamma: float, tol: float = 1e-10, max_iter: int = 100_000) -> np.ndarray:
    """Egocentric action values ``Q_i(s, a)`` of every objective (see the module docstring).

    Value iteration ``Q <- R + gamma P max_a Q`` (terminal values fixed at 0) runs until the largest change is
    below ``tol``; the greedy policies it yields are then evaluated exactly (one linear solve per objective)
    and improved until stable, so the result is exact to rounding, including near ties.

    Args:
        mdp: The decision problem.
        gamma: Discount factor in ``[0, 1)``.
        tol: Stopping threshold of value iteration, in reward units.
        max_iter: Iteration cap of value iteration.

    Returns:
        ``Q`` of shape ``(T, S, A)``; rows of terminal states hold their immediate rewards only.

    Raises:
        InvalidGain: ``gamma`` is outside ``[0, 1)``.

    """
    gamma = _check_gamma(gamma)
    live = (~mdp.terminal).astype(float)
    V = np.zeros((mdp.n_objectives, mdp.n_states))
    for _ in range(max_iter):
        Q = mdp.R + gamma * np.einsum("ast,it->isa", mdp.P, V)
        V_new = Q.max(axis=2) * live
        done = np.max(np.abs(V_new - V)) < tol
        V = V_new
        if done:
            break
    policy = Q.argmax(axis=2)
    for _ in range(mdp.n_states * mdp.n_actions + 1):  # policy iteration from a near-optimal start
        Q = _evaluate(mdp, gamma, policy)
        best = Q.max(axis=2, keepdims=True)
        keep = np.take_along_axis(Q, policy[..., None], axis=2) >= best - 1e-12 * (1.0 + np.abs(best))
        if np.all(keep):
            break
        policy = np.where(keep[..., 0], policy, Q.argmax(axis=2))
    return Q


def centroid_policy(Q, beta: float = 1.0, weights=None) -> np.ndarray:
    """Deterministic policy of utility centroids: ``pi(s) = utility_centroid(Q[:, s, :], beta, weights)``.

    Args:
        Q: Egocentric action values, shape ``(T, S, A)``.
        beta: Exponent ``>= 0`` of the utility centroid.
        weights: Objective weights, shape ``(T,)``; ``None`` means all ones.

    Returns:
        One action index per state, shape ``(S,)``; near ties go to the lowest action index.

    """
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 3:
        raise ShapeError("Q", "(T, S, A)", Q.shape)
    if not np.all(np.isfinite(Q)):
        raise NonFiniteError("Q contains NaN or infinity")
    beta = float(beta)
    if np.isnan(beta) or beta < 0.0:
        raise InvalidGain(f"beta must be >= 0, got {beta}")
    w = check_weights(weights, Q.shape[0])
    return argmin_first(centroid_keys(np.moveaxis(Q, 1, 0), beta, w))


class Rollout(NamedTuple):
    """A trajectory of a deterministic policy.

    Attributes:
        states: Visited state indices, starting with the initial state.
        actions: The action taken in each visited non-final state.
        reached: Whether the trajectory ended in a terminal state (otherwise it is stuck: it revisited a state
            under a deterministic system, or ran out of horizon).

    """

    states: tuple[int, ...]
    actions: tuple[int, ...]
    reached: bool


def rollout(
    mdp: TabularMdp, policy, start: int | None = None, horizon: int | None = None, rng=None
) -> Rollout:
    """Follow ``policy`` from ``start`` until a terminal state, a repeated state, or ``horizon`` steps.

    With deterministic transitions a repeated state means the agent cycles forever (stuck); with stochastic
    ones next states are sampled with ``rng`` and only the horizon ends a non-terminal run.

    Args:
        mdp: The decision problem.
        policy: One action per state, shape ``(S,)``.
        start: Initial state (default ``mdp.start``).
        horizon: Step cap (default ``4 S``).
        rng: Generator or seed for stochastic transitions (default seed 0).

    Returns:
        The :class:`Rollout`.

    """
    policy = np.asarray(policy)
    if policy.shape != (mdp.n_states,):
        raise ShapeError("policy", (mdp.n_states,), policy.shape)
    s = mdp.start if start is None else int(start)
    horizon = 4 * mdp.n_states if horizon is None else int(horizon)
    deterministic = bool(np.all(np.isclose(mdp.P.max(axis=2), 1.0)))
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(0 if rng is None else rng)
    states, actions, seen = [s], [], {s}
    for _ in range(horizon):
        if mdp.terminal[s]:
            break
        a = int(policy[s])
        p = mdp.P[a, s]
        s = int(np.argmax(p)) if deterministic else int(gen.choice(mdp.n_states, p=p))
        actions.append(a)
        states.append(s)
        if deterministic and s in seen and not mdp.terminal[s]:
            break
        seen.add(s)
    return Rollout(tuple(states), tuple(actions), bool(mdp.terminal[s]))


def reaches_goal(mdp: TabularMdp, gamma: float, beta: float, weights=None) -> bool:
    """Whether the utility-centroid agent (exponent ``beta``, discount ``gamma``) reaches a terminal state."""
    Q = value_iteration(mdp, gamma)
    return rollout(mdp, centroid_policy(Q, beta, weights)).reached


def discount_threshold(
    mdp: TabularMdp, beta: float, weights=None, tol: float = 1e-6, gamma_max: float = 1.0 - 1e-6
) -> float:
    """Largest discount factor for which the centroid agent still reaches a goal, by bisection on ``gamma``.

    Assumes one crossing: reached for ``gamma`` below the threshold and stuck above it (true of the
    attractor examples here). Returns ``0.0`` if stuck already at ``gamma = 0`` and ``gamma_max`` if never
    stuck.

    Args:
        mdp: The decision problem.
        beta: Exponent of the utility centroid.
        weights: Objective weights, shape ``(T,)``; ``None`` means all ones.
        tol: Width of the final bracket.
        gamma_max: Upper end of the search (below 1).

    """
    lo, hi = 0.0, float(gamma_max)
    if not reaches_goal(mdp, lo, beta, weights):
        return 0.0
    if reaches_goal(mdp, hi, beta, weights):
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reaches_goal(mdp, mid, beta, weights) else (lo, mid)
    return 0.5 * (lo + hi)


__all__ = [
    "PACBOY_MOVES",
    "Rollout",
    "TabularMdp",
    "centroid_policy",
    "discount_threshold",
    "pacboy",
    "reaches_goal",
    "rollout",
    "three_state",
    "tyranny",
    "value_iteration",
]
