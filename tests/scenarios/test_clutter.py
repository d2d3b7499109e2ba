"""The clutter suite: tabletops, shelves and bins for any arm, generated without reference to a method."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.build import build_flow
from scenarios.clutter import GOAL_CLEARANCE_M
from scenarios.goal_clearance import scenario_goal_clearance
from scenarios.obstacles import point_distance
from scenarios.suite import generate, start_clearance


@pytest.mark.parametrize("arm", ["panda", "ur5", "xarm7"])
def test_clutter_scenes_are_seeded_cluttered_and_clear_of_target_and_arm(arm):
    a, b = generate("clutter", 6, seed=9, robot=arm), generate("clutter", 6, seed=9, robot=arm)
    assert [s.model_dump() for s in a] == [s.model_dump() for s in b]
    assert [s.tags[-1] for s in a] == ["tabletop", "shelf", "bin"] * 2
    for scenario in a:
        assert scenario.robot == arm and 5 <= len(scenario.obstacles) <= 12
        setup = build_flow(scenario)
        target = np.asarray(scenario.targets[0].position)
        assert min(point_distance(p, target) for p in setup.obstacles) >= 0.06
        assert start_clearance(arm, setup.obstacles) >= 0.02
        assert scenario_goal_clearance(scenario) >= GOAL_CLEARANCE_M
    assert generate("clutter", 1, seed=10, robot=arm)[0].model_dump() != a[0].model_dump()
    assert generate("clutter", 3, seed=9, robot=arm)[0].model_dump() == a[0].model_dump()


def test_a_draw_whose_target_no_posture_reaches_clear_of_the_obstacles_is_drawn_again():
    """The UR5's bin 5 of seed 4242: its first draw has no collision-free posture at the target."""
    from scenarios.clutter import _primitive, clutter_scene
    from scenarios.goal_clearance import goal_clearance
    from scenarios.robot_source import load_robot

    robot = load_robot("ur5")
    unchecked, checked = clutter_scene(4242, 5, "ur5", goal_clearance_m=None), clutter_scene(4242, 5, "ur5")
    assert unchecked[0] == checked[0] == "bin" and str(unchecked) != str(checked)
    for _, specs, target in (unchecked, checked):
        assert min(point_distance(_primitive(spec), target) for spec in specs) >= 0.06
    before = goal_clearance(robot, [_primitive(spec) for spec in unchecked[1]], unchecked[2])
    after = goal_clearance(robot, [_primitive(spec) for spec in checked[1]], checked[2])
    assert before.clearance_m < 0.0 and after.clearance_m >= GOAL_CLEARANCE_M
    # a scene the check passes at once is the draw it starts from
    assert str(clutter_scene(4242, 4, "ur5")) == str(clutter_scene(4242, 4, "ur5", goal_clearance_m=None))


@pytest.mark.parametrize(("arm", "index"), [("xarm7", 1), ("ur5-by-path", 14)])
def test_a_target_the_arm_reaches_with_less_than_the_floor_to_spare_is_drawn_again(arm, index):
    """The xArm7's shelf 1 and the UR5's bin 14 (loaded by path) of seed 4242: clear, but by under 5 mm."""
    from scenarios.clutter import _primitive, clutter_scene
    from scenarios.goal_clearance import goal_clearance
    from scenarios.robot_source import load_robot
    from tests.scenarios.test_traps import ur5_by_path

    robot = ur5_by_path() if arm == "ur5-by-path" else arm
    tight, kept = clutter_scene(4242, index, robot, goal_clearance_m=0.0), clutter_scene(4242, index, robot)
    assert tight[0] == kept[0] and str(tight) != str(kept)
    before, after = (
        goal_clearance(load_robot(robot), [_primitive(spec) for spec in specs], target).clearance_m
        for _, specs, target in (tight, kept)
    )
    assert 0.0 <= before < GOAL_CLEARANCE_M <= after
    assert GOAL_CLEARANCE_M == 0.005


def test_clutter_of_an_arm_loaded_by_path_is_that_of_the_same_arm_by_name():
    from scenarios.clutter import clutter_scene
    from tests.scenarios.test_traps import ur5_by_path

    by_path, by_name = generate("clutter", 6, seed=9, robot=ur5_by_path()), generate("clutter", 6, 9, "ur5")
    unchecked = clutter_scene(9, 5, ur5_by_path(), goal_clearance_m=None)
    assert str(unchecked) != str(clutter_scene(9, 5, ur5_by_path()))  # scene 5: drawn again by the goal check
    fields = {"name", "robot", "description"}
    for i, (a, b) in enumerate(zip(by_path, by_name, strict=True)):
        assert a.name == f"clutter-ur5_robot-9-{i}" and ur5_by_path().urdf in a.description
        assert a.model_dump(exclude=fields) == b.model_dump(exclude=fields)


def test_versus_deterministic_counts_fixed_and_lost_scenarios():
    from scenarios.commands.compare_rows import versus_deterministic

    counts = versus_deterministic([True, False, False, True, False], [True, True, False, False, True])
    assert counts == {"fixed_vs_deterministic": 2, "lost_vs_deterministic": 1, "deterministic_failures": 3}
    assert versus_deterministic([], []) == dict.fromkeys(counts, 0)


def test_clutter_compare_reports_each_kind_and_each_method_against_the_deterministic(capsys):
    import json

    from scenarios.cli import main

    command = ["bench", "suite", "clutter", "--n", "3", "--seed", "4242", "--compare", "--json"]
    assert main([*command, "--methods", "deterministic,fixed-side-detour", "--workers", "1"]) == 0
    report = json.loads(capsys.readouterr().out)
    rows = {row["method"]: row for row in report["methods"]}
    assert [s["kind"] for s in report["scenarios"]] == ["tabletop", "shelf", "bin"]
    for method in ("deterministic", "fixed-side-detour"):
        row = rows[method]
        done = [s["success"][method] for s in report["scenarios"]]
        base = [s["success"]["deterministic"] for s in report["scenarios"]]
        assert row["success_rate"] == pytest.approx(sum(done) / 3)
        assert [row[f"success_rate_{kind}"] for kind in ("tabletop", "shelf", "bin")] == [
            float(d) for d in done
        ]
        assert row["fixed_vs_deterministic"] == sum(d and not b for d, b in zip(done, base, strict=True))
        assert row["lost_vs_deterministic"] == sum(b and not d for d, b in zip(done, base, strict=True))
        assert row["deterministic_failures"] == base.count(False)
        feasible = [s["feasible"] for s in report["scenarios"]]
        fixed = [d and not b and f for d, b, f in zip(done, base, feasible, strict=True)]
        assert row["fixed_feasible_vs_deterministic"] == sum(fixed)
        assert row["deterministic_feasible_failures"] == sum(
            f and not b for b, f in zip(base, feasible, strict=True)
        )
    assert (
        rows["deterministic"]["fixed_vs_deterministic"] == rows["deterministic"]["lost_vs_deterministic"] == 0
    )
    assert "success_rate_symmetric" not in rows["deterministic"]
    for scene, entry in zip(generate("clutter", 3, 4242), report["scenarios"], strict=True):
        assert entry["goal_clearance_m"] == scenario_goal_clearance(scene)  # seeded: the same every time
        assert -0.2 < entry["goal_clearance_m"] < 0.2


#: (arm, seed, scene, method): clutter scenes the deterministic resolver fails and the method solves
CLUTTER_ESCAPES = [
    ("panda", 4242, 37, "wasserstein-sample-4way-body"),
    ("ur5", 4242, 1, "wasserstein-sample-4way-body-posture"),
    ("xarm7", 4242, 4, "wasserstein-sample-4way-body-posture"),  # a shelf: solved by settling (below)
]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("arm", "seed", "index", "method"), CLUTTER_ESCAPES, ids=[a for a, _, _, _ in CLUTTER_ESCAPES]
)
def test_a_clutter_scene_the_deterministic_fails_and_wasserstein_solves(arm, seed, index, method):
    from scenarios.runner import run_scenario
    from scenarios.traps import with_method

    scenario = generate("clutter", index + 1, seed=seed, robot=arm)[index]
    stalled = run_scenario(with_method(scenario, "deterministic")).metrics
    solved = run_scenario(with_method(scenario, method)).metrics
    assert not stalled["success"] and stalled["collisions"] == 0, scenario.name
    assert solved["success"] and solved["collisions"] == 0, scenario.name


@pytest.mark.slow
def test_the_xarm7_shelf_needs_the_posture_leaf_to_settle():
    """Without settling, the barrier holds the tool short of the shelf's target (solved above with it)."""
    from scenarios.runner import run_scenario
    from scenarios.traps import with_method

    scenario = with_method(generate("clutter", 5, seed=4242, robot="xarm7")[4], CLUTTER_ESCAPES[-1][-1])
    leaves = {**scenario.leaves, "posture_rmp": {"settle_distance": 0.0}}
    stalled = run_scenario(scenario.model_copy(update={"leaves": leaves})).metrics
    assert not stalled["success"] and stalled["collisions"] == 0
    assert stalled["final_position_error_m"] > 0.01
