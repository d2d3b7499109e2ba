"""Built-in scenarios: they exist, validate, and cover the required kinds of task."""

import tomllib

import pytest

from scenarios.catalog import builtin_names, builtin_text, read_source
from scenarios.errors import ScenarioError
from scenarios.schema import load_scenario

NAMES = builtin_names()


def test_at_least_ten_builtins():
    assert len(NAMES) >= 10


@pytest.mark.parametrize("name", NAMES)
def test_builtin_validates(name):
    scenario = load_scenario(name)
    assert scenario.name == name  # file stem and name agree
    assert scenario.description


def test_required_kinds_are_present():
    scenarios = [load_scenario(name, check_robot=False) for name in NAMES]
    robots_used = {s.robot for s in scenarios}
    assert {"panda", "ur5", "xarm7"} <= robots_used
    assert any(s.expect == "stall" and "trap" in s.tags for s in scenarios)
    assert any(o.motion is not None and o.motion.velocity is not None for s in scenarios for o in s.obstacles)
    assert any(
        o.motion is not None and o.motion.waypoints is not None for s in scenarios for o in s.obstacles
    )
    assert any(len(s.targets) >= 3 for s in scenarios)  # a waypoint sequence
    assert any(t.axis == (0.0, 0.0, -1.0) for s in scenarios for t in s.targets)  # tool down
    types = {o.type for s in scenarios for o in s.obstacles}
    assert types == {"sphere", "box", "capsule", "plane", "mesh"}
    assert any(s.cameras for s in scenarios)  # an obstacle seen only through a depth camera
    assert not any(s.obstacles for s in scenarios if s.name == "free_reach")


def test_builtin_files_parse_as_plain_toml():
    for name in NAMES:
        assert tomllib.loads(builtin_text(name))["name"] == name


def test_unknown_builtin_suggests_close_name():
    with pytest.raises(ScenarioError, match="did you mean 'free_reach'"):
        read_source("free_rech")


def test_path_sources_are_read_as_files(tmp_path, base_text):
    path = tmp_path / "mine.toml"
    path.write_text(base_text)
    text, label = read_source(str(path))
    assert text == base_text and label == str(path)
