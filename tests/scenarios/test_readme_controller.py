"""The README's driver loop runs as written against a position-controlled arm in MuJoCo."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import rmp
from scenarios.actuation import PositionSimulator

README = (Path(__file__).resolve().parents[2] / "README.md").read_text()


class Stop(Exception):
    pass


class Driver:
    """A position-controlled Panda in MuJoCo, read and commanded like a robot driver."""

    def __init__(self, robot, ticks: int):
        self.sim = PositionSimulator(robot)
        self.ticks = ticks

    def read(self):
        if self.ticks == 0:
            raise Stop
        self.ticks -= 1
        return self.sim.q, self.sim.v, self.sim.t

    def send(self, q, v):
        self.sim.step_targets(q, v)


def test_readme_driver_loop_reaches_the_target(panda):
    block = re.search(r"## On a robot.*?```python\n(.*?)```", README, re.S).group(1)
    target = np.array([0.5, 0.2, 0.4])
    flow = rmp.Flow(
        panda,
        leaves=[
            rmp.leaves.Target(panda.ee_frame, target),
            rmp.leaves.JointLimits(),
            rmp.leaves.JointVelocityCap(),
            rmp.leaves.Damping(),
        ],
    )
    driver = Driver(panda, ticks=2000)
    namespace = {"rmp": rmp, "flow": flow, "q_start": panda.home.copy(), "driver": driver}
    with pytest.raises(Stop):
        exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["cmd"].status == "ok"
    assert np.linalg.norm(driver.sim.ee_pose()[0] - target) < 0.01
