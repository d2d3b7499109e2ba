"""The Ray executor on a real local cluster: the same rows as the process pool, retries, and no Ray."""

import functools
import os
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from rmp import config
from scenarios.cli import main
from scenarios.executors import LocalExecutor, RayExecutor, start_local_ray
from scenarios.jobs import make_jobs, run_job
from scenarios.results import TIMING_COLUMNS, ResultStore
from scenarios.suite import generate
from scenarios.sweep import sweep

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def cluster():
    """A two-CPU Ray cluster on the loopback interface, without dashboard, with a small object store."""
    start_local_ray(2, 80, log_to_driver=False, logging_level="warning")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield
    ray.shutdown()


def _table(path: Path) -> list[dict]:
    rows = pq.read_table(path).to_pylist()
    return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in rows]


def _sweep(jobs, executor, path: Path, function=run_job) -> list[dict]:
    store = ResultStore(path).open()
    try:
        sweep(jobs, executor, store, progress=False, function=function)
    finally:
        store.close()
    return _table(path)


def test_ray_and_local_give_identical_rows(cluster, tmp_path):
    jobs = make_jobs(generate("reach-avoid", 2, 5, "panda") + generate("reach-avoid", 1, 5, "ur5"), "mix", 5)
    local = _sweep(jobs, LocalExecutor(2), tmp_path / "local.parquet")
    remote = _sweep(jobs, RayExecutor(), tmp_path / "ray.parquet")
    assert len(local) == 3 and {r["robot"] for r in local} == {"panda", "ur5"}
    assert_same_rows(remote, local)


def assert_same_rows(rows: list[dict], expected: list[dict]) -> None:
    """Every column but the floats identical, the floats equal to round-off.

    Since self-collision runs coal only on the pairs its capsule bounds cannot rule out, a run's last digits
    depend on what its process ran before (about 1e-12 m in the true clearance), so a Ray worker and a pool
    process may differ there.
    """
    floats = [{k: v for k, v in r.items() if isinstance(v, float)} for r in rows]
    expected_floats = [{k: v for k, v in r.items() if isinstance(v, float)} for r in expected]
    assert [{k: v for k, v in r.items() if k not in f} for r, f in zip(rows, floats, strict=True)] == [
        {k: v for k, v in r.items() if k not in f} for r, f in zip(expected, expected_floats, strict=True)
    ]
    assert floats == [pytest.approx(f, rel=1e-9, abs=1e-12) for f in expected_floats]


def _die_once(marks: str, job):
    """Kill the worker process the first time a job runs, then run it."""
    mark = Path(marks) / job.run_id
    if not mark.exists():
        mark.touch()
        os._exit(1)
    return run_job(job)


def test_a_task_whose_worker_dies_is_retried(cluster, tmp_path):
    jobs = make_jobs(generate("reach-avoid", 1, 0, "panda"), "reach-avoid", 0)
    marks = tmp_path / "marks"
    marks.mkdir()
    retried = _sweep(jobs, RayExecutor(), tmp_path / "ray.parquet", functools.partial(_die_once, str(marks)))
    assert sorted(p.name for p in marks.iterdir()) == sorted(j.run_id for j in jobs)  # it died once
    assert_same_rows(retried, _sweep(jobs, LocalExecutor(1), tmp_path / "local.parquet"))


def test_bench_suite_and_tune_run_on_ray(cluster, tmp_path, capsys):
    out = tmp_path / "r.parquet"
    argv = ["bench", "suite", "reach-avoid", "--n", "2", "--executor", "ray", "--out", str(out)]
    assert main(argv) == 0
    assert "2 ran now" in capsys.readouterr().out
    assert pq.read_table(out).num_rows == 2
    best = tmp_path / "best.yaml"
    argv = ["tune", "reach-avoid", "--trials", "1", "--n", "2", "--robot", "ur5", "--executor", "ray"]
    argv += ["--out", str(best)]
    assert main(argv) == 0
    assert len(config.load(best).joint_limit_buffers) == 6  # the ur5's joints


def test_the_local_cluster_stays_on_the_loopback_interface(cluster):
    assert {node["NodeManagerAddress"] for node in ray.nodes()} == {"127.0.0.1"}
