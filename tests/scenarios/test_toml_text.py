"""A scenario written back as TOML loads back equal: built-ins, generated suites, and every field kind."""

import tomllib
from pathlib import Path

import pytest

from scenarios.catalog import builtin_names
from scenarios.schema import load_scenario, parse_scenario
from scenarios.suite import generate
from scenarios.toml_text import dumps, scenario_toml


def _portable(scenario):
    """``scenario`` as its text describes it: no source folder, obstacle files as absolute paths."""
    folder = Path(scenario.source_dir or ".")
    obstacles = [
        o.model_copy(update={"file": str((folder / o.file).resolve())}) if getattr(o, "file", None) else o
        for o in scenario.obstacles
    ]
    return scenario.model_copy(update={"source_dir": "", "obstacles": obstacles})


def _round_trip(scenario):
    text = scenario_toml(scenario)
    again = parse_scenario(tomllib.loads(text), "again.toml")
    assert again == _portable(scenario)
    assert scenario_toml(again) == text
    return text


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_scenarios_round_trip(name):
    _round_trip(load_scenario(name, check_robot=False))


def test_suite_scenarios_round_trip():
    for scenario in generate("reach-avoid", 3, 1, "panda") + generate("traps", 2, 0):
        _round_trip(scenario)


def test_leaves_buffers_motion_and_odd_strings_round_trip():
    scenario = generate("reach-avoid", 1, 0, "panda")[0]
    obstacle = {
        **scenario.obstacles[0].model_dump(),
        "motion": {"waypoints": [[0.1, 0.2, 0.3]], "speed_mps": 0.5},
    }
    scenario = parse_scenario(
        {
            **scenario.model_dump(mode="json", exclude_none=True),
            "description": 'quotes " and \\ and é and a\nnewline',
            "leaves": {"target_rmp": {"accel_p_gain": 1e-7}, "collision_rmp": {"metric_scalar": 12345.0}},
            "resolver_params": {"max_accel": 50.0},
            "joint_limit_buffers": [0.01] * 7,
            "obstacles": [obstacle],
            "start": [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7],
        },
        "x",
    )
    text = _round_trip(scenario)
    assert "[leaves.target_rmp]" in text and "motion = {" in text


def test_non_finite_numbers_are_refused():
    with pytest.raises(ValueError, match="finite"):
        dumps({"x": float("nan")})
