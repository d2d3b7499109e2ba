"""``rmp bench step`` prints every case with the documented JSON keys (timings are not asserted)."""

from __future__ import annotations

import json

from scenarios.cli import main
from scenarios.step_bench import OBSTACLE_COUNTS, SAMPLE_COUNTS, STOCHASTIC_COUNTS, SUITE_METHODS


def test_bench_step_json_lists_every_case(capsys):
    assert main(["bench", "step", "--calls", "10", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert all(set(row) == {"case", "resolver", "obstacles", "median_us", "p90_us"} for row in rows)
    assert all(row["median_us"] > 0 and row["p90_us"] >= row["median_us"] for row in rows)
    cases = {(row["case"], row["resolver"], row["obstacles"]) for row in rows}
    assert ("kinematics", "-", 0) in cases
    for resolver in ("deterministic", "constrained"):
        assert ("reach", resolver, 0) in cases
        assert {("reach_avoid", resolver, n) for n in OBSTACLE_COUNTS} <= cases
    assert {(f"wasserstein_{s}", "wasserstein", k) for s in STOCHASTIC_COUNTS for k in SAMPLE_COUNTS} <= cases
    assert {(f"suite_{m}", "wasserstein", 32) for m in SUITE_METHODS} <= cases


def test_bench_step_rejects_too_few_calls(capsys):
    assert main(["bench", "step", "--calls", "3"]) == 2
    assert "--calls" in capsys.readouterr().err
