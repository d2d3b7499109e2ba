"""The ``rmp`` commands end to end: list, run (--json, --out, --plot), Ctrl-C, help."""

import json

import numpy as np
import pytest

import robots
from scenarios.catalog import builtin_names
from scenarios.cli import main
from scenarios.metrics import METRIC_KEYS
from scenarios.validate import resolver_names
from tests.scenarios.conftest import SHORT


def test_list_lists_scenarios_robots_resolvers(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in [*builtin_names(), *robots.names(), *resolver_names()]:
        assert name in out
    assert "[trap]" in out


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["run", "--help"], ["list", "--help"], ["check", "--help"], ["bench", "suite", "--help"]],
)
def test_help_everywhere(argv, capsys):
    assert main(argv) == 0
    assert "usage" in capsys.readouterr().out


def test_json_prints_exactly_the_metric_keys(short, capsys):
    status = main(["run", str(short), "--json"])
    out = capsys.readouterr().out
    metrics = json.loads(out)
    assert list(metrics) == list(METRIC_KEYS)
    assert status == (0 if metrics["success"] else 1)
    assert out.count("\n") == 1


def test_out_files_load_back_and_match_the_summary(short, tmp_path, capsys):
    out = tmp_path / "run"
    status = main(["run", str(short), "--json", "--out", str(out), "--plot"])
    printed = json.loads(capsys.readouterr().out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["metrics"] == printed
    assert summary["scenario"] == "short" and summary["resolver"] == "deterministic"
    series = np.load(out / "series.npz")
    for key in ("t", "q", "v", "qdd", "ee_position", "ee_rotation", "clearance", "position_error"):
        assert key in series
    steps = len(series["t"])
    assert series["q"].shape == (steps, 7) and series["qdd"].shape == (steps, 7)
    assert np.isclose(series["position_error"][-1], printed["final_position_error_m"])
    assert np.isclose(np.min(series["clearance"]), printed["min_clearance_m"] or np.inf)
    assert sorted(p.name for p in out.iterdir()) == [
        "joints.png",
        "series.npz",
        "summary.json",
        "tool_error.png",
    ]
    assert status in (0, 1)


def test_human_summary(short, capsys):
    main(["run", str(short)])
    out = capsys.readouterr().out
    assert out.startswith("short (panda, deterministic, seed 0):")
    assert "clearance" in out and "control step" in out


def test_ctrl_c_writes_what_ran_and_exits_130(short, tmp_path, monkeypatch, capsys):
    import rmp
    from scenarios.runner import WARM_UP_TICKS

    calls = {"n": 0}
    original = rmp.Flow.step

    def interrupted_step(self, q, v):
        calls["n"] += 1
        if calls["n"] > WARM_UP_TICKS + 25:  # the runner's warm-up ticks step too, then 25 control steps
            raise KeyboardInterrupt
        return original(self, q, v)

    monkeypatch.setattr(rmp.Flow, "step", interrupted_step)
    out = tmp_path / "run"
    assert main(["run", str(short), "--out", str(out)]) == 130
    series = np.load(out / "series.npz")
    assert len(series["t"]) == 25
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["metrics"]["success"] is False
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary files left


def test_viz_failure_is_one_warning(short, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "viz.live", None)  # import fails
    monkeypatch.setitem(sys.modules, "viz.snapshot", None)
    status = main(["run", str(short), "--viz", "--snapshot", "x.png", "--json"])
    captured = capsys.readouterr()
    assert status in (0, 1)
    assert len([line for line in captured.err.splitlines() if line.startswith("warning")]) == 2
    assert list(json.loads(captured.out)) == list(METRIC_KEYS)


def test_observers_see_start_update_close(short):
    from scenarios.observer import RunObserver
    from scenarios.runner import run_scenario
    from scenarios.schema import load_scenario

    class Spy:
        def __init__(self):
            self.calls = []

        def start(self, robot, obstacles, targets, duration_s):
            self.calls.append(("start", len(obstacles), len(targets), duration_s))

        def update(self, t, q, obstacles, ee_position, active_target, dominant):
            self.calls.append(("update", t, active_target, dominant))

        def close(self):
            self.calls.append(("close",))

    spy = Spy()
    assert isinstance(spy, RunObserver)
    result = run_scenario(load_scenario(str(short)), duration=0.05, observers=[spy])
    assert spy.calls[0] == ("start", 1, 1, 0.05)
    assert spy.calls[-1] == ("close",)
    updates = [c for c in spy.calls if c[0] == "update"]
    assert len(updates) == len(result.series["t"]) == 50
    assert updates[0][3] is None or isinstance(updates[0][3], str)


def test_viz_record_snapshot_use_the_viz_modules(short, tmp_path, monkeypatch, capsys):
    import sys
    import types

    made = {}

    class Viewer:
        def __init__(self, speed=1.0):
            made["speed"] = speed
            self.updates = 0

        def start(self, robot, obstacles, targets, duration_s):
            made["started"] = True

        def update(self, t, q, obstacles, ee_position, active_target, dominant):
            self.updates += 1

        def close(self):
            made["closed"] = True

    class Recorder(Viewer):
        def __init__(self, path):
            self.updates = 0
            made["record"] = path

    def render_png(robot, q, obstacles, path, width=640, height=480, **marks):
        made["snapshot"] = (q.copy(), path, width, height, len(obstacles))
        made["marks"] = marks

    monkeypatch.setitem(sys.modules, "viz.live", types.SimpleNamespace(LiveViewer=Viewer))
    monkeypatch.setitem(sys.modules, "viz.record", types.SimpleNamespace(HtmlRecorder=Recorder))
    monkeypatch.setitem(sys.modules, "viz.snapshot", types.SimpleNamespace(render_png=render_png))
    snap, rec, out = tmp_path / "s.png", tmp_path / "r.html", tmp_path / "run"
    argv = ["run", str(short), "--viz", "--speed", "2", "--record", str(rec), "--snapshot", str(snap)]
    assert main([*argv, "--at", "0.1", "--out", str(out)]) in (0, 1)
    assert "warning" not in capsys.readouterr().err
    assert made["speed"] == 2.0 and made["record"] == str(rec) and made["closed"]
    q_snap, path, width, height, n_obstacles = made["snapshot"]
    assert (path, width, height, n_obstacles) == (str(snap), 640, 480, 1)
    series = np.load(out / "series.npz")
    index = int(np.argmin(np.abs(series["t"] - 0.1)))
    np.testing.assert_allclose(q_snap, series["q"][index])


def test_control_and_physics_periods_come_from_the_scenario(tmp_path):
    from scenarios.runner import run_scenario
    from scenarios.schema import load_scenario

    path = tmp_path / "slow_control.toml"
    path.write_text(
        SHORT.replace("duration_s = 0.3", "duration_s = 0.1\ncontrol_dt_s = 0.002\nphysics_dt_s = 0.0005")
    )
    result = run_scenario(load_scenario(str(path)))
    np.testing.assert_allclose(np.diff(result.series["t"]), 0.002)
    assert len(result.series["t"]) == 50


def test_seed_and_duration_overrides(short, capsys):
    assert main(["run", str(short), "--duration", "0.02", "--seed", "7"]) == 1  # too short to arrive
    out = capsys.readouterr().out
    assert "seed 7" in out and "FAILED" in out
