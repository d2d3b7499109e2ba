import re

import numpy as np
import pytest
from PIL import Image

pytest.importorskip("scenarios.runner")

from scenarios.cli import main  # noqa: E402
from tests.viz.test_record import decoded_commands  # noqa: E402


def test_rmp_run_records_and_snapshots(tmp_path):
    page, picture = tmp_path / "run.html", tmp_path / "run.png"
    # A 0.3 s run does not reach the target; the files are written all the same.
    main(["run", "box_reach", "--duration", "0.3", "--record", str(page), "--snapshot", str(picture)])
    html = page.read_text(encoding="utf-8")
    animation = decoded_commands(html)[-1]
    assert animation["type"] == "set_animation" and animation["animations"]
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, flags=re.IGNORECASE)
    assert picture.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.html", "run.png"]


def test_rmp_run_viz_goes_headless_when_no_server_starts(tmp_path, capsys, monkeypatch):
    # An unusable interpreter for the server child: the server cannot start, the run goes on.
    monkeypatch.setattr("viz.server.sys.executable", str(tmp_path / "no-python"))
    main(["run", "box_reach", "--duration", "0.1", "--viz"])
    err = capsys.readouterr().err
    assert len([line for line in err.splitlines() if "viz" in line.lower() or "meshcat" in line.lower()]) == 1


def test_rmp_run_snapshot_options(tmp_path, capsys):
    picture = tmp_path / "run.png"
    base = ["run", "box_reach", "--duration", "0.3", "--snapshot", str(picture)]
    for bad in (["--ghosts", "13"], ["--ghosts", "-1"]):
        assert main([*base, *bad]) == 2
        assert "--ghosts" in capsys.readouterr().err
    for flag in (["--ghosts", "2"], ["--no-trace"]):
        assert main(["run", "box_reach", "--duration", "0.3", *flag]) == 2
        assert "only applies with --snapshot" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # bad input writes nothing
    main([*base, "--no-trace", "--ghosts", "0"])
    bare = np.asarray(Image.open(picture).convert("RGB")).astype(int)
    main(base)  # the defaults: trace and three ghosts
    shown = np.asarray(Image.open(picture).convert("RGB")).astype(int)
    assert "warning" not in capsys.readouterr().err
    changed = np.abs(shown - bare).max(axis=2) > 25
    purple = (shown[..., 0] > shown[..., 1] + 60) & (shown[..., 2] > shown[..., 1] + 60)
    assert changed.sum() > 2000 and (purple & changed).sum() > 30
