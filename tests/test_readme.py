"""The README stays true: its custom leaf runs in closed loop, and CI runs its test command."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import rmp

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def code_block_after(marker: str) -> str:
    match = re.search(re.escape(marker) + r"\s*```python\n(.*?)```", README, re.S)
    assert match, f"no python block after {marker!r} in README.md"
    return match.group(1)


def test_custom_leaf_keeps_the_tool_above_the_table(panda):
    namespace: dict = {}
    exec(compile(code_block_after("<!-- custom-leaf -->"), "README.md", "exec"), namespace)
    AboveTable = namespace["AboveTable"]
    height, below = 0.1, [0.5, 0.0, 0.02]  # the target lies under the table top

    def lowest_tool_height(extra):
        flow = rmp.Flow(
            panda,
            leaves=[
                rmp.leaves.Target(panda.ee_frame, below),
                rmp.leaves.JointLimits(),
                rmp.leaves.Damping(),
                *extra,
            ],
        )
        q, v, lowest = panda.home.copy(), np.zeros(panda.nv), np.inf
        for _ in range(2500):
            qdd = flow.step(q, v)
            v += qdd * 0.001
            q += v * 0.001
            lowest = min(lowest, float(flow.leaves[0].last.task.x[0, 2]))
        return lowest

    assert lowest_tool_height([]) < 0.03  # without the leaf the tool goes down to the target
    assert lowest_tool_height([AboveTable(panda.ee_frame, height=height)]) > height


def test_ci_runs_the_readme_test_command():
    commands = re.findall(r"```bash\n(.*?)\n```", README, re.S)
    test_command = next(c for c in commands if "pytest" in c)
    assert test_command in (ROOT / ".ci" / "run").read_text()


def test_python_examples_run():
    namespace: dict = {}
    block = re.search(r"## Use it from Python\s*```python\n(.*?)```", README, re.S).group(1)
    exec(compile(block, "README.md", "exec"), namespace)
    block = re.search(r"### Stochastic leaves.*?```python\n(.*?)```", README, re.S).group(1)
    exec(compile(block, "README.md", "exec"), namespace)
    flow, robot = namespace["flow"], namespace["robot"]
    assert flow.step(robot.home, 0 * robot.home).shape == (robot.nv,)


def test_tree_example_keeps_the_tool_above_the_tilted_table(capsys):
    namespace: dict = {}
    exec(compile(code_block_after("<!-- tree-example -->"), "README.md", "exec"), namespace)
    printed = capsys.readouterr().out
    assert "└─ tool_height (node, 1-D)" in printed and "   └─ above_table" in printed
    shown = re.search(r"shows the tree.*?```\n(.*?)```", README, re.S).group(1).splitlines()
    labels = [line[:32].rstrip() for line in printed.splitlines()[:-1]]
    assert labels == [line[:32].rstrip() for line in shown[:-1]]  # the README shows what the code prints
    flow, robot, height = namespace["flow"], namespace["robot"], namespace["height"]
    q, v, lowest = robot.home.copy(), np.zeros(robot.nv), np.inf
    for _ in range(2000):
        qdd = flow.step(q, v)
        v += qdd * 0.001
        q += v * 0.001
        lowest = min(lowest, float(height.last.x[0, 0]))
    tool = flow.leaves[0].last.task.x[0]
    assert lowest > 0.01  # above the table all along, though the target lies under it
    assert height.last.x[0, 0] == pytest.approx(namespace["normal"] @ (tool - namespace["corner"]), abs=1e-12)
