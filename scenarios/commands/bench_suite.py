"""``rmp bench suite NAME``: run a seeded suite of random scenarios in parallel and print its numbers."""

from __future__ import annotations

import argparse
import json
import sys

EXIT_OK, EXIT_BAD_INPUT = 0, 2


def register(subparsers) -> None:
    """Add ``suite`` to the ``bench`` subparsers."""
    from scenarios.suite import GENERATORS

    parser = subparsers.add_parser(
        "suite",
        help="run a seeded suite of random reach/avoid scenarios",
        description=(
            "Generate N random scenarios with a seeded generator and run them in parallel on the machine's "
            "cores; print success rate, collision rate, median time to target, minimum clearance and "
            f"median control step time. Suites: {', '.join(sorted(GENERATORS))}."
        ),
    )
    parser.add_argument("name", metavar="NAME", help=f"suite generator ({', '.join(sorted(GENERATORS))})")
    parser.add_argument("--resolver", metavar="NAME", help="resolver (default deterministic)")
    parser.add_argument("--n", type=int, default=20, metavar="N", help="number of scenarios (default 20)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="generator seed (default 0)")
    parser.add_argument("--robot", default="panda", help="robot (default panda)")
    parser.add_argument("--workers", type=int, metavar="W", help="worker processes (default: all cores)")
    parser.add_argument("--json", action="store_true", help="print only the numbers as JSON")
    parser.add_argument(
        "--compare",
        action="store_true",
        help="run every method of scenarios.traps.METHODS (resolver, proposal leaves) on the suite, print "
        "one row per method (ignores --resolver); meant for the traps and clutter suites",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Generate, run and report; 0 when the suite ran, 2 on bad input."""
    import robots
    from scenarios.output import jsonable
    from scenarios.suite import UnknownSuiteError, aggregate, generate, run_suite
    from scenarios.validate import resolver_names

    problems = []
    if args.n < 1:
        problems.append(f"--n: must be >= 1 (got {args.n})")
    if args.seed < 0:
        problems.append(f"--seed: must be >= 0 (got {args.seed})")
    if args.workers is not None and args.workers < 1:
        problems.append(f"--workers: must be >= 1 (got {args.workers})")
    if args.resolver is not None and args.resolver not in resolver_names():
        problems.append(
            f"--resolver: unknown resolver {args.resolver!r}; valid: {', '.join(resolver_names())}"
        )
    if args.robot not in robots.names():
        problems.append(f"--robot: unknown robot {args.robot!r}; valid: {', '.join(robots.names())}")
    try:
        scenarios = generate(args.name, args.n, args.seed, args.robot) if not problems else []
    except UnknownSuiteError as error:
        problems.append(str(error))
    if problems:
        for line in problems:
            print(line, file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.compare:
        return _compare(args, scenarios)
    rows = run_suite(scenarios, resolver=args.resolver, workers=args.workers)
    numbers = {
        "suite": args.name,
        "seed": args.seed,
        "robot": args.robot,
        "resolver": args.resolver or "deterministic",
        **aggregate(rows),
    }
    if args.json:
        print(json.dumps(jsonable(numbers)))
        return EXIT_OK

    def fmt(value, unit="", scale=1.0, digits=3):
        return "n/a" if value is None else f"{value * scale:.{digits}f}{unit}"

    print(f"suite {args.name} (seed {args.seed}, {numbers['resolver']}, {numbers['runs']} runs)")
    print(f"  success rate            {fmt(numbers['success_rate'], ' %', 100, 1)}")
    print(f"  collision rate          {fmt(numbers['collision_rate'], ' %', 100, 1)}")
    print(f"  median time to target   {fmt(numbers['median_time_to_target_s'], ' s')}")
    print(f"  min clearance           {fmt(numbers['min_clearance_m'], ' mm', 1000, 1)}")
    print(f"  median control step     {fmt(numbers['median_control_step_us'], ' us', 1, 0)}")
    return EXIT_OK


def _compare(args: argparse.Namespace, scenarios) -> int:
    """Every method of :data:`scenarios.traps.METHODS` on the same scenarios.

    A table (or JSON) of their numbers.
    """
    from scenarios.output import jsonable
    from scenarios.suite import aggregate, run_suite
    from scenarios.traps import METHODS, with_method

    table, outcomes = [], {}
    for method in METHODS:
        rows = run_suite(
            [with_method(s, method) for s in scenarios], workers=args.workers, progress=not args.json
        )
        by_kind = {}
        for kind in ("symmetric", "asymmetric"):
            subset = [r for r, s in zip(rows, scenarios, strict=True) if kind in s.tags]
            if subset:
                by_kind[kind] = aggregate(subset)["success_rate"]
        outcomes[method] = [bool(r["success"]) for r in rows]
        table.append(
            {"method": method, **aggregate(rows), **{f"success_rate_{k}": v for k, v in by_kind.items()}}
        )
    report = {"suite": args.name, "seed": args.seed, "robot": args.robot, "methods": table}
    _planner(report, scenarios, outcomes)
    if args.json:
        print(json.dumps(jsonable(report)))
        return EXIT_OK

    def fmt(value, scale=1.0, digits=1):
        return "n/a" if value is None else f"{value * scale:.{digits}f}"

    print(f"suite {args.name} (seed {args.seed}, robot {args.robot}, {len(scenarios)} scenarios)")
    print(
        f"{'method':<26}{'success %':>10}{'sym %':>8}{'asym %':>8}"
        f"{'collide %':>10}{'min clear mm':>13}{'median t s':>11}"
    )
    planner = report.get("planner")
    if planner is not None:
        print(
            f"rrt-connect: success {fmt(planner['success_rate'], 100)} %, median planning time "
            f"{fmt(planner['median_planning_time_s'], 1, 2)} s, median path length "
            f"{fmt(planner['median_path_length_rad'], 1, 2)} rad"
        )
        print(f"planner succeeds, every reactive method fails: {', '.join(report['planner_only']) or 'none'}")
    for row in table:
        if row is planner:
            continue
        print(
            f"{row['method']:<26}{fmt(row['success_rate'], 100):>10}"
            f"{fmt(row.get('success_rate_symmetric'), 100):>8}"
            f"{fmt(row.get('success_rate_asymmetric'), 100):>8}{fmt(row['collision_rate'], 100):>10}"
            f"{fmt(row['min_clearance_m'], 1000):>13}{fmt(row['median_time_to_target_s'], 1, 2):>11}"
        )
    return EXIT_OK


def _planner(report: dict, scenarios, outcomes: dict[str, list[bool]]) -> None:
    """Add the ``rrt-connect`` row, ``feasible_rate`` (traps) and ``planner_only`` to a compare report.

    ``report["planner"]`` is the row (also appended to ``methods``); ``planner_only`` lists the scenarios the
    planner solves and every reactive method fails. Without OMPL the row is skipped with a message on stderr.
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
    if report["suite"] == "traps":
        for method_row in report["methods"]:
            method_row["feasible_rate"] = row["success_rate"]
