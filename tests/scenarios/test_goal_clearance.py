"""The goal clearance: the clearest posture found that puts the tool on a scenario's target."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import rmp
from scenarios.goal_clearance import REACH_TOLERANCE_M, goal_clearance, scenario_goal_clearance
from scenarios.schema import load_scenario
from scenarios.suite import generate
from tests.conftest import load_robot
from tests.robots.conftest import ur5_loaded_by_path

TARGET = np.array([0.45, 0.1, 0.35])


def _arm(name: str):
    return load_robot("panda") if name == "panda" else ur5_loaded_by_path()


def _slot(gap_m: float) -> list:
    """Two boards 20 cm deep, one above and one below the target, ``gap_m`` apart; the tool 5 cm in."""
    half = np.array([0.1, 0.12, 0.01])
    return [rmp.Box(TARGET + [0.05, 0.0, side * (gap_m / 2 + 0.01)], half) for side in (-1.0, 1.0)]


@pytest.fixture(scope="module", params=["panda", "ur5 by path"])
def arm(request):
    return _arm(request.param)


def test_the_goal_clearance_is_that_of_a_posture_with_the_tool_on_the_target(arm):
    obstacles = [*_slot(0.3), rmp.Sphere(TARGET + [0.0, 0.2, 0.0], 0.05)]
    found = goal_clearance(arm, obstacles, TARGET)
    assert found.reached > 0 and math.isfinite(found.clearance_m)
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, found.q)
    tool = data.oMf[arm.model.getFrameId(arm.ee_frame)].translation
    assert np.linalg.norm(tool - TARGET) < REACH_TOLERANCE_M
    assert np.all(found.q >= arm.q_min) and np.all(found.q <= arm.q_max)
    leaf = rmp.leaves.CollisionAvoidance(obstacles)  # the same clearance by the collision leaf's own map
    rmp.Flow(arm, leaves=[leaf, rmp.leaves.Damping()]).step(found.q, np.zeros(arm.nv))
    assert found.clearance_m == pytest.approx(leaf.last_min_distance, abs=1e-9)


def test_a_wider_slot_gives_a_clearer_goal_and_an_obstacle_on_the_target_none(arm):
    narrow, wide = (goal_clearance(arm, _slot(gap), TARGET).clearance_m for gap in (0.2, 0.5))
    assert 0.0 < narrow and narrow + 0.05 < wide  # boards 0.1 m and 0.25 m from the tool
    inside = goal_clearance(arm, [rmp.Sphere(TARGET, 0.3)], TARGET)
    assert inside.reached > 0 and inside.clearance_m < 0.0  # every posture collides


def test_the_goal_clearance_is_seeded():
    arm = load_robot("panda")
    a, b = (goal_clearance(arm, _slot(0.25), TARGET, seed=3) for _ in range(2))
    assert a.clearance_m == b.clearance_m and np.array_equal(a.q, b.q)


def test_an_obstacle_that_is_not_a_primitive_is_refused_by_name():
    from rmp.errors import InvalidGain

    cloud = rmp.PointCloud(np.array([[0.5, 0.0, 0.3], [0.5, 0.1, 0.3]]))
    message = "obstacle 1 is a PointCloud; valid types: Sphere, Box, Capsule, Plane"
    with pytest.raises(InvalidGain, match=message):
        goal_clearance(load_robot("panda"), [rmp.Sphere([0.3, 0.3, 0.3], 0.05), cloud], TARGET)


def test_a_scenario_with_a_mesh_has_no_goal_clearance_and_one_of_primitives_has():
    from pathlib import Path

    import scenarios

    folder = Path(scenarios.__file__).parent / "builtin"
    assert scenario_goal_clearance(load_scenario(folder / "shelf_mesh_reach.toml")) is None
    scene = generate("clutter", 2, seed=4242, robot="xarm7")[1]  # a shelf
    value = scenario_goal_clearance(scene)
    assert value is not None and -0.1 < value < 0.1


def test_the_text_report_sums_up_the_goal_clearances_of_solved_and_failed_scenes(capsys):
    from scenarios.cli import main
    from scenarios.commands.bench_suite import _goal_clearance_line

    entries = [
        {"success": {"a": True, "b": False}, "goal_clearance_m": 0.03},
        {"success": {"a": False, "b": True}, "goal_clearance_m": 0.02},
        {"success": {"a": False, "b": False}, "goal_clearance_m": 0.004},
        {"success": {"a": False, "b": False}, "goal_clearance_m": None},  # a mesh: not counted
    ]
    assert _goal_clearance_line(entries) == (
        "goal clearance (clearest posture at the target, mm): scenes a reactive method solves "
        "median 25.0, range 20.0 to 30.0 (2); scenes none solves median 4.0, range 4.0 to 4.0 (1)"
    )
    command = ["bench", "suite", "clutter", "--n", "2", "--seed", "4242", "--compare", "--methods"]
    assert main([*command, "deterministic", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "goal clearance (clearest posture at the target, mm): scenes a reactive method solves" in out


def test_a_report_without_the_planner_still_lists_each_scenario_with_its_goal_clearance():
    from scenarios.commands.compare_rows import add_goal_clearances

    scenes = generate("clutter", 2, seed=4242, robot="panda")
    report = {"methods": []}
    add_goal_clearances(report, scenes, {"deterministic": [True, False]})
    assert [list(entry) for entry in report["scenarios"]] == [
        ["name", "kind", "success", "goal_clearance_m"]
    ] * 2
    assert [entry["success"] for entry in report["scenarios"]] == [
        {"deterministic": True},
        {"deterministic": False},
    ]
    assert [entry["goal_clearance_m"] for entry in report["scenarios"]] == [
        scenario_goal_clearance(s) for s in scenes
    ]
