"""A tabular multi-objective MDP: transitions, one reward function per objective, terminal states.

The problem type of :mod:`rmp.centroids.mdp` (value iteration and rollouts of utility centroids) and of the
paper's examples (:mod:`rmp.centroids.mdp_examples`); validated once on construction, read-only after.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rmp.errors import InvalidGain, NonFiniteError, RmpError, ShapeError


@dataclass(frozen=True)
class TabularMdp:
    """A finite MDP with several reward functions (one per objective).

    Attributes:
        P: Transition probabilities, shape ``(A, S, S)``; ``P[a, s]`` sums to 1.
        R: Expected rewards, shape ``(T, S, A)``: objective ``i`` receives ``R[i, s, a]`` for ``a`` in ``s``.
        terminal: Absorbing states with value 0, shape ``(S,)`` (bool).
        start: Initial state index.
        state_names: One name per state.
        action_names: One name per action.
        objective_names: One name per objective.

    """

    P: np.ndarray
    R: np.ndarray
    terminal: np.ndarray
    start: int
    state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    objective_names: tuple[str, ...]

    def __post_init__(self):
        """Validate shapes and probabilities; store read-only float arrays."""
        P = np.array(self.P, dtype=float)
        R = np.array(self.R, dtype=float)
        terminal = np.array(self.terminal, dtype=bool)
        if P.ndim != 3 or P.shape[1] != P.shape[2]:
            raise ShapeError("P", "(A, S, S)", P.shape)
        A, S, _ = P.shape
        if R.ndim != 3 or R.shape[1:] != (S, A):
            raise ShapeError("R", f"(T, {S}, {A})", R.shape)
        if terminal.shape != (S,):
            raise ShapeError("terminal", (S,), terminal.shape)
        if not (np.all(np.isfinite(P)) and np.all(np.isfinite(R))):
            raise NonFiniteError("P or R contains NaN or infinity")
        if np.any(P < 0.0) or not np.allclose(P.sum(axis=2), 1.0):
            raise InvalidGain("P[a, s] must be a probability distribution over next states")
        if not 0 <= int(self.start) < S:
            raise InvalidGain(f"start must be a state index in [0, {S}), got {self.start}")
        for what, names, n in (
            ("state_names", self.state_names, S),
            ("action_names", self.action_names, A),
            ("objective_names", self.objective_names, R.shape[0]),
        ):
            if len(names) != n:
                raise ShapeError(what, (n,), (len(names),))
        for name, value in (("P", P), ("R", R), ("terminal", terminal)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "start", int(self.start))
        for name in ("state_names", "action_names", "objective_names"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    @property
    def n_states(self) -> int:
        """Number of states ``S``."""
        return self.P.shape[1]

    @property
    def n_actions(self) -> int:
        """Number of actions ``A``."""
        return self.P.shape[0]

    @property
    def n_objectives(self) -> int:
        """Number of objectives ``T``."""
        return self.R.shape[0]

    def state(self, name: str) -> int:
        """Index of the state called ``name``; the error lists the valid names."""
        if name not in self.state_names:
            raise RmpError(f"unknown state {name!r}; valid states: {', '.join(self.state_names)}")
        return self.state_names.index(name)
