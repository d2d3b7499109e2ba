"""Injected faults: what a real cell does to the control loop, per scenario (``[faults]``) or per suite.

- ``noise_rad``, ``noise_radps``: joint sensor noise, ``q_m = q + N(0, noise_rad^2)`` [rad] and
  ``v_m = v + N(0, noise_radps^2)`` [rad/s], independent per joint and tick;
- ``latency_ticks``: the controller gets the state of ``k`` control ticks ago (with that state's time stamp);
- ``drop``: share of control ticks that are dropped: the controller is not called and the drive holds the
  last command;
- ``blind``: the collision leaf gets the obstacles' positions only, never their velocities.

The noise and the dropped ticks are drawn from a generator seeded by the scenario's seed, so a faulty run is
reproducible. On the command line (``rmp bench suite ... --faults``) a fault list is
``noise=0.002,latency=2,drop=0.1,blind`` (``noise=s`` sets both noise levels to ``s``; ``default`` is
:data:`DEFAULT_FAULTS`).
"""

from __future__ import annotations

from collections import deque
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

#: the fault names of a ``--faults`` list
FAULT_NAMES = ("noise", "latency", "drop", "blind")
#: the "default fault levels" of ``--faults default`` and the soak
DEFAULT_FAULTS = "noise=0.002,latency=2,drop=0.1,blind"


class FaultError(ValueError):
    """A malformed fault list; the message names the bad item and the valid names."""


class Faults(BaseModel):
    """The ``[faults]`` table of a scenario (every fault off by default; see the module docstring)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    noise_rad: Annotated[float, Field(ge=0, le=1)] = 0.0
    noise_radps: Annotated[float, Field(ge=0, le=10)] = 0.0
    latency_ticks: Annotated[int, Field(ge=0, le=1000)] = 0
    drop: Annotated[float, Field(ge=0, lt=1)] = 0.0
    blind: bool = False

    @property
    def any(self) -> bool:
        """Whether any fault is on."""
        return bool(self.noise_rad or self.noise_radps or self.latency_ticks or self.drop or self.blind)

    def label(self) -> str:
        """The fault list in ``--faults`` form (``none`` when every fault is off)."""
        parts = []
        if self.noise_rad or self.noise_radps:
            same = self.noise_rad == self.noise_radps
            parts.append(f"noise={self.noise_rad:g}" if same else f"noise_rad={self.noise_rad:g}")
            if not same:
                parts.append(f"noise_radps={self.noise_radps:g}")
        if self.latency_ticks:
            parts.append(f"latency={self.latency_ticks}")
        if self.drop:
            parts.append(f"drop={self.drop:g}")
        if self.blind:
            parts.append("blind")
        return ",".join(parts) or "none"


def parse_faults(text: str) -> Faults:
    """Parse a ``--faults`` list such as ``noise=0.002,latency=2,drop=0.1,blind`` (or ``default``, ``none``).

    Raises:
        FaultError: an unknown name, a missing or malformed level, or a level out of range.

    """
    import pydantic

    text = text.strip()
    if text == "default":
        text = DEFAULT_FAULTS
    fields: dict = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        if item == "none":
            continue
        name, _, level = item.partition("=")
        name = name.strip()
        try:
            if name == "blind":
                if level and level.strip().lower() not in ("1", "true", "yes"):
                    raise ValueError
                fields["blind"] = True
            elif name == "noise":
                fields["noise_rad"] = fields["noise_radps"] = float(level)
            elif name in ("noise_rad", "noise_radps", "drop"):
                fields[name] = float(level)
            elif name == "latency":
                fields["latency_ticks"] = int(level)
            else:
                valid = ", ".join((*FAULT_NAMES, "noise_rad", "noise_radps"))
                raise FaultError(f"unknown fault {name!r} in {text!r}; valid: {valid} (or 'default')")
        except ValueError as error:
            if isinstance(error, FaultError):
                raise
            example = "e.g. noise=0.002, latency=2, drop=0.1"
            raise FaultError(f"fault {item!r}: needs a level, {example}") from None
    try:
        return Faults(**fields)
    except pydantic.ValidationError as error:
        first = error.errors()[0]
        raise FaultError(f"fault {first['loc'][0]}: {first['msg']} (got {first.get('input')!r})") from None


class FaultInjector:
    """Applies :class:`Faults` to the measured state of a run, tick by tick.

    Args:
        faults: the faults.
        seed: seed of the noise and of the dropped ticks.

    """

    def __init__(self, faults: Faults, seed: int = 0):
        self.faults = faults
        self._rng = np.random.default_rng([int(seed), 0xFA])
        self._history: deque = deque(maxlen=faults.latency_ticks + 1)
        self.dropped_ticks = 0

    def measure(self, q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The sample the controller gets at ``t`` [s] of the true state ``(q, v)``: delayed, then noisy."""
        faults = self.faults
        self._history.append((q, v, t))
        q, v, t = self._history[0]
        if faults.noise_rad:
            q = q + self._rng.normal(0.0, faults.noise_rad, q.shape)
        if faults.noise_radps:
            v = v + self._rng.normal(0.0, faults.noise_radps, v.shape)
        return q, v, t

    def drop(self) -> bool:
        """Whether this control tick is dropped (the drive holds the last command)."""
        if self.faults.drop and self._rng.uniform() < self.faults.drop:
            self.dropped_ticks += 1
            return True
        return False
