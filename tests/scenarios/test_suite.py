"""Suite generators: seeded, deterministic, feasible by construction; aggregation; the bench command."""

import json

import numpy as np
import pytest

from scenarios.cli import main
from scenarios.obstacles import build_primitive, point_distance
from scenarios.suite import GENERATORS, UnknownSuiteError, aggregate, generate
from scenarios.validate import problems


def test_registry_has_reach_avoid():
    assert "reach-avoid" in GENERATORS
    with pytest.raises(UnknownSuiteError, match="reach-avoid"):
        generate("nope", 1)


def test_generator_is_deterministic_for_a_seed():
    a = [s.model_dump() for s in generate("reach-avoid", 5, seed=3)]
    b = [s.model_dump() for s in generate("reach-avoid", 5, seed=3)]
    c = [s.model_dump() for s in generate("reach-avoid", 5, seed=4)]
    assert a == b
    assert a != c
    assert a[:3] == [s.model_dump() for s in generate("reach-avoid", 3, seed=3)]  # prefix-stable


def test_generated_scenarios_are_valid_and_clear_of_the_target():
    for scenario in generate("reach-avoid", 8, seed=1):
        assert problems(scenario) == []
        assert 1 <= len(scenario.obstacles) <= 3
        target = np.array(scenario.targets[0].position)
        for spec in scenario.obstacles:
            assert point_distance(build_primitive(spec), target) >= 0.12


def test_aggregate():
    rows = [
        {
            "success": True,
            "time_to_target_s": 1.0,
            "min_clearance_m": 0.02,
            "collisions": 0,
            "control_step_us_median": 100.0,
            "real_time_factor": 20.0,
        },
        {
            "success": False,
            "time_to_target_s": None,
            "min_clearance_m": -0.01,
            "collisions": 2,
            "control_step_us_median": 300.0,
            "real_time_factor": 10.0,
        },
    ]
    numbers = aggregate(rows)
    assert numbers["success_rate"] == 0.5 and numbers["collision_rate"] == 0.5
    assert numbers["median_time_to_target_s"] == 1.0 and numbers["min_clearance_m"] == -0.01
    assert numbers["median_control_step_us"] == 200.0
    assert numbers["median_real_time_factor"] == 15.0 and numbers["min_real_time_factor"] == 10.0
    rows[1]["real_time_factor"] = None  # a run that did not time its loop is left out
    assert aggregate(rows)["min_real_time_factor"] == 20.0
    assert (
        aggregate([{k: v for k, v in rows[1].items() if k != "real_time_factor"}])["min_real_time_factor"]
        is None
    )


def test_bench_suite_bad_input(capsys):
    assert main(["bench", "suite", "nope"]) == 2
    assert "valid suites: clutter, reach-avoid, traps" in capsys.readouterr().err
    assert main(["bench", "suite", "reach-avoid", "--n", "0"]) == 2


@pytest.mark.slow
def test_bench_suite_runs_in_parallel(capsys):
    assert main(["bench", "suite", "reach-avoid", "--n", "2", "--workers", "2", "--json"]) == 0
    numbers = json.loads(capsys.readouterr().out)
    assert numbers["runs"] == 2
    assert 0.0 <= numbers["success_rate"] <= 1.0
    assert 0.0 < numbers["min_real_time_factor"] <= numbers["median_real_time_factor"]


@pytest.mark.slow
def test_bench_suite_table_prints_the_real_time_factor(capsys):
    assert main(["bench", "suite", "reach-avoid", "--n", "1", "--workers", "1"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "real-time factor" in line]
    assert len(lines) == 1 and "x median" in lines[0] and "x slowest run" in lines[0], lines
