"""One run of a sweep as data: the job that describes it and the row it produces.

A :class:`Job` holds the exact scenario that runs (resolver, leaf parameters and joint-limit buffers already
applied), where it came from (suite, generator seed, index) and the method label it is reported under. Its
``run_id`` is a digest of the scenario's TOML text and the method: the same run gets the same id in every
sweep, on every machine and executor, which is how a results table knows what it already has.

:func:`run_job` runs a job and returns its row: the job's fields, every metric of
:data:`scenarios.metrics.METRIC_KEYS`, the controller error (if any), the wall time of the run [s] and the
scenario's TOML text.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from scenarios.robot_source import label
from scenarios.schema import Scenario
from scenarios.toml_text import scenario_toml

#: Row columns that describe the job (the metrics, ``error``, ``wall_s`` and ``toml`` follow).
JOB_COLUMNS = ("run_id", "scenario", "suite", "seed", "index", "robot", "resolver", "method")


@dataclass(frozen=True)
class Job:
    """One run: the scenario as it runs and its labels.

    Attributes:
        scenario: the scenario, with the resolver and any configuration applied.
        suite: the suite it belongs to (``""`` for a scenario on its own).
        seed: the suite generator's seed.
        index: position of the scenario in the suite.
        method: the label the run is reported under (the resolver's name, or a method of
            :data:`scenarios.traps.METHODS`).
        toml: the scenario's TOML text.
        run_id: digest of ``toml`` and ``method`` (16 hex digits).

    """

    scenario: Scenario
    suite: str
    seed: int
    index: int
    method: str
    toml: str
    run_id: str

    @classmethod
    def of(
        cls, scenario: Scenario, suite: str = "", seed: int = 0, index: int = 0, method: str | None = None
    ):
        """Make the job of ``scenario`` (``method`` defaults to its resolver's name)."""
        method = method or scenario.resolver
        toml = scenario_toml(scenario)
        digest = hashlib.sha256(f"{method}\n{toml}".encode()).hexdigest()[:16]
        return cls(scenario, suite, int(seed), int(index), method, toml, digest)


def make_jobs(scenarios: Iterable[Scenario], suite: str, seed: int, method: str | None = None) -> list[Job]:
    """The jobs of a suite's ``scenarios`` (index = position), all under ``method``."""
    return [Job.of(s, suite, seed, i, method) for i, s in enumerate(scenarios)]


def run_job(job: Job) -> dict:
    """Run ``job`` and return its row (see the module docstring)."""
    from scenarios.runner import run_scenario

    start = time.perf_counter()
    result = run_scenario(job.scenario)
    wall_s = time.perf_counter() - start
    if result.interrupted:  # Ctrl-C stopped it halfway: not a finished run, never a row
        raise KeyboardInterrupt
    return {
        "run_id": job.run_id,
        "scenario": job.scenario.name,
        "suite": job.suite,
        "seed": job.seed,
        "index": job.index,
        "robot": label(job.scenario.robot),
        "resolver": result.resolver,
        "method": job.method,
        **result.metrics,
        "error": result.error,
        "wall_s": wall_s,
        "toml": job.toml,
    }


def unique(jobs: Sequence[Job]) -> list[Job]:
    """``jobs`` without repeats of a ``run_id`` (the first is kept)."""
    seen: set[str] = set()
    out = []
    for job in jobs:
        if job.run_id not in seen:
            seen.add(job.run_id)
            out.append(job)
    return out
