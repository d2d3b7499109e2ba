"""What the soak found: limits under faults (held commands, sensor noise) on seeded reach-avoid runs."""

from __future__ import annotations

import numpy as np
import pytest

import rmp
from scenarios.build import build_flow, constrained_defaults
from scenarios.fault_sweep import with_conditions
from scenarios.faults import Faults, parse_faults
from scenarios.robot_source import load_robot
from scenarios.runner import run_scenario
from scenarios.suite import generate


def test_constrained_defaults_follow_the_period_and_the_faults():
    scenario = generate("reach-avoid", 1, seed=0)[0]
    assert constrained_defaults(scenario) == {
        "dt": scenario.control_dt_s,
        "margin": 0.0,
        "velocity_margin": 0.0,
        "brake_mps2": 10.0,
    }
    faulty = with_conditions([scenario], faults=parse_faults("default"))[0]
    defaults = constrained_defaults(faulty)
    assert defaults["dt"] == pytest.approx(7 * scenario.control_dt_s)  # 0.1^6 = 1e-6: six held ticks
    assert defaults["margin"] == pytest.approx(0.006)
    assert defaults["velocity_margin"] == pytest.approx(3.0 * faulty.faults.noise_radps)
    slow = scenario.model_copy(update={"control_dt_s": 0.002, "physics_dt_s": 0.001})
    assert constrained_defaults(slow)["dt"] == 0.002
    solver = build_flow(with_conditions([scenario], faults=Faults(drop=0.5))[0], resolver="constrained")
    assert solver.flow.resolver.dt == pytest.approx(0.001 * (1 + 19))  # 0.5^19 >= 1e-6 > 0.5^20
    mine = scenario.model_copy(update={"resolver_params": {"dt": 0.003}})
    assert build_flow(mine, resolver="constrained").flow.resolver.dt == 0.003  # the scenario's own wins


@pytest.mark.parametrize("name", ["ur10", "so100"])
def test_the_margin_keeps_the_bounds_inside_the_limits(name):
    robot = load_robot(name)
    plain, kept = rmp.Constrained(dt=0.001), rmp.Constrained(dt=0.001, margin=0.01)
    plain.bind(robot)
    kept.bind(robot)
    q = robot.q_max - 0.005  # 5 mrad short of every upper limit, at rest
    v = np.zeros(robot.nv)
    assert np.all(plain.bounds(q, v)[1] > 0.0)  # may still move toward the limit
    assert np.all(kept.bounds(q, v)[1] <= 0.0)  # already inside the margin: may only move away
    with pytest.raises(rmp.errors.InvalidGain, match="margin"):
        rmp.Constrained(margin=-1.0)
    slow = rmp.Constrained(dt=0.001, velocity_margin=0.01)
    slow.bind(robot)
    fast = robot.v_max - 0.005  # 5 mrad/s under every speed limit, in the middle of the range
    middle = 0.5 * (robot.q_min + robot.q_max)
    assert np.all(plain.bounds(middle, fast)[1] > 0.0)
    assert np.all(slow.bounds(middle, fast)[1] < 0.0)  # already over the kept speed: must slow down
    with pytest.raises(rmp.errors.InvalidGain, match="velocity_margin"):
        rmp.Constrained(velocity_margin=float("nan"))


def _suite_run(robot: str, index: int):
    scenario = generate("reach-avoid", index + 1, seed=0, robot=robot)[index]
    scenario = with_conditions([scenario], faults=parse_faults("default"))[0]
    return run_scenario(scenario, resolver="constrained").metrics


@pytest.mark.slow
def test_held_commands_and_noise_keep_the_ur10_inside_its_limits():
    """Two soak runs that broke before: wrist 2 past -2 pi (draw 94) and a joint 3e-5 over its speed (17)."""
    limits = _suite_run("ur10", 94)
    assert limits["joint_limit_violations"] == 0 and limits["collisions"] == 0
    speed = _suite_run("ur10", 17)
    assert speed["max_velocity_ratio"] <= 1.0 and speed["collisions"] == 0
