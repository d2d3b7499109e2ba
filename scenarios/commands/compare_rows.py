"""What a compare report adds to its method rows: the planner's row and feasibility, kinds, the deterministic.

:func:`add_planner` runs RRT-Connect on the same scenarios (the ``rrt-connect`` row, ``planner_only``, each
scenario's ``feasible``, and the success over the feasible ones); :func:`add_goal_clearances` gives each
scenario its goal clearance; :data:`SCENE_KINDS` are the kinds that success is split by;
:func:`versus_deterministic` counts the scenes a method fixes and loses against the deterministic resolver.
"""

from __future__ import annotations

import sys


def add_planner(report: dict, scenarios, outcomes: dict[str, list[bool]]) -> None:
    """Add the ``rrt-connect`` row, feasibility and ``planner_only`` to a compare report.

    ``report["planner"]`` is the row (also appended to ``methods``); ``planner_only`` lists the scenarios the
    planner solves and every reactive method fails. The planner also decides which scenarios are feasible (a
    collision-free path exists): ``report["scenarios"]`` lists each scenario's name, kind, ``feasible`` and
    each method's ``success`` on it,
    and every method row gets ``feasible_rate`` and its success over the feasible scenarios
    (``success_rate_feasible``, and per kind); with the deterministic resolver in the report, a method's
    row also counts the feasible scenarios it fixes (``fixed_feasible_vs_deterministic``) of the
    deterministic resolver's feasible failures (``deterministic_feasible_failures``). Without OMPL the
    row is skipped with a message on stderr.
    """
    from scenarios import planner

    if not planner.available():
        print(f"rrt-connect row skipped: {planner.INSTALL_HINT}", file=sys.stderr)
        return
    row, results = planner.planner_rows(scenarios)
    report["planner"] = row
    report["methods"].append(row)
    report["planner_only"] = [
        r["name"]
        for i, r in enumerate(results)
        if r["success"] and not any(done[i] for done in outcomes.values())
    ]
    feasible = [bool(r["success"]) for r in results]
    report["scenarios"] = _entries(scenarios, outcomes, feasible)
    for method_row in report["methods"]:
        method_row["feasible_rate"] = row["success_rate"]
        done = outcomes.get(method_row["method"], feasible)
        kinds = [_kind(s) for s in scenarios]
        for kind in (None, *SCENE_KINDS):
            picked = [d for d, ok, k in zip(done, feasible, kinds, strict=True) if ok and kind in (None, k)]
            if kind is None or kind in kinds:
                label = "" if kind is None else f"_{kind}"
                method_row[f"success_rate{label}_feasible"] = sum(picked) / len(picked) if picked else None
        if "deterministic" in outcomes and method_row["method"] in outcomes:
            base = [d for d, ok in zip(outcomes["deterministic"], feasible, strict=True) if ok]
            counts = versus_deterministic(base, [d for d, ok in zip(done, feasible, strict=True) if ok])
            method_row["fixed_feasible_vs_deterministic"] = counts["fixed_vs_deterministic"]
            method_row["deterministic_feasible_failures"] = counts["deterministic_failures"]


#: the kinds of scenario that the compare table splits success by: the traps' and the clutter's
SCENE_KINDS = ("symmetric", "asymmetric", "tabletop", "shelf", "bin")


def _kind(scenario) -> str | None:
    """A scenario's kind from its tags (one of :data:`SCENE_KINDS`), ``None`` for other suites."""
    return next((t for t in scenario.tags if t in SCENE_KINDS), None)


def _entries(scenarios, outcomes: dict[str, list[bool]], feasible: list[bool] | None = None) -> list[dict]:
    """A compare report's ``scenarios``: name, kind, ``feasible`` (if known), each method's success."""
    entries = []
    for i, scenario in enumerate(scenarios):
        entry = {"name": scenario.name, "kind": _kind(scenario)}
        if feasible is not None:
            entry["feasible"] = feasible[i]
        entry["success"] = {method: done[i] for method, done in outcomes.items()}
        entries.append(entry)
    return entries


def add_goal_clearances(report: dict, scenarios, outcomes: dict[str, list[bool]]) -> None:
    """Give each scenario of a compare report its ``goal_clearance_m`` (:mod:`scenarios.goal_clearance`).

    ``report["scenarios"]`` is made (name, kind, each method's ``success``) if :func:`add_planner` did not
    make it; the value is ``None`` for a scene with meshes or clouds, or where no posture reaches the target.
    """
    from scenarios.goal_clearance import scenario_goal_clearance
    from scenarios.robot_source import label, load_robot

    if "scenarios" not in report:
        report["scenarios"] = _entries(scenarios, outcomes)
    loaded: dict = {}
    for entry, scenario in zip(report["scenarios"], scenarios, strict=True):
        key = label(scenario.robot)
        if key not in loaded:
            loaded[key] = load_robot(scenario.robot)
        entry["goal_clearance_m"] = scenario_goal_clearance(scenario, loaded[key])


def versus_deterministic(deterministic: list[bool], method: list[bool]) -> dict[str, int]:
    """How a method's per-scenario successes compare with the deterministic resolver's on the same scenarios.

    Returns:
        ``fixed_vs_deterministic`` (the deterministic fails, the method succeeds),
        ``lost_vs_deterministic`` (the other way round) and ``deterministic_failures``.

    """
    pairs = list(zip(deterministic, method, strict=True))
    return {
        "fixed_vs_deterministic": sum(1 for d, m in pairs if m and not d),
        "lost_vs_deterministic": sum(1 for d, m in pairs if d and not m),
        "deterministic_failures": sum(1 for d, _ in pairs if not d),
    }
