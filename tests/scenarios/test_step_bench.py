"""``rmp bench step`` prints every case with the documented JSON keys (timings are not asserted)."""

from __future__ import annotations

import json

from scenarios.cli import main
from scenarios.step_bench import (
    BATCH_SIZES,
    OBSTACLE_COUNTS,
    SAMPLE_COUNTS,
    SELF_COLLISION_CASES,
    STOCHASTIC_COUNTS,
    SUITE_METHODS,
    THREAD_BATCH_SIZES,
)


def test_bench_step_json_lists_every_case(capsys):
    assert main(["bench", "step", "--calls", "10", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    base = {"case", "resolver", "obstacles", "median_us", "p90_us"}
    for row in rows:  # the Wasserstein rows name their sample count in a key of its own, batch rows B
        extra = {"samples"} if row["resolver"] == "wasserstein" or row["case"] == "posture_solve" else set()
        extra = {"batch", "speedup"} if row["case"].startswith("batch") else extra
        assert set(row) == base | extra, row
    assert all(row["median_us"] > 0 and row["p90_us"] >= row["median_us"] for row in rows)
    cases = {(row["case"], row["resolver"], row["obstacles"]) for row in rows}
    assert ("kinematics", "-", 0) in cases
    for resolver in ("deterministic", "constrained"):
        assert ("reach", resolver, 0) in cases
        assert {("reach_node", resolver, 0), ("reach_node_fd", resolver, 0)} <= cases
        assert {("reach_avoid", resolver, n) for n in OBSTACLE_COUNTS} <= cases
    stochastic = {
        (row["case"], row["obstacles"], row["samples"])
        for row in rows
        if row["case"].startswith("wasserstein_")
    }
    assert {(f"wasserstein_{s}", 5, k) for s in STOCHASTIC_COUNTS for k in SAMPLE_COUNTS} == stochastic
    batch = {(row["resolver"], row["batch"]) for row in rows if row["case"] == "batch"}
    assert {(r, b) for r in ("deterministic", "constrained") for b in BATCH_SIZES} == batch
    threads = {(row["resolver"], row["batch"]) for row in rows if row["case"] == "batch_threads"}
    assert {(r, b) for r in ("deterministic", "constrained") for b in THREAD_BATCH_SIZES} == threads
    suite = {(row["case"], row["samples"]) for row in rows if row["case"].startswith("suite_")}
    assert {(f"suite_{m}", 32) for m in SUITE_METHODS} == suite
    assert {(case, "deterministic", 0) for case in SELF_COLLISION_CASES} <= cases
    (solve,) = [row for row in rows if row["case"] == "posture_solve"]
    assert solve["samples"] == 32 and solve["obstacles"] >= 1


def test_the_table_keeps_its_columns_for_the_longest_case():
    from scenarios.commands.bench_step import table_line
    from scenarios.step_bench import BenchRow

    header = table_line(None)
    for method in SUITE_METHODS:
        line = table_line(BenchRow(f"suite_{method}", "wasserstein", 1, 468.0, 900.0, samples=32))
        assert len(line) == len(header)
        assert line[header.index("resolver") :].startswith("wasserstein")
        assert line.split()[:2] == [f"suite_{method}", "wasserstein"]


def test_bench_step_rejects_too_few_calls(capsys):
    assert main(["bench", "step", "--calls", "3"]) == 2
    assert "--calls" in capsys.readouterr().err
