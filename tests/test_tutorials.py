"""The documentation stays true: every code block of every page under ``docs/`` runs, in order, here.

``tests/docs/pages.py`` says how each kind of block runs. This file runs every page (one test each) and
checks what the text around the blocks says they do (the tool stays above the table, the arm reaches
the target, ...), and keeps the tree tutorial's named examples under test as before.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from tests.docs import pages

ROOT = Path(__file__).resolve().parents[1]
TREE = (ROOT / "docs" / "tutorials" / "tree.md").read_text()
PAGES = pages.pages()
RUN = [p for p in PAGES if any(b.lang not in pages.OUTPUT and b.no_run is None for b in pages.blocks(p))]


def named(text: str) -> dict[str, str]:
    """Every ``python`` block after a ``<!-- name -->`` marker, by name."""
    return dict(re.findall(r"<!-- ([\w-]+) -->\s*```python\n(.*?)```", text, re.S))


def test_every_block_of_every_page_runs_or_says_why_not():
    found = [block for page in PAGES for block in pages.blocks(page)]
    assert [p for block in found for p in pages.problems(block)] == []
    runnable = [b for b in found if b.lang not in pages.OUTPUT]
    skipped = [b for b in runnable if b.no_run is not None]
    assert len(runnable) > 50 and len(skipped) <= 6, [b.where for b in skipped]
    assert {"tutorials/tree.md", "tutorials/custom-leaf.md", "tutorials/ray.md"} <= {b.page for b in found}


def test_the_set_up_commands_are_the_readme_s_and_ci_runs_the_test_command():
    readme = (ROOT / "README.md").read_text()
    shown = [b.body.strip() for b in pages.blocks(pages.DOCS / "getting-started.md") if b.lang == "bash"]
    commands = re.findall(r"```bash\n(.*?)\n```", readme, re.S)[:2]
    assert commands == shown[:2]
    assert "pip install -e ." in commands[0] and "rmp run box_reach" in commands[0]
    assert commands[1] in (ROOT / ".ci" / "run").read_text()  # CI runs the test command, exactly


@pytest.mark.parametrize(
    "page",
    [
        pytest.param(
            p, marks=[pytest.mark.slow] if pages.is_slow(p) else [], id=str(p.relative_to(pages.DOCS))
        )
        for p in RUN
    ],
)
def test_page_runs(page, tmp_path, capsys):
    namespace, ran = pages.run_page(page, tmp_path)
    assert ran == sum(b.lang not in pages.OUTPUT and b.no_run is None for b in pages.blocks(page)) > 0
    check = CHECKS.get(str(page.relative_to(pages.DOCS)))
    if check is not None:
        check(namespace, tmp_path, capsys.readouterr().out)


def check_custom_leaf(ns, folder, out):
    assert ns["lowest"]["without"] < 0.03 < 0.1 < ns["lowest"]["with"]  # the leaf keeps the tool up


def check_tree(ns, folder, out):
    assert "└─ tool_height (node, 1-D)" in out
    assert 0.01 < float(ns["height"].last.x[0, 0]) < 0.05  # "about 3 cm" above the tilted top
    assert out.rstrip().endswith(": ok)")  # the node check passes


def check_robot_loop(ns, folder, out):
    assert ns["error"] < 0.01  # the driver loop took the position-controlled arm to the target
    assert ns["cmd"].status == "invalid" and np.isfinite(ns["cmd"].q).all()  # a NaN sample brakes


def check_suites(ns, folder, out):
    assert (folder / "results.parquet").exists() and "panda" in out


CHECKS = {
    "tutorials/custom-leaf.md": check_custom_leaf,
    "tutorials/tree.md": check_tree,
    "tutorials/robot-loop.md": check_robot_loop,
    "tutorials/suites.md": check_suites,
}


def test_each_tree_example_is_under_25_lines():
    for name in ("tree-table", "tree-pole"):
        assert len(named(TREE)[name].splitlines()) < 25


def test_angle_around_a_pole_drives_a_circle(capsys):
    namespace: dict = {}
    exec(compile(named(TREE)["tree-pole"], "tree.md:tree-pole", "exec"), namespace)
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
    exec(compile(named(TREE)["tree-check"], "tree.md:tree-check", "exec"), namespace)
    out = capsys.readouterr().out
    assert out.startswith("NodeCheck('angle'") and out.rstrip().endswith(": ok)")
    assert "NodeCheck('angle', 1 task(s): J " in TREE  # the tutorial shows what it prints


def resolves(dotted: str) -> bool:
    """Whether ``dotted`` (``rmp.leaves.Target``, ``scenarios.schema_world``) names a module or attribute."""
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        try:
            for name in parts[i:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


def test_every_api_name_the_pages_mention_exists():
    import scenarios.suite  # noqa: F401  (imported as the program imports it, before its helpers)

    text = "\n".join(p.read_text() for p in PAGES) + (ROOT / "README.md").read_text()
    names = set(re.findall(r"`((?:rmp|robots|scenarios|viz)(?:\.[A-Za-z_]\w*)+)", text))
    assert len(names) > 30
    assert [name for name in sorted(names) if not resolves(name)] == []
