"""The tuning study: Optuna over the search space, stored so that a rerun resumes it.

The study lives in ``storage`` (an Optuna storage URL; SQLite by default) under a name made of the suite,
its size, seed, robot and resolver and a digest of the search space and base configuration, so that a
rerun of the same command finds it. ``trials`` is the number of *completed* trials wanted: a rerun runs only
the missing ones. The first trial is always the base configuration (the defaults, unless ``--config``), so
the best trial is never worse than the defaults on the tuning suite. A trial that a killed run left
``RUNNING`` is marked failed on resume. Trials run one after the other; the runs of each trial run in
parallel on the executor. The sampler is TPE, seeded by the suite seed.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass

from scenarios.tune.score import evaluate
from scenarios.tune.space import config_of, default_values, search_space

#: Numbers stored with each trial (``trial.user_attrs``).
ATTRS = (
    "success_rate",
    "median_time_to_target_s",
    "min_clearance_m",
    "collisions",
    "joint_limit_violations",
    "feasible",
)


class OptunaMissing(RuntimeError):
    """Optuna is not installed; the message says how to install it."""


def optuna_module():
    """Import Optuna or raise :class:`OptunaMissing`."""
    try:
        import optuna
    except ImportError:
        raise OptunaMissing('rmp tune needs Optuna: pip install -e ".[tune]"') from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


@dataclass
class TuneSetup:
    """What a study tunes on: the suite's scenarios, its labels, the base configuration and the space.

    ``robot`` is the robot's label in the study name (a registered name or a URDF path);
    ``robot_source`` the robot as the suite generator takes it (the name, or its ``[robot]`` table).
    """

    suite: str
    n: int
    seed: int
    robot: str
    resolver: str
    scenarios: Sequence
    base: object | None = None
    robot_source: object | None = None

    @property
    def space(self) -> dict[str, tuple[float, float]]:
        """The search space (:func:`scenarios.tune.space.search_space`)."""
        return search_space(self.scenarios)

    @property
    def study_name(self) -> str:
        """Name of the study in its storage (see the module docstring)."""
        base = (
            None
            if self.base is None
            else (self.base.leaves, self.base.resolver, self.base.joint_limit_buffers)
        )
        digest = hashlib.sha256(json.dumps([sorted(self.space.items()), base]).encode()).hexdigest()[:8]
        return f"{self.suite}-n{self.n}-seed{self.seed}-{self.robot}-{self.resolver}-{digest}"


def open_study(setup: TuneSetup, storage: str):
    """Create or load the study of ``setup`` in ``storage``; fail its stale trials; enqueue the base."""
    optuna = optuna_module()
    from optuna.trial import TrialState

    study = optuna.create_study(
        study_name=setup.study_name,
        storage=storage,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=setup.seed),
        load_if_exists=True,
    )
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study._storage.set_trial_state_values(trial._trial_id, state=TrialState.FAIL)
    trials = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.WAITING))
    if not any(t.user_attrs.get("base") or t.system_attrs.get("fixed_params") for t in trials):
        study.enqueue_trial(default_values(setup.space, setup.base), user_attrs={"base": True})
    return study


def completed(study) -> list:
    """The study's completed trials."""
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def optimize(study, setup: TuneSetup, executor, trials: int, *, progress=None) -> int:
    """Run trials until ``trials`` are complete; return how many ran now."""
    space = setup.space
    missing = max(0, trials - len(completed(study)))

    def objective(trial) -> float:
        values = {key: trial.suggest_float(key, low, high, log=True) for key, (low, high) in space.items()}
        numbers = evaluate(config_of(values, setup.base), setup.scenarios, executor)
        for key in ATTRS:
            trial.set_user_attr(key, numbers[key])
        if progress is not None:
            progress(trial.number, numbers)
        return numbers["loss"]

    if missing:
        study.optimize(objective, n_trials=missing, catch=())
    return missing


def best_trial(study):
    """The completed trial of least loss (the earliest among equals)."""
    trials = completed(study)
    return min(trials, key=lambda t: (t.value, t.number)) if trials else None


def base_trial(study):
    """The completed trial of the base configuration (the first enqueued one), or ``None``."""
    for trial in sorted(completed(study), key=lambda t: t.number):
        if trial.user_attrs.get("base"):
            return trial
    return None


def trial_config(trial, setup: TuneSetup, source: str = ""):
    """The full configuration of ``trial`` (base configuration with the trial's values)."""
    return config_of(dict(trial.params), setup.base, source)
