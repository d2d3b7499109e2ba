"""The reach-avoid suite on every built-in arm: seeded n = 20 per arm, all arms in one process pool."""

import numpy as np
import pytest

from scenarios.obstacles import build_primitive, point_distance
from scenarios.robot_source import load_robot
from scenarios.suite import (
    aggregate,
    duration_scale,
    generate,
    horizontal_reach,
    run_suite,
    workspace_scale,
)
from scenarios.validate import problems
from tests.conftest import ALL_ROBOTS

N = 20


@pytest.fixture(scope="module")
def suite_rows():
    """Metrics of the first N reach-avoid scenarios (seed 0) of every arm, keyed by arm."""
    jobs = [scenario for name in ALL_ROBOTS for scenario in generate("reach-avoid", N, seed=0, robot=name)]
    rows = run_suite(jobs, workers=2, progress=False)
    return {
        name: [row for row, job in zip(rows, jobs, strict=True) if job.robot == name] for name in ALL_ROBOTS
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_reach_avoid_is_collision_free_on_every_arm(suite_rows, name):
    numbers = aggregate(suite_rows[name])
    assert numbers["runs"] == N
    assert numbers["collision_rate"] == 0.0
    assert numbers["min_clearance_m"] > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_reach_avoid_succeeds_on_every_arm(suite_rows, name):
    rows = suite_rows[name]
    failed = [row["name"] for row in rows if not row["success"]]
    assert aggregate(rows)["success_rate"] >= 0.95, failed


def test_slow_arms_get_longer_runs():
    assert duration_scale("panda") == duration_scale("ur5") == 1.0
    assert duration_scale("kinova") == pytest.approx(2.0 / np.median(load_robot("kinova").v_max))
    assert generate("reach-avoid", 1, seed=0, robot="kinova")[0].duration_s > 10.0
    assert generate("reach-avoid", 1, seed=0, robot="panda")[0].duration_s == 4.0


def test_workspace_scale_follows_the_reach():
    assert workspace_scale("panda") == workspace_scale("ur10") == 1.0
    assert 0.3 < workspace_scale("so100") < workspace_scale("ur3") < 1.0
    np.testing.assert_allclose(workspace_scale("so100"), horizontal_reach("so100") / 0.75)


@pytest.mark.parametrize("name", ["so100", "ur3"])
def test_small_arms_get_a_scaled_shell(name):
    scale = workspace_scale(name)
    for scenario in generate("reach-avoid", 6, seed=2, robot=name):
        target = np.array(scenario.targets[0].position)
        radial = float(np.hypot(*target[:2]))
        assert 0.35 * scale - 1e-4 <= radial <= 0.7 * scale + 1e-4
        assert 0.12 * scale - 1e-4 <= target[2] <= 0.7 * scale + 1e-4
        for spec in scenario.obstacles:
            assert point_distance(build_primitive(spec), target) >= 0.12 * scale - 1e-4


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_generated_scenarios_pass_validation_on_every_arm(name):
    """In particular the reach check, which must hold for arms whose shoulder is off the base axis."""
    for scenario in generate("reach-avoid", 5, seed=1, robot=name):
        assert problems(scenario) == []
