"""The tutorials stay true: every Python block of ``docs/tutorials`` runs, and does what the text says."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TREE = (ROOT / "docs" / "tutorials" / "tree.md").read_text()


def blocks(text: str) -> dict[str, str]:
    """Every ``python`` block after a ``<!-- name -->`` marker, by name."""
    return dict(re.findall(r"<!-- ([\w-]+) -->\s*```python\n(.*?)```", text, re.S))


def test_every_python_block_of_the_tree_tutorial_is_run_here():
    assert TREE.count("```python") == len(blocks(TREE)) == 4


def test_each_example_is_under_25_lines():
    for name in ("tree-table", "tree-pole"):
        assert len(blocks(TREE)[name].splitlines()) < 25


def run(namespace: dict, name: str) -> None:
    exec(compile(blocks(TREE)[name], f"tree.md:{name}", "exec"), namespace)


def test_tilted_table(capsys):
    namespace: dict = {}
    run(namespace, "tree-table")
    assert "└─ tool_height (node, 1-D)" in capsys.readouterr().out
    run(namespace, "tree-run")
    height = float(namespace["height"].last.x[0, 0])
    assert f"height above the table: {height:.3f} m" in capsys.readouterr().out
    assert 0.01 < height < 0.05  # held above the table, near the barrier's margin ("about 3 cm")


def test_angle_around_a_pole_drives_a_circle(capsys):
    namespace: dict = {}
    run(namespace, "tree-pole")
    flow, robot = namespace["flow"], namespace["robot"]
    angle, radius = namespace["angle"], namespace["radius"]
    q, v = robot.home.copy(), np.zeros(robot.nv)
    angles, radii = [], []
    for _ in range(3000):  # the tutorial's loop, 3 s
        qdd = flow.step(q, v)
        v += qdd * 0.001
        q += v * 0.001
        angles.append(float(angle.last.x[0, 0]))
        radii.append(float(radius.last.x[0, 0]))
    swept = np.unwrap(angles)
    assert swept[-1] - swept[0] > 2 * np.pi * 0.6  # "two thirds of the way around" in 3 s
    assert abs((swept[-1] - swept[-1001]) - 1.5) < 0.15  # at omega = 1.5 rad/s once under way
    assert np.all(np.diff(swept[500:]) > 0)  # always turning the same way once started
    assert np.abs(np.array(radii[1000:]) - 0.15).max() < 1e-4  # on the circle to a tenth of a millimetre
    assert flow.leaves[0].map.chain[-1] is namespace["tool"]  # spin <- angle <- offset <- tool
    printed = str(flow.evaluate(q, v))
    for row in ("└─ offset (node, 2-D)", "├─ angle (node, 1-D)", "│  └─ spin", "└─ on_circle"):
        assert row in printed
    capsys.readouterr()
    run(namespace, "tree-check")
    out = capsys.readouterr().out
    assert out.startswith("NodeCheck('angle'") and out.rstrip().endswith(": ok)")
    assert "NodeCheck('angle', 1 task(s): J " in TREE  # the tutorial shows what it prints
