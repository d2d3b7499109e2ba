"""Gain tuning: the lexicographic loss, a short stored study that resumes, best.yaml and its plot."""

import optuna
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rmp import config
from rmp.leaves import LEAVES
from scenarios.cli import main
from scenarios.executors import LocalExecutor
from scenarios.suite import generate
from scenarios.tune.score import evaluate, loss
from scenarios.tune.space import search_space


def test_every_declared_search_space_holds_its_default():
    declared = {name: cls for name, cls in LEAVES.items() if cls.search_space}
    assert {"target_rmp", "cspace_target_rmp", "collision_rmp", "damping_rmp"} <= set(declared)
    for cls in declared.values():
        for name, (low, high) in cls.search_space.items():
            assert 0 < low < cls.defaults[name] < high, (cls.name, name)


def test_the_search_space_follows_the_suite():
    reach = search_space(generate("reach-avoid", 2, 0, "panda"))
    assert "collision_rmp.repulsion_gain" in reach and "target_rmp.accel_p_gain" in reach
    assert not any(key.startswith("axis_target_rmp.") for key in reach)  # no orientation targets


def _numbers(successes, n, median, clearance, feasible=True, violating=0):
    return {
        "success_rate": successes / n,
        "median_time_to_target_s": median,
        "min_clearance_m": clearance,
        "feasible": feasible,
        "violating_runs": violating,
    }


times = st.one_of(st.none(), st.floats(0.0, 4.0))
clearances = st.one_of(st.none(), st.floats(-0.01, 0.5))


@given(st.integers(1, 20), st.data())
def test_the_loss_is_lexicographic(n, data):
    a, b = data.draw(st.integers(0, n)), data.draw(st.integers(0, n))
    ta, tb = data.draw(times), data.draw(times)
    ca, cb = data.draw(clearances), data.draw(clearances)
    la, lb = loss(_numbers(a, n, ta, ca), n, 4.0), loss(_numbers(b, n, tb, cb), n, 4.0)
    if a != b:  # success rate first
        assert (la < lb) == (a > b)
    ms = [4000 if t is None else round(t * 1000) for t in (ta, tb)]
    if a == b and ms[0] != ms[1]:  # then the median time, by whole milliseconds
        assert (la < lb) == (ms[0] < ms[1])
    infeasible = loss(_numbers(n, n, 0.0, 0.5, feasible=False, violating=1), n, 4.0)
    assert infeasible > max(la, lb)


def test_more_clearance_is_better_at_equal_time():
    near, far = (loss(_numbers(3, 4, 0.5, c), 4, 4.0) for c in (0.01, 0.05))
    assert far < near


@pytest.mark.slow
def test_a_short_study_beats_or_ties_the_defaults_and_resumes(tmp_path, capsys):
    best, plot, storage = tmp_path / "best.yaml", tmp_path / "tune.png", f"sqlite:///{tmp_path / 's.db'}"
    argv = ["tune", "reach-avoid", "--n", "2", "--workers", "2", "--storage", storage, "--out", str(best)]
    assert main([*argv, "--trials", "2", "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "held-out seed 1" in out and "tuning seed 0" in out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (summary,) = optuna.get_all_study_summaries(storage)
    study = optuna.load_study(study_name=summary.study_name, storage=storage)
    first = sorted(study.trials, key=lambda t: t.number)
    assert len(first) == 2 and first[0].user_attrs["base"]  # the defaults are trial 0
    defaults = config.defaults()
    for key, value in first[0].params.items():
        family, name = key.split(".")
        assert value == pytest.approx(defaults.leaves[family][name])
    assert study.best_value <= first[0].value
    tuned = config.load(best)
    assert "rmp tune" in best.read_text().splitlines()[0]
    again = evaluate(tuned, generate("reach-avoid", 2, 0, "panda"), LocalExecutor(2))
    assert again["loss"] == pytest.approx(study.best_value)  # best.yaml is the best trial, re-run
    assert main([*argv, "--trials", "3"]) == 0  # resumes: one more trial, the first two kept
    assert "2 trial(s) done" in capsys.readouterr().out
    resumed = sorted(
        optuna.load_study(study_name=summary.study_name, storage=storage).trials, key=lambda t: t.number
    )
    assert len(resumed) == 3
    assert [(t.params, t.value) for t in resumed[:2]] == [(t.params, t.value) for t in first]


def test_bad_tune_input_exits_2_and_writes_nothing(tmp_path, capsys):
    best = tmp_path / "best.yaml"
    assert main(["tune", "reach-avoid", "--trials", "0", "--out", str(best)]) == 2
    assert main(["tune", "nosuch", "--trials", "1", "--out", str(best)]) == 2
    assert main(["tune", "reach-avoid", "--trials", "1", "--out", str(tmp_path / "best.txt")]) == 2
    err = capsys.readouterr().err
    assert "--trials: must be >= 1" in err and "valid suites" in err and "expected a .yaml" in err
    assert list(tmp_path.iterdir()) == []


def test_a_trial_left_running_by_a_kill_is_failed_and_the_defaults_enqueued_again(tmp_path):
    from optuna.trial import TrialState

    from scenarios.tune.study import TuneSetup, open_study

    setup = TuneSetup("reach-avoid", 1, 0, "panda", "deterministic", generate("reach-avoid", 1, 0, "panda"))
    storage = f"sqlite:///{tmp_path / 's.db'}"
    killed = open_study(setup, storage).ask()  # the enqueued defaults start, and the process dies
    assert killed.user_attrs.get("base")
    study = open_study(setup, storage)
    states = [t.state for t in sorted(study.trials, key=lambda t: t.number)]
    assert states == [TrialState.FAIL, TrialState.WAITING]
    assert study.trials[1].user_attrs.get("base")
    open_study(setup, storage)  # reopening again enqueues nothing more
    assert len(optuna.load_study(study_name=setup.study_name, storage=storage).trials) == 2
