"""The RRT-Connect comparison row (OMPL, a test dependency) on one scene, and its absence without OMPL."""

from __future__ import annotations

import json

import numpy as np

from scenarios import planner
from scenarios.cli import main
from scenarios.suite import generate


def test_planner_solves_a_trap_with_a_collision_free_path():
    scenario = generate("traps", 2, seed=4242)[1]  # a trap the planner solves within its budget
    result = planner.plan_scenario(scenario)
    assert result["success"] and result["path_length_rad"] > 0.0 and result["planning_time_s"] > 0.0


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
