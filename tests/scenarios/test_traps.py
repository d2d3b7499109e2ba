"""The trap suite and the stochastic resolver on the built-in trap, end to end in MuJoCo."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scenarios.cli import main
from scenarios.schema import load_scenario
from scenarios.suite import generate
from scenarios.traps import METHODS, with_method


def test_trap_generator_is_deterministic_and_alternates_kinds():
    a, b = generate("traps", 6, seed=3), generate("traps", 6, seed=3)
    assert [s.model_dump() for s in a] == [s.model_dump() for s in b]
    kinds = [next(t for t in s.tags if t in ("symmetric", "asymmetric")) for s in a]
    assert kinds == ["symmetric", "asymmetric"] * 3
    assert all(len(s.obstacles) == (1 if k == "symmetric" else 2) for s, k in zip(a, kinds, strict=True))
    assert generate("traps", 6, seed=4)[0].model_dump() != a[0].model_dump()


@pytest.mark.parametrize("arm", ["ur5", "xarm7"])
def test_traps_are_generated_for_any_arm_from_its_geometry(arm):
    from scenarios.build import build_flow
    from scenarios.suite import start_clearance

    panda, other = generate("traps", 4, seed=5), generate("traps", 4, seed=5, robot=arm)
    assert all(s.robot == arm for s in other)
    for a, b in zip(panda, other, strict=True):
        assert a.tags == b.tags and len(a.obstacles) == len(b.obstacles)
        assert a.targets[0].position != b.targets[0].position  # placed from the arm's own geometry
    for scenario in other:
        setup = build_flow(scenario)
        assert start_clearance(arm, setup.obstacles) >= 0.02


def ur5_by_path():
    """The UR5 as a scenario's ``[robot]`` table: its URDF path, tool frame, package folder and home."""
    from robots.paths import share_dir
    from scenarios.schema import RobotFile
    from tests.robots.conftest import UR5_HOME, ur5_urdf

    return RobotFile(urdf=str(ur5_urdf()), ee_frame="tool0", package_dirs=[str(share_dir())], home=UR5_HOME)


def test_traps_of_an_arm_loaded_by_path_are_those_of_the_same_arm_by_name():
    by_path, by_name = generate("traps", 4, seed=4242, robot=ur5_by_path()), generate("traps", 4, 4242, "ur5")
    for i, (a, b) in enumerate(zip(by_path, by_name, strict=True)):
        assert a.robot == ur5_by_path() and a.name == f"trap-ur5_robot-4242-{i}"
        assert f"of seed 4242 for {ur5_by_path().urdf}" in a.description
        fields = {"name", "robot", "description"}
        assert a.model_dump(exclude=fields) == b.model_dump(exclude=fields)


@pytest.mark.parametrize("arm", ["panda", "ur5", "xarm7"])
def test_trap_targets_sit_inside_the_arms_reach(arm):
    from scenarios.traps import TARGET_REACH_SHARE, arm_reach

    shoulder, reach = arm_reach(arm)
    for scenario in generate("traps", 6, seed=11, robot=arm):
        share = np.linalg.norm(np.asarray(scenario.targets[0].position) - shoulder) / reach
        # the drawn share, give or take the wall's and the target's sideways offsets (<= 0.07 ell)
        assert TARGET_REACH_SHARE[0] - 0.05 <= share <= TARGET_REACH_SHARE[1] + 0.05


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["panda", "ur5", "xarm7"])
def test_generated_traps_are_feasible_for_the_arms_body(arm):
    from scenarios import planner

    for scenario in generate("traps", 2, seed=4242, robot=arm):  # a symmetric and an asymmetric trap
        assert planner.plan_scenario(scenario)["success"], scenario.name


def test_methods_set_resolver_and_detour():
    scenario = generate("traps", 1)[0]
    assert "detour_rmp" not in with_method(scenario, "deterministic").leaves
    fixed = with_method(scenario, "fixed-side-detour")
    assert fixed.resolver == "deterministic" and fixed.leaves["detour_rmp"] == {"side": 1}
    mode = with_method(scenario, "wasserstein-mode")
    assert mode.resolver == "wasserstein" and mode.resolver_params == {"output": "mode"}


@pytest.mark.slow
def test_wasserstein_escapes_the_builtin_trap_where_deterministic_stalls(capsys):
    assert main(["run", "trap_behind_wall", "--json"]) == 1
    stalled = json.loads(capsys.readouterr().out)
    assert not stalled["success"] and stalled["collisions"] == 0
    assert main(["run", "trap_behind_wall", "--resolver", "wasserstein", "--json"]) == 0
    escaped = json.loads(capsys.readouterr().out)
    assert escaped["success"] and escaped["collisions"] == 0 and escaped["min_clearance_m"] > 0


@pytest.mark.slow
def test_compare_reports_every_method(capsys):
    assert main(["bench", "suite", "traps", "--n", "2", "--compare", "--json", "--workers", "2"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["suite"] == "traps" and report["robot"] == "panda"
    assert [row["method"] for row in report["methods"]] == [*METHODS, "rrt-connect"]
    by_method = {row["method"]: row for row in report["methods"]}
    assert by_method["deterministic"]["success_rate_symmetric"] == 0.0
    assert by_method["wasserstein-mode"]["success_rate_symmetric"] == 1.0
    assert all(row["collision_rate"] == 0.0 for row in report["methods"] if row["method"] in METHODS)


def test_compare_on_an_arm_loaded_by_path_plans_and_runs_its_traps(capsys):
    from robots.paths import share_dir
    from tests.robots.conftest import ur5_urdf

    args = ["--robot", str(ur5_urdf()), "--ee-frame", "tool0", "--package-dir", str(share_dir())]
    command = ["bench", "suite", "traps", "--n", "2", "--compare", "--methods", "deterministic", "--json"]
    assert main([*command, *args, "--workers", "1"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["robot"] == str(ur5_urdf())
    assert [row["method"] for row in report["methods"]] == ["deterministic", "rrt-connect"]
    assert [row["name"] for row in report["scenarios"]] == ["trap-ur5_robot-0-0", "trap-ur5_robot-0-1"]
    assert report["methods"][0]["runs"] == 2 and report["methods"][0]["collision_rate"] == 0.0
    assert report["planner"]["feasible_rate"] == 1.0


def test_builtin_trap_accepts_wasserstein_parameters(tmp_path):
    text = load_scenario("trap_behind_wall").model_dump()
    assert text["name"] == "trap_behind_wall"
    path = tmp_path / "trap.toml"
    path.write_text(
        'name = "t"\nrobot = "panda"\nduration_s = 0.05\nresolver = "wasserstein"\n'
        '[resolver_params]\nn_samples = 8\noutput = "sample"\nseed = 2\n'
        "[[targets]]\nposition = [0.64, 0.0, 0.40]\n"
        '[[obstacles]]\ntype = "box"\ncenter = [0.5, 0.0, 0.4]\nhalf_extents = [0.015, 0.15, 0.2]\n'
        "[leaves.detour_rmp]\naccel_gain = 40.0\n"
    )
    assert main(["check", str(path)]) == 0
    assert main(["run", str(path), "--json"]) in (0, 1)
    path.write_text(path.read_text().replace('output = "sample"', 'output = "sideways"'))
    assert main(["check", str(path)]) == 2


#: (arm, trap index) pairs of seed 4242: a symmetric and an asymmetric trap per arm
ESCAPES = [("panda", 1), ("panda", 2), ("ur5", 3), ("ur5", 4), ("xarm7", 1), ("xarm7", 4)]


@pytest.mark.slow
@pytest.mark.parametrize(("arm", "index"), ESCAPES, ids=[f"{a}-{i}" for a, i in ESCAPES])
def test_a_generated_trap_the_deterministic_fails_and_wasserstein_solves(arm, index):
    from scenarios.runner import run_scenario

    scenario = generate("traps", index + 1, seed=4242, robot=arm)[index]
    assert scenario.tags[-1] == ("asymmetric" if index % 2 else "symmetric")
    stalled = run_scenario(with_method(scenario, "deterministic")).metrics
    escaped = run_scenario(with_method(scenario, "wasserstein-sample")).metrics
    assert not stalled["success"] and stalled["collisions"] == 0
    assert escaped["success"] and escaped["collisions"] == 0


def test_compare_runs_only_the_methods_asked_for(capsys):
    from scenarios.traps import pick_methods

    assert pick_methods(None) == (list(METHODS), None)
    assert pick_methods("wasserstein-mode, deterministic") == (["deterministic", "wasserstein-mode"], None)
    methods, problem = pick_methods("deterministic,sideways")
    assert not methods and "sideways" in problem and "wasserstein-sample" in problem
    assert main(["bench", "suite", "traps", "--n", "1", "--compare", "--methods", "sideways"]) == 2
    assert main(["bench", "suite", "traps", "--n", "1", "--methods", "deterministic"]) == 2
    assert "only with --compare" in capsys.readouterr().err


#: (arm, symmetric trap, asymmetric trap) of seed 4242 that the tool-and-body proposals solve
BODY_ESCAPES = [("panda", 0, 1), ("ur5", 4, 3), ("xarm7", 0, 1), ("ur5-by-path", 4, 3)]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("arm", "symmetric", "asymmetric"), BODY_ESCAPES, ids=[a for a, _, _ in BODY_ESCAPES]
)
def test_tool_and_body_proposals_solve_traps_the_deterministic_fails(arm, symmetric, asymmetric):
    from scenarios.runner import run_scenario

    robot = ur5_by_path() if arm == "ur5-by-path" else arm
    scenarios = generate("traps", max(symmetric, asymmetric) + 1, seed=4242, robot=robot)
    for index, kind in ((symmetric, "symmetric"), (asymmetric, "asymmetric")):
        scenario = scenarios[index]
        assert scenario.tags[-1] == kind
        stalled = run_scenario(with_method(scenario, "deterministic")).metrics
        escaped = run_scenario(with_method(scenario, "wasserstein-sample-4way-body")).metrics
        assert not stalled["success"] and stalled["collisions"] == 0, scenario.name
        assert escaped["success"] and escaped["collisions"] == 0, scenario.name


#: (arm, trap index) of seed 4242 that the tool-and-body method fails and the posture proposal solves
POSTURE_ESCAPES = [("ur5", 0), ("panda", 13)]


@pytest.mark.slow
@pytest.mark.parametrize(("arm", "index"), POSTURE_ESCAPES, ids=[f"{a}-{i}" for a, i in POSTURE_ESCAPES])
def test_posture_proposal_solves_traps_the_tool_and_body_proposals_fail(arm, index):
    from scenarios.runner import run_scenario

    scenario = generate("traps", index + 1, seed=4242, robot=arm)[index]
    stalled = run_scenario(with_method(scenario, "wasserstein-sample-4way-body")).metrics
    escaped = run_scenario(with_method(scenario, "wasserstein-sample-4way-body-posture")).metrics
    assert not stalled["success"] and stalled["collisions"] == 0
    assert escaped["success"] and escaped["collisions"] == 0


#: (arm, seed, trap) that the posture method solves only with via points
VIA_ESCAPES = [("panda", 7, 26)]
VIA_IDS = [f"{a}-{s}-{i}" for a, s, i in VIA_ESCAPES]


@pytest.mark.slow
@pytest.mark.parametrize(("arm", "seed", "index"), VIA_ESCAPES, ids=VIA_IDS)
def test_posture_via_points_solve_traps_the_straight_posture_pull_fails(arm, seed, index):
    from scenarios.runner import run_scenario

    scenario = with_method(
        generate("traps", index + 1, seed=seed, robot=arm)[index], "wasserstein-sample-4way-body-posture"
    )
    straight = scenario.model_copy(update={"leaves": {**scenario.leaves, "posture_rmp": {"via_points": 0}}})
    stalled, escaped = run_scenario(straight).metrics, run_scenario(scenario).metrics
    assert not stalled["success"] and stalled["collisions"] == 0
    assert escaped["success"] and escaped["collisions"] == 0
