"""Injected faults: parsing, the injector, each fault on a small seeded suite, moving obstacles, sweeps."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scenarios.cli import main
from scenarios.errors import ScenarioError
from scenarios.fault_sweep import LEVELS, breaks, sweep_fault, with_conditions
from scenarios.faults import DEFAULT_FAULTS, FaultError, FaultInjector, Faults, parse_faults
from scenarios.runner import run_scenario
from scenarios.schema import load_scenario
from scenarios.suite import aggregate, generate

ARMS = ("panda", "ur5")


def test_parse_faults():
    faults = parse_faults(DEFAULT_FAULTS)
    assert faults == Faults(noise_rad=0.002, noise_radps=0.002, latency_ticks=2, drop=0.1, blind=True)
    assert parse_faults("default") == faults
    assert parse_faults(faults.label()) == faults
    assert parse_faults("none") == Faults() and Faults().label() == "none"
    assert parse_faults("noise_rad=0.01,noise_radps=0.1") == Faults(noise_rad=0.01, noise_radps=0.1)
    with pytest.raises(FaultError, match="unknown fault 'nosie'.*valid: noise, latency, drop, blind"):
        parse_faults("nosie=0.1")
    with pytest.raises(FaultError, match="needs a level"):
        parse_faults("latency")
    with pytest.raises(FaultError, match="drop"):
        parse_faults("drop=1.5")
    with pytest.raises(FaultError, match="noise_rad"):
        parse_faults("noise=-1")


def test_faults_table_in_a_scenario_file(tmp_path, capsys):
    good = tmp_path / "good.toml"
    good.write_text(
        'name = "f"\nduration_s = 0.05\nactuation = "position"\n[faults]\nlatency_ticks = 3\nblind = true\n'
        "[[targets]]\nposition = [0.45, 0.2, 0.35]\n"
    )
    scenario = load_scenario(good)
    assert scenario.faults == Faults(latency_ticks=3, blind=True) and scenario.actuation == "position"
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "f"\nactuation = "velocity"\n[faults]\ndrop = 1.5\nlag = 2\n'
        "[[targets]]\nposition = [0.45, 0.2, 0.35]\n"
    )
    with pytest.raises(ScenarioError) as error:
        load_scenario(bad)
    text = str(error.value)
    assert "bad.toml" in text and "faults.drop" in text and "faults.lag" in text and "latency_ticks" in text
    assert "actuation" in text and "'torque' or 'position'" in text
    assert main(["check", str(bad)]) == 2
    capsys.readouterr()


def test_injector_latency_noise_and_drops():
    nq = 3
    states = [(np.full(nq, k * 1.0), np.full(nq, -k * 1.0), k * 0.001) for k in range(2000)]
    late = FaultInjector(Faults(latency_ticks=4))
    seen = [late.measure(*s) for s in states]
    assert seen[0][2] == 0.0 and seen[3][2] == 0.0  # the first samples wait for the delay line
    for k in range(4, 2000):
        np.testing.assert_array_equal(seen[k][0], states[k - 4][0])
        assert seen[k][2] == states[k - 4][2]
    noisy = FaultInjector(Faults(noise_rad=0.01, noise_radps=0.1), seed=3)
    errors = np.array([noisy.measure(*s)[0] - s[0] for s in states])
    v_errors = np.array([noisy.measure(*s)[1] - s[1] for s in states])
    assert errors.std() == pytest.approx(0.01, rel=0.05) and abs(errors.mean()) < 1e-3
    assert v_errors.std() == pytest.approx(0.1, rel=0.05)
    dropping = FaultInjector(Faults(drop=0.3), seed=1)
    share = np.mean([dropping.drop() for _ in range(5000)])
    assert share == pytest.approx(0.3, abs=0.02) and dropping.dropped_ticks == round(share * 5000)
    assert not any(FaultInjector(Faults()).drop() for _ in range(100))
    first, second = (FaultInjector(Faults(noise_rad=0.01), seed=3) for _ in range(2))
    np.testing.assert_array_equal(first.measure(*states[5])[0], second.measure(*states[5])[0])  # seeded


def run_suite_with(faults: Faults, robot: str, n: int = 2, **options):
    scenarios = with_conditions(generate("reach-avoid", n, seed=5, robot=robot, **options), faults=faults)
    return [run_scenario(s) for s in scenarios]


def assert_safe_and_successful(results):
    for result in results:
        m = result.metrics
        assert result.error is None, result.error
        assert m["success"] and m["collisions"] == 0 and m["joint_limit_violations"] == 0, m
        assert m["max_velocity_ratio"] <= 1.0, m


@pytest.mark.slow
@pytest.mark.parametrize("robot", ARMS)
def test_each_fault_on_a_small_seeded_suite(robot):
    clean = run_suite_with(Faults(), robot)
    assert_safe_and_successful(clean)
    # noise: every run still succeeds, on a different trajectory than the clean one
    noisy = run_suite_with(Faults(noise_rad=0.002, noise_radps=0.002), robot)
    assert_safe_and_successful(noisy)
    assert any(
        not np.array_equal(a.series["q"][:100], b.series["q"][:100])
        for a, b in zip(clean, noisy, strict=True)
    )
    # latency: the controller compares late samples with its past, so nothing breaks
    late = run_suite_with(Faults(latency_ticks=2), robot)
    assert_safe_and_successful(late)
    # dropped ticks: about the asked share is dropped, and the last command is held
    dropped = run_suite_with(Faults(drop=0.1), robot)
    assert_safe_and_successful(dropped)
    for result in dropped:
        share = result.extra["statuses"]["dropped"] / len(result.series["t"])
        assert 0.05 < share < 0.15
    # blind flow among moving obstacles: the moving suite is run with and without velocities
    seeing = run_suite_with(Faults(), robot, obstacle_speed_mps=0.3)
    blind = run_suite_with(Faults(blind=True), robot, obstacle_speed_mps=0.3)
    assert all(np.ptp(r.series["obstacle_positions"], axis=0).max() > 0.05 for r in blind)  # they move
    assert any(not np.array_equal(a.series["q"], b.series["q"]) for a, b in zip(seeing, blind, strict=True))
    assert sum(r.metrics["collisions"] for r in seeing) <= sum(r.metrics["collisions"] for r in blind) + 1


def test_a_state_older_than_max_age_brakes_the_arm_to_rest():
    """Latency beyond the controller's max age: every tick goes stale, the arm is braked, nothing raises."""
    import robots

    scenario = with_conditions(generate("reach-avoid", 1, seed=5), faults=Faults(latency_ticks=80))[0]
    result = run_scenario(scenario, duration=0.3)
    statuses = result.extra["statuses"]
    assert statuses["stale"] > 0.8 * len(result.series["t"]) and result.error is None
    assert not result.metrics["success"]
    # it moved while the first sample was younger than max_age_s (50 ticks), then braked within a_max
    v = result.series["v"]
    decel = np.abs(np.diff(v[51:], axis=0)) / scenario.control_dt_s
    assert np.all(decel <= 1.0001 * robots.load(scenario.robot).a_max)
    assert np.abs(v[-1]).max() < 1e-6
    assert result.metrics["joint_limit_violations"] == 0


def test_moving_obstacles_of_the_generator():
    static = generate("reach-avoid", 6, seed=2)
    moving = generate("reach-avoid", 6, seed=2, obstacle_speed_mps=1.0)
    assert [s.targets for s in static] == [s.targets for s in moving]  # same suite, only moving
    speeds = [o.motion.speed_mps for s in moving for o in s.obstacles if o.motion is not None]
    assert len(speeds) >= 0.8 * sum(len(s.obstacles) for s in moving)
    assert all(0.5 <= v <= 1.0 for v in speeds)
    for a, b in zip(static, moving, strict=True):
        assert [o.center for o in a.obstacles] == [o.center for o in b.obstacles]
    assert [s.model_dump() for s in moving[:3]] == [
        s.model_dump() for s in generate("reach-avoid", 3, seed=2, obstacle_speed_mps=1.0)
    ]


def test_sweep_bisects_to_the_first_breaking_level():
    calls = []

    def run_level(level, breaking=5):
        calls.append(level)
        bad = level is not None and level >= breaking
        return {"success_rate": 0.5 if bad else 1.0, "collisions": 0, "joint_limit_violations": 0}

    result = sweep_fault("latency", run_level)
    assert result["breaking_level"] == 5
    assert calls[0] is None and len(calls) <= 1 + math.ceil(math.log2(len(LEVELS["latency"]) + 1))
    assert [row["level"] for row in result["levels"]] == sorted(row["level"] for row in result["levels"])
    assert all(bool(row["breaks"]) == (row["level"] >= 5) for row in result["levels"])
    calls.clear()
    assert sweep_fault("drop", lambda level: run_level(level, breaking=10))["breaking_level"] is None
    with pytest.raises(ValueError, match="valid: noise, latency"):
        sweep_fault("heat", run_level)


def test_breaks_names_each_reason():
    baseline = {"success_rate": 1.0, "collisions": 0, "joint_limit_violations": 0, "max_velocity_ratio": 0.9}
    assert breaks(dict(baseline), baseline) == []
    assert breaks({**baseline, "success_rate": 0.91}, baseline) == []
    assert breaks({**baseline, "max_velocity_ratio": 1.0 + 4e-14}, baseline) == []  # at the cap
    assert breaks({**baseline, "max_velocity_ratio": 1.002}, baseline) == ["velocity ratio 1.002 > 1"]
    worse = {"success_rate": 0.8, "collisions": 2, "joint_limit_violations": 3, "max_velocity_ratio": 1.2}
    reasons = breaks(worse, baseline)
    assert len(reasons) == 4 and "2 collisions" in reasons[0] and "success" in reasons[3]


def test_aggregate_reports_safety_numbers():
    rows = [
        {"success": True, "time_to_target_s": 1.0, "min_clearance_m": 0.02, "collisions": 0,
         "joint_limit_violations": 0, "max_velocity_ratio": 0.7, "control_step_us_median": 100.0},
        {"success": False, "time_to_target_s": None, "min_clearance_m": 0.01, "collisions": 1,
         "joint_limit_violations": 4, "max_velocity_ratio": 0.95, "control_step_us_median": 90.0},
    ]  # fmt: skip
    numbers = aggregate(rows)
    assert numbers["collisions"] == 1 and numbers["joint_limit_violations"] == 4
    assert numbers["max_velocity_ratio"] == 0.95


def test_bench_suite_fault_options_bad_input(capsys):
    assert main(["bench", "suite", "reach-avoid", "--faults", "heat=3"]) == 2
    assert "--faults: unknown fault 'heat'" in capsys.readouterr().err
    assert main(["bench", "suite", "reach-avoid", "--sweep-fault", "heat"]) == 2
    assert "valid: noise, latency, drop, speed, blind" in capsys.readouterr().err
    assert main(["bench", "suite", "traps", "--obstacle-speed", "1"]) == 2
    assert "only the reach-avoid suite" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_suite_with_faults_prints_clean_json(capsys):
    args = ["bench", "suite", "reach-avoid", "--n", "2", "--workers", "1", "--faults", "default", "--json"]
    assert main([*args, "--actuation", "position"]) == 0
    out = capsys.readouterr().out
    numbers = json.loads(out)  # the whole of stdout is one JSON document
    assert numbers["faults"] == "noise=0.002,latency=2,drop=0.1,blind" and numbers["actuation"] == "position"
    assert numbers["runs"] == 2 and numbers["collisions"] == 0 and numbers["joint_limit_violations"] == 0
    assert 0 < numbers["max_velocity_ratio"] <= 1.0


@pytest.mark.slow
def test_bench_suite_sweep_fault_json(capsys):
    args = [
        "bench",
        "suite",
        "reach-avoid",
        "--n",
        "2",
        "--workers",
        "1",
        "--sweep-fault",
        "latency",
        "--json",
    ]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["fault"] == "latency" and report["baseline"]["runs"] == 2
    assert report["levels"] and all("breaks" in row for row in report["levels"])
    # the controller compares late samples with its past, so latency up to its max age (50 ticks) is
    # harmless; beyond it every sample is stale and the arm is braked: the suite breaks at the next level
    assert report["breaking_level"] == 100
