"""Scenario runs through the controller: settling, position actuation, the exact torque loop it matches."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.actuation import PositionSimulator, servo_gains
from scenarios.build import build_flow
from scenarios.catalog import builtin_names
from scenarios.runner import run_scenario
from scenarios.schema import load_scenario
from scenarios.sim import Simulator, control_steps

SCENARIOS = [load_scenario(name, check_robot=False) for name in builtin_names()]
RUNNABLE = [s.name for s in SCENARIOS if s.expect == "success"]


def within(result) -> np.ndarray:
    return result.series["position_error"] <= result.scenario.tolerance.position_m


def test_a_run_that_reaches_and_holds_ends_early():
    scenario = load_scenario("free_reach")
    result = run_scenario(scenario)
    m, t = result.metrics, result.series["t"]
    assert m["success"]
    assert t[-1] < scenario.duration_s - 1.0  # ended well before the duration
    assert m["final_position_error_m"] < scenario.tolerance.position_m
    assert m["final_position_error_m"] == pytest.approx(result.series["position_error"][-1])
    # the time to target is the first arrival; the run then held for hold_s (and not a tick more)
    first = int(np.argmax(within(result)))
    assert m["time_to_target_s"] == pytest.approx(t[first])
    assert within(result)[first:].all()
    assert t[-1] - t[first] == pytest.approx(scenario.hold_s, abs=1.5 * scenario.control_dt_s)


def test_a_run_that_overshoots_restarts_the_hold():
    """A weakly damped target leaf passes through the tolerance and leaves it: the hold starts again."""
    scenario = load_scenario("free_reach").model_copy(
        update={"leaves": {"target_rmp": {"accel_d_gain": 5.0}}}
    )
    result = run_scenario(scenario)
    inside, t = within(result), result.series["t"]
    first = int(np.argmax(inside))
    assert not inside[first:].all()  # it left the tolerance after the first arrival
    last_entry = int(np.flatnonzero(~inside)[-1]) + 1
    assert result.metrics["success"]
    assert result.metrics["time_to_target_s"] == pytest.approx(t[first])  # still the first arrival
    assert t[-1] - t[last_entry] == pytest.approx(scenario.hold_s, abs=1.5 * scenario.control_dt_s)
    assert t[-1] - t[first] > scenario.hold_s + 0.05  # so the early arrival did not end the run
    assert result.metrics["final_position_error_m"] < scenario.tolerance.position_m


def test_a_run_that_never_holds_goes_to_the_end():
    scenario = load_scenario("free_reach").model_copy(update={"hold_s": 10.0, "duration_s": 1.0})
    result = run_scenario(scenario)
    assert result.series["t"][-1] == pytest.approx(1.0)
    assert not result.metrics["success"]  # reached, but not held for hold_s
    assert result.metrics["time_to_target_s"] is None
    assert result.metrics["final_position_error_m"] < scenario.tolerance.position_m


def direct_torque_loop(scenario, steps):
    """Today's loop without the controller: ``sim.step(flow.step(q, v))`` on the true state."""
    setup = build_flow(scenario)
    sim = Simulator(
        setup.robot, setup.obstacles, physics_dt=scenario.physics_dt_s, control_dt=scenario.control_dt_s
    )
    sim.reset(setup.q0)
    positions = []
    for _ in range(steps):
        sim.step(setup.flow.step(sim.q, sim.v))
        positions.append(sim.ee_pose()[0])
    return np.array(positions)


@pytest.mark.parametrize("name", ["box_reach", "ur5_reach_avoid"])
def test_position_controlled_arm_tracks_the_flows_closed_loop(name):
    """The servos tracking the controller's targets follow the flow's exact closed loop to the tolerance."""
    scenario = load_scenario(name)
    torque = run_scenario(scenario)
    position = run_scenario(scenario, actuation="position")
    assert torque.metrics["success"] and position.metrics["success"]
    tolerance = scenario.tolerance.position_m
    assert position.metrics["final_position_error_m"] < tolerance
    steps = min(len(torque.series["t"]), len(position.series["t"]))
    reference = direct_torque_loop(scenario, steps)
    # the torque run through the controller is the flow's own closed loop (to round-off)
    np.testing.assert_allclose(torque.series["ee_position"][:steps], reference, atol=1e-6)
    # the position-controlled arm moves along the same path, within the tolerance of it all the way
    path = position.series["ee_position"]
    deviation = np.linalg.norm(path[:, None, :] - reference[None, :, :], axis=2).min(axis=1)
    assert deviation.max() < tolerance, deviation.max()
    # and arrives at about the same time (within 50 ms)
    lag = position.metrics["time_to_target_s"] - torque.metrics["time_to_target_s"]
    assert abs(lag) < 0.05, lag
    assert position.metrics["max_velocity_ratio"] <= 1.0


@pytest.mark.parametrize("robot_name", ["panda", "xarm7"])
def test_servo_gains_scale_with_inertia(robot_name):
    from tests.conftest import load_robot

    robot = load_robot(robot_name)
    sim = PositionSimulator(robot)
    kp, kv = sim.kp, sim.kv
    assert np.all(kp > 0) and np.all(kv > 0)
    w = 2 * np.pi * 20.0
    np.testing.assert_allclose(kp / kv, w / 2.0)  # critically damped at 20 Hz
    np.testing.assert_allclose(kp, servo_gains(sim.model, robot.home)[0])
    # the servos hold a configuration against gravity: after 1 s at rest it has not sagged
    for _ in range(control_steps(1.0, sim.control_dt)):
        sim.step_targets(robot.home, np.zeros(robot.nv))
    assert np.abs(sim.q - robot.home).max() < 1e-6
    with pytest.raises(Exception, match="step_targets"):
        sim.step(np.zeros(robot.nv))


@pytest.mark.slow
@pytest.mark.parametrize("name", RUNNABLE)
def test_every_builtin_scenario_succeeds_position_controlled(name):
    result = run_scenario(load_scenario(name), actuation="position")
    m = result.metrics
    assert result.error is None
    assert m["success"], m
    assert m["collisions"] == 0 and m["joint_limit_violations"] == 0, m
    assert m["max_velocity_ratio"] <= 1.0, m
    assert result.extra["statuses"]["ok"] == len(result.series["t"])


def test_rmp_run_takes_the_actuation(capsys):
    import json

    from scenarios.cli import main

    assert main(["run", "free_reach", "--actuation", "position", "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["success"] and metrics["max_velocity_ratio"] <= 1.0
    assert main(["run", "free_reach", "--actuation", "velocity"]) == 2
    assert "invalid choice: 'velocity'" in capsys.readouterr().err
