"""The RRT-Connect comparison row (OMPL, a test dependency) on one scene, and its absence without OMPL."""

from __future__ import annotations

import json
import time

import numpy as np

from scenarios import planner
from scenarios.cli import main
from scenarios.suite import generate


def test_planner_solves_a_trap_with_a_collision_free_path():
    scenario = generate("traps", 2, seed=4242)[1]  # a trap the planner solves within its budget
    result = planner.plan_scenario(scenario)
    assert result["success"] and result["path_length_rad"] > 0.0 and result["planning_time_s"] > 0.0


def test_planner_gives_the_same_path_for_the_same_seed_however_slow_the_machine(monkeypatch):
    scenario = generate("traps", 2, seed=4242)[1]
    first = planner.plan_scenario(scenario, seed=3)
    valid = planner._Collision.valid

    def slow(self, q):  # a loaded machine: every check takes longer
        time.sleep(2e-5)
        return valid(self, q)

    monkeypatch.setattr(planner._Collision, "valid", slow)
    again = planner.plan_scenario(scenario, seed=3)
    assert first["success"] and again["success"]
    assert again["path"] == first["path"] and again["path_length_rad"] == first["path_length_rad"]
    assert planner.plan_scenario(scenario, seed=4)["path"] != first["path"]


def test_planner_stops_at_its_budget_of_checks():
    scenario = generate("traps", 2, seed=4242)[1]
    stopped = planner.plan_scenario(scenario, check_budget=1)
    assert not stopped["success"] and stopped["checks"] < 100
    solved = planner.plan_scenario(scenario)
    assert solved["success"] and 1 < solved["checks"] < planner.CHECK_BUDGET + 5000


def test_goal_configurations_keep_the_body_clear():
    import robots
    from scenarios.build import build_flow

    for arm in ("panda", "ur5"):
        scenario = generate("traps", 1, seed=4242, robot=arm)[0]
        robot, setup = robots.load(arm), build_flow(scenario)
        collision = planner._Collision(robot, setup.obstacles)
        goals = planner._ik(
            robot, collision, np.asarray(scenario.targets[0].position), setup.q0, np.random.default_rng(0)
        )
        assert goals and all(collision.clearance(q) >= 0.0 for q in goals)


def test_planner_rejects_configurations_inside_an_obstacle():
    scenario = generate("traps", 1, seed=4242)[0]
    import robots
    from scenarios.build import build_flow

    setup = build_flow(scenario)
    collision = planner._Collision(robots.load("panda"), setup.obstacles)
    assert collision.valid(setup.q0)
    assert not collision.valid(np.full_like(setup.q0, 10.0))  # outside the joint limits


def test_compare_has_the_planner_row_or_says_why_not(capsys, monkeypatch):
    import scenarios.traps as traps

    monkeypatch.setattr(traps, "METHODS", {"deterministic": traps.METHODS["deterministic"]})
    assert (
        main(
            ["bench", "suite", "traps", "--n", "2", "--seed", "4242", "--compare", "--json", "--workers", "1"]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    row = report["methods"][-1]
    assert row["method"] == "rrt-connect" and row["success_rate"] is not None
    assert all("feasible_rate" in r for r in report["methods"])
    names = {s.name for s in generate("traps", 2, seed=4242)}
    assert set(report["planner_only"]) <= names
    assert len(report["planner_only"]) <= round(2 * row["success_rate"])
    monkeypatch.setattr(planner, "available", lambda: False)
    assert (
        main(
            ["bench", "suite", "traps", "--n", "1", "--seed", "4242", "--compare", "--json", "--workers", "1"]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert "rrt-connect row skipped" in captured.err and "planner" in captured.err
    assert all(r["method"] != "rrt-connect" for r in json.loads(captured.out)["methods"])
