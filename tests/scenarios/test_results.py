"""Sweeps as Parquet tables: the printed numbers come from the rows, reruns skip, a kill -9 loses nothing."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from scenarios.cli import main
from scenarios.executors import LocalExecutor
from scenarios.jobs import Job, make_jobs
from scenarios.metrics import METRIC_KEYS
from scenarios.results import TIMING_COLUMNS, ResultStore, schema
from scenarios.suite import generate
from scenarios.sweep import sweep

ROOT = Path(__file__).resolve().parents[2]


def test_rows_equal_the_printed_summary_and_a_rerun_skips(tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    duckdb = pytest.importorskip("duckdb")  # pandas, duckdb and polars all read the table as it is
    out = tmp_path / "results.parquet"
    argv = ["bench", "suite", "reach-avoid", "--workers", "2", "--out", str(out), "--json"]
    assert main([*argv, "--n", "3"]) == 0
    capsys.readouterr()
    assert main([*argv, "--n", "5"]) == 0  # the first 3 are already there
    printed = json.loads(capsys.readouterr().out)
    frame = pd.read_parquet(out)
    assert len(frame) == 5 and sorted(frame["index"]) == [0, 1, 2, 3, 4]
    assert set(METRIC_KEYS) <= set(frame.columns)
    assert {"scenario", "suite", "seed", "robot", "resolver", "method", "wall_s", "toml"} <= set(
        frame.columns
    )
    assert printed["runs"] == len(frame)
    assert printed["success_rate"] == pytest.approx(frame["success"].mean())
    assert printed["collision_rate"] == pytest.approx((frame["collisions"] > 0).mean())
    reached = frame[frame["success"]]["time_to_target_s"]
    assert printed["median_time_to_target_s"] == pytest.approx(reached.median())
    assert printed["min_clearance_m"] == pytest.approx(frame["min_clearance_m"].min())
    assert printed["median_control_step_us"] == pytest.approx(frame["control_step_us_median"].median())
    assert printed["median_real_time_factor"] == pytest.approx(frame["real_time_factor"].median())
    ((count, successes),) = duckdb.sql(f"select count(*), sum(success::int) from '{out}'").fetchall()
    assert (count, successes) == (5, int(frame["success"].sum()))
    polars = pytest.importorskip("polars").read_parquet(out)
    assert polars.height == 5 and int(polars["success"].sum()) == int(frame["success"].sum())
    assert sorted(polars["run_id"].to_list()) == sorted(frame["run_id"])
    assert not (tmp_path / "results.parquet.parts").exists()  # consolidated and cleaned up


def test_rerun_prints_what_was_already_there(tmp_path, capsys):
    out = tmp_path / "r.parquet"
    argv = ["bench", "suite", "reach-avoid", "--n", "2", "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    before = pq.read_table(out)
    capsys.readouterr()
    assert main(argv) == 0
    assert "(0 ran now, 2 already there)" in capsys.readouterr().out
    assert pq.read_table(out).equals(before)
    defaults = tmp_path / "defaults.yaml"
    assert main(["config", "dump", "--out", str(defaults)]) == 0
    assert main([*argv, "--config", str(defaults)]) == 0  # other scenario texts: other runs, same numbers
    assert "(2 ran now, 0 already there)" in capsys.readouterr().out
    rows = pq.read_table(out).to_pylist()
    configured = [r for r in rows if "[leaves.target_rmp]" in r["toml"]]
    assert len(rows) == 4 and len(configured) == 2
    plain = {r["index"]: r for r in rows if r not in configured}
    for row in configured:
        same = {k for k in METRIC_KEYS if k not in TIMING_COLUMNS}
        assert {k: row[k] for k in same} == {k: plain[row["index"]][k] for k in same}


def test_a_row_holds_the_scenario_that_ran(tmp_path):
    from scenarios.schema import load_scenario

    scenario = generate("reach-avoid", 1, 3, "panda")[0]
    store = ResultStore(tmp_path / "r.parquet").open()
    try:
        (row,), _ = sweep(make_jobs([scenario], "reach-avoid", 3), LocalExecutor(1), store, progress=False)
    finally:
        store.close()
    path = tmp_path / "again.toml"
    path.write_text(row["toml"])
    loaded = load_scenario(str(path), check_robot=False)
    assert loaded.source_dir == str(tmp_path)  # where the text was read from, not part of the text
    assert loaded.model_copy(update={"source_dir": ""}) == scenario
    assert (row["scenario"], row["seed"], row["robot"], row["method"]) == (
        scenario.name,
        3,
        "panda",
        "deterministic",
    )


def test_bad_out_is_named_and_left_alone(tmp_path, capsys):
    bad = tmp_path / "notes.parquet"
    bad.write_text("not parquet")
    assert main(["bench", "suite", "reach-avoid", "--n", "1", "--out", str(bad)]) == 2
    assert "not a readable Parquet file" in capsys.readouterr().err
    assert bad.read_text() == "not parquet"
    assert (
        main(["bench", "suite", "reach-avoid", "--n", "1", "--out", str(tmp_path / "no" / "r.parquet")]) == 2
    )


def test_journal_fragments_are_read_and_duplicates_kept_once(tmp_path):
    scenario = generate("reach-avoid", 1, 0, "panda")[0]
    job = Job.of(scenario, "reach-avoid", 0, 0)
    row = {name: None for name in schema().names}
    row.update(run_id=job.run_id, scenario=scenario.name, suite="reach-avoid", seed=0, index=0, robot="panda")
    row.update(resolver="deterministic", method="deterministic", success=True, collisions=0)
    row.update(joint_limit_violations=0, wall_s=1.0, toml=job.toml)
    store = ResultStore(tmp_path / "r.parquet").open()
    store.append([row])
    store.consolidate()
    store.append([row])  # as if killed between rewriting the table and deleting the fragment
    assert len(list(store.parts.glob("part-*.parquet"))) == 1
    assert store.done() == {job.run_id} and len(store.rows()) == 1
    store.close()
    assert pq.read_table(tmp_path / "r.parquet").num_rows == 1


def test_a_second_sweep_on_the_same_table_is_refused(tmp_path):
    from scenarios.results import ResultsError

    first = ResultStore(tmp_path / "r.parquet").open()
    with pytest.raises(ResultsError, match="another sweep"):
        ResultStore(tmp_path / "r.parquet").open()
    first.close()


@pytest.mark.slow
@pytest.mark.parametrize("how", ["kill -9", "ctrl-c"])
def test_resume_after_kill_9_or_ctrl_c_runs_each_scenario_exactly_once(how, tmp_path, capsys):
    n, out = 14, tmp_path / "results.parquet"
    argv = ["bench", "suite", "reach-avoid", "--n", str(n), "--workers", "2", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen(
        [sys.executable, "-m", "scenarios", *argv],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    parts = tmp_path / "results.parquet.parts"
    deadline = time.monotonic() + 180
    try:
        while time.monotonic() < deadline and process.poll() is None:
            if len(list(parts.glob("part-*.parquet"))) >= 3 or out.exists():
                break
            time.sleep(0.02)
        assert process.poll() is None, "the sweep ended before it could be killed"
        if how == "kill -9":
            os.kill(process.pid, signal.SIGKILL)
            assert process.wait() == -signal.SIGKILL
        else:  # Ctrl-C: SIGINT to the whole foreground group, pool workers included
            os.killpg(process.pid, signal.SIGINT)
            assert process.wait(timeout=60) == 130
            assert not parts.exists()  # it consolidated on the way out
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)  # its pool workers too
        except ProcessLookupError:
            pass
    store = ResultStore(out)
    before = {row["run_id"]: row for row in store.rows()}
    assert 0 < len(before) < n
    capsys.readouterr()
    assert main(argv) == 0
    assert f"{n - len(before)} ran now, {len(before)} already there" in capsys.readouterr().out
    table = pq.read_table(out).to_pylist()
    names = sorted(row["scenario"] for row in table)
    assert names == sorted(f"reach-avoid-0-{i}" for i in range(n))
    for row in table:
        if row["run_id"] in before:  # kept from before the kill, not run again
            assert row["wall_s"] == before[row["run_id"]]["wall_s"]
    assert not parts.exists()


def test_without_ray_the_executor_exits_2_and_says_how_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed
    out = tmp_path / "r.parquet"
    assert main(["bench", "suite", "reach-avoid", "--n", "1", "--executor", "ray", "--out", str(out)]) == 2
    assert 'pip install -e ".[ray]"' in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "r.parquet.parts").exists()
