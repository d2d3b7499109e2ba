"""The clutter suite: tabletops, shelves and bins for any arm, generated without reference to a method."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.build import build_flow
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
    assert generate("clutter", 1, seed=10, robot=arm)[0].model_dump() != a[0].model_dump()
    assert generate("clutter", 3, seed=9, robot=arm)[0].model_dump() == a[0].model_dump()


def test_clutter_of_an_arm_loaded_by_path_is_that_of_the_same_arm_by_name():
    from tests.scenarios.test_traps import ur5_by_path

    by_path, by_name = generate("clutter", 3, seed=9, robot=ur5_by_path()), generate("clutter", 3, 9, "ur5")
    fields = {"name", "robot", "description"}
    for i, (a, b) in enumerate(zip(by_path, by_name, strict=True)):
        assert a.name == f"clutter-ur5_robot-9-{i}" and ur5_by_path().urdf in a.description
        assert a.model_dump(exclude=fields) == b.model_dump(exclude=fields)
