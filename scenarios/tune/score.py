r"""Scoring a configuration on a suite: the numbers of its runs and a lexicographic loss to minimise.

A configuration is *infeasible* if any run has a collision or a joint-limit violation (or a controller
error). Among feasible ones the order is: success rate first, then the median time to target, then the
minimum clearance. With ``n`` runs of duration ``T`` [s], the loss is

.. math::

    L = f + \frac{t_\text{ms} + 1 - (1 - 10^{-9})\, c}{T_\text{ms} + 2}, \qquad
    c = \frac{\min(\max(d, 0), d_\text{cap})}{d_\text{cap}},

where ``f`` is the number of failed runs (an integer), ``t_ms`` the median time to target of the successful
runs rounded to whole milliseconds (``T_ms`` when none succeeded), ``d`` the smallest clearance of any run
[m] and ``d_cap = 0.1`` m. The fraction lies in ``(0, 1)``, so one more success always beats any time, and
1 ms faster always beats any clearance: the order is exactly lexicographic. An infeasible configuration
scores ``L = n + 1 + v / n``, ``v`` the number of violating runs: worse than every feasible one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

#: Clearance [m] beyond which more clearance does not improve the score.
CLEARANCE_CAP_M = 0.1


def loss(numbers: dict, n: int, duration_s: float) -> float:
    """The loss of the module docstring from :func:`evaluate`'s ``numbers``."""
    if not numbers["feasible"]:
        return n + 1.0 + numbers["violating_runs"] / n
    failures = n - round(numbers["success_rate"] * n)
    total_ms = round(duration_s * 1000)
    median = numbers["median_time_to_target_s"]
    t_ms = total_ms if median is None else min(round(median * 1000), total_ms)
    clearance = numbers["min_clearance_m"]
    c = 0.0 if clearance is None else min(max(clearance, 0.0), CLEARANCE_CAP_M) / CLEARANCE_CAP_M
    return failures + (t_ms + 1.0 - c * (1 - 1e-9)) / (total_ms + 2.0)


def numbers_of(rows: Sequence[dict]) -> dict:
    """Suite numbers (:func:`scenarios.suite.aggregate`) plus feasibility: collisions, limit violations."""
    from scenarios.suite import aggregate

    violating = [r for r in rows if r["collisions"] > 0 or r["joint_limit_violations"] > 0 or r["error"]]
    return {
        **aggregate(rows),
        "collisions": int(sum(r["collisions"] for r in rows)),
        "joint_limit_violations": int(sum(r["joint_limit_violations"] for r in rows)),
        "violating_runs": len(violating),
        "feasible": not violating,
    }


def evaluate(config, scenarios: Sequence, executor, method: str | None = None) -> dict:
    """Run ``scenarios`` with ``config`` on ``executor``; return :func:`numbers_of` with ``loss``."""
    from scenarios.jobs import make_jobs
    from scenarios.rmpflow_config import with_config
    from scenarios.sweep import sweep

    jobs = make_jobs([with_config(s, config) for s in scenarios], "", 0, method)
    rows, _ = sweep(jobs, executor, None, progress=False)
    numbers = numbers_of(rows)
    duration = max(s.duration_s for s in scenarios)
    numbers["loss"] = loss(numbers, len(rows), duration)
    return numbers


def describe(numbers: dict) -> str:
    """One line of numbers: success, median time, clearance, violations, loss."""

    def fmt(value, scale=1.0, digits=3, unit=""):
        return "n/a" if value is None or not math.isfinite(value) else f"{value * scale:.{digits}f}{unit}"

    feasible = "" if numbers["feasible"] else ", INFEASIBLE"
    return (
        f"success {fmt(numbers['success_rate'], 100, 1, ' %')}, "
        f"median time {fmt(numbers['median_time_to_target_s'], 1, 3, ' s')}, "
        f"min clearance {fmt(numbers['min_clearance_m'], 1000, 1, ' mm')}, "
        f"{numbers['collisions']} collision(s), {numbers['joint_limit_violations']} limit violation(s), "
        f"loss {numbers['loss']:.4f}{feasible}"
    )
