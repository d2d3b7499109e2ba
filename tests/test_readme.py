"""The README stays true: its code runs, its commands are the documented ones, its numbers and links hold."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_the_python_example_runs(capsys):
    block = re.search(r"## Use it from Python\s*```python\n(.*?)```", README, re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["qdd"].shape == (namespace["robot"].nv,)
    assert "target_rmp" in capsys.readouterr().out
    assert len(block.splitlines()) <= 12  # "a few lines of code"


def test_ci_runs_the_readme_test_command():
    commands = re.findall(r"```bash\n(.*?)\n```", README, re.S)
    test_command = next(c for c in commands if "pytest" in c)
    assert test_command in (ROOT / ".ci" / "run").read_text()


def test_the_speed_table_is_the_speed_page_s():
    table = re.search(r"## Speed.*?(\| flow .*?)\n\n", README, re.S).group(1)
    assert table in (ROOT / "docs" / "speed.md").read_text()


def test_every_link_of_the_readme_points_at_a_file():
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    assert len(links) > 10
    for link in links:
        assert (ROOT / link).is_file(), link
