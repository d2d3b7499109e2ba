"""Applying an RMPflow configuration to scenarios: it reaches the flow, and our defaults change nothing."""

import dataclasses

import numpy as np
import pytest

import robots
from rmp import config
from scenarios.build import build_flow
from scenarios.results import TIMING_COLUMNS
from scenarios.rmpflow_config import with_config
from scenarios.runner import run_scenario
from scenarios.suite import generate
from tests.rmp.config.test_config import LULA


def _metrics(scenario):
    metrics = run_scenario(scenario).metrics
    return {k: v for k, v in metrics.items() if k not in TIMING_COLUMNS}


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_a_config_sets_the_flow_and_the_defaults_change_nothing(robot):
    scenario = generate("reach-avoid", 1, 0, robot)[0]
    model = robots.load(robot)
    plain = _metrics(scenario)
    assert _metrics(with_config(scenario, config.defaults(model))) == plain
    loaded = config.loads(LULA, warn=False)
    loaded = dataclasses.replace(loaded, joint_limit_buffers=(0.01,) * model.nq)
    tuned = with_config(scenario, loaded)
    setup = build_flow(tuned)
    target = next(leaf for leaf in setup.flow.leaves if leaf.name == "target_rmp")
    limits = next(leaf for leaf in setup.flow.leaves if leaf.name == "joint_limit_rmp")
    assert target.accel_p_gain == 30.0 and target.accel_d_gain == 85.0
    np.testing.assert_allclose(limits.map.q_min, model.model.lowerPositionLimit + loaded.joint_limit_buffers)
    assert setup.flow.resolver.max_accel == 50.0
    assert _metrics(tuned) != plain
