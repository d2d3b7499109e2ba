"""Suites under faults: put faults and an actuation on generated scenarios, and find where a fault breaks.

:func:`sweep_fault` searches the documented levels of one fault (:data:`LEVELS`, mildest first) for the
first one at which the suite *breaks*, by bisection over the list (it assumes that a fault that breaks the
suite at one level also breaks it at every harsher level, so ``ceil(log2(len + 1))`` suite runs suffice,
plus the fault-free baseline). A suite breaks (:func:`breaks`) when

- **safety** breaks: more collisions or joint-limit violations than the fault-free suite (which the soak
  shows to have none), or a joint faster than its limit (``max_velocity_ratio > 1`` by more than
  :data:`VELOCITY_TOLERANCE`, the round-off of a joint held at its cap); or
- **success** breaks: the success rate falls more than :data:`SUCCESS_DROP` below the fault-free one.

The faults are :mod:`scenarios.faults`; ``speed`` is the reach-avoid generator's moving obstacles
(``obstacle_speed_mps``), and ``blind`` the same speeds with ``blind`` obstacles.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from scenarios.faults import Faults
from scenarios.schema import Scenario

#: the levels searched per fault, mildest first: noise [rad and rad/s], latency [ticks], drop [share of
#: ticks], speed and blind [m/s of the moving obstacles]
LEVELS: dict[str, tuple[float, ...]] = {
    "noise": (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5),
    "latency": (1, 2, 5, 10, 20, 50, 100),
    "drop": (0.1, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95),
    "speed": (0.1, 0.25, 0.5, 1.0, 1.5, 2.0),
    "blind": (0.1, 0.25, 0.5, 1.0, 1.5, 2.0),
}
#: velocity ratio above 1 that is round-off, not an excess (a joint at its cap reads 1 + 4e-14)
VELOCITY_TOLERANCE = 1e-9
#: largest tolerated drop of the success rate against the fault-free suite
SUCCESS_DROP = 0.10


class SweepError(ValueError):
    """An unknown fault to sweep; the message lists the valid ones."""


def with_conditions(
    scenarios: Sequence[Scenario], *, faults: Faults | None = None, actuation: str | None = None
) -> list[Scenario]:
    """Copies of ``scenarios`` with ``faults`` and/or ``actuation`` set (``None`` keeps each one's)."""
    update = {}
    if faults is not None:
        update["faults"] = faults
    if actuation is not None:
        update["actuation"] = actuation
    return [s.model_copy(update=update) for s in scenarios] if update else list(scenarios)


def fault_at(name: str, level: float, base: Faults | None = None) -> Faults:
    """``base`` (default: no faults) with fault ``name`` at ``level`` (``speed`` changes no fault).

    Raises:
        SweepError: for a name not in :data:`LEVELS`.

    """
    base = base or Faults()
    if name not in LEVELS:
        raise SweepError(f"unknown fault {name!r} to sweep; valid: {', '.join(LEVELS)}")
    update = {
        "noise": {"noise_rad": level, "noise_radps": level},
        "latency": {"latency_ticks": int(level)},
        "drop": {"drop": level},
        "speed": {},
        "blind": {"blind": True},
    }[name]
    return base.model_copy(update=update)


def breaks(numbers: dict, baseline: dict) -> list[str]:
    """Why suite ``numbers`` (:func:`scenarios.suite.aggregate`) broke against ``baseline``; [] if not."""
    reasons = []
    for key, what in (
        ("collisions", "collisions"),
        ("joint_limit_violations", "joint-limit violation steps"),
    ):
        if (numbers.get(key) or 0) > (baseline.get(key) or 0):
            reasons.append(f"{numbers[key]} {what} (fault-free: {baseline.get(key) or 0})")
    ratio = numbers.get("max_velocity_ratio")
    if ratio is not None and ratio > max(1.0, baseline.get("max_velocity_ratio") or 0.0) + VELOCITY_TOLERANCE:
        reasons.append(f"velocity ratio {ratio:.3f} > 1")
    if (baseline.get("success_rate") or 0.0) - (numbers.get("success_rate") or 0.0) > SUCCESS_DROP + 1e-12:
        reasons.append(
            f"success {numbers['success_rate']:.1%} < fault-free {baseline['success_rate']:.1%} - "
            f"{SUCCESS_DROP:.0%}"
        )
    return reasons


def sweep_fault(name: str, run_level: Callable[[float | None], dict]) -> dict:
    """Bisect the levels of fault ``name`` for the first that breaks the suite (module docstring).

    Args:
        name: a key of :data:`LEVELS`.
        run_level: runs the suite at a level (``None``: fault-free) and returns its aggregate numbers.

    Returns:
        ``{"fault", "baseline", "levels": [{"level", **numbers, "breaks": [...]}, ...] (sorted by level),
        "breaking_level"}``; ``breaking_level`` is ``None`` if no searched level breaks it.

    Raises:
        SweepError: for a name not in :data:`LEVELS`.

    """
    if name not in LEVELS:
        raise SweepError(f"unknown fault {name!r} to sweep; valid: {', '.join(LEVELS)}")
    levels = LEVELS[name]
    baseline = run_level(None)
    tried: dict[int, dict] = {}
    low, high = -1, len(levels)  # levels[low] holds (or the fault-free suite), levels[high] breaks
    while high - low > 1:
        middle = (low + high) // 2
        numbers = run_level(levels[middle])
        reasons = breaks(numbers, baseline)
        tried[middle] = {"level": levels[middle], **numbers, "breaks": reasons}
        if reasons:
            high = middle
        else:
            low = middle
    return {
        "fault": name,
        "baseline": baseline,
        "levels": [tried[i] for i in sorted(tried)],
        "breaking_level": levels[high] if high < len(levels) else None,
    }
