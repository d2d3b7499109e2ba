"""``rmp bench suite NAME``: run a seeded suite of random scenarios in parallel and print its numbers.

With ``--out results.parquet`` every run is a row of a Parquet table (:mod:`scenarios.results`), written as
it finishes; a rerun with the same ``--out`` skips the runs already there, and the printed numbers are
computed from the table's rows. ``--executor ray`` runs on a Ray cluster (:mod:`scenarios.executors`);
``--config FILE.yaml`` sets leaf and resolver parameters from an RMPflow configuration file.
Exit status: 0 the suite ran, 2 bad input (nothing is written), 130 interrupted (what finished is kept).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

EXIT_OK, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 2, 130


def register(subparsers) -> None:
    """Add ``suite`` to the ``bench`` subparsers."""
    from scenarios.commands.robot_arg import add_robot_options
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
    add_robot_options(parser)
    parser.add_argument("--workers", type=int, metavar="W", help="worker processes (default: all cores)")
    parser.add_argument("--json", action="store_true", help="print only the numbers as JSON")
    add_sweep_options(parser)
    parser.add_argument(
        "--compare",
        action="store_true",
        help="run every method of scenarios.traps.METHODS (resolver, proposal leaves) on the suite, print "
        "one row per method (ignores --resolver) and each scenario's goal clearance "
        "(scenarios.goal_clearance); meant for the traps and clutter suites",
    )
    parser.add_argument(
        "--methods",
        metavar="M,M",
        help="with --compare: only these methods of scenarios.traps.METHODS, comma-separated (default: all)",
    )
    parser.add_argument(
        "--actuation",
        choices=("torque", "position"),
        help="drive every arm by exact torques (default) or position servos tracking the controller",
    )
    parser.add_argument(
        "--faults",
        metavar="LIST",
        help="inject faults in every run, e.g. noise=0.002,latency=2,drop=0.1,blind ('default' is that list)",
    )
    parser.add_argument(
        "--obstacle-speed",
        type=float,
        default=0.0,
        metavar="MPS",
        help="reach-avoid: every obstacle sweeps across the path at up to MPS m/s (default 0: static)",
    )
    parser.add_argument(
        "--sweep-fault",
        metavar="NAME",
        help="bisect the documented levels of one fault (noise, latency, drop, speed, blind) for the first "
        "at which success or safety breaks; prints each level tried",
    )
    parser.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the suite: success and clearance per method, time-to-target distribution",
    )
    parser.set_defaults(func=run)


def add_sweep_options(parser, *, out: bool = True) -> None:
    """``--executor``, ``--address``, ``--config`` (shared with ``rmp tune``) and, if ``out``, ``--out``."""
    from scenarios.executors import EXECUTORS

    parser.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="where the runs execute: local (a process pool, default) or ray (Ray tasks)",
    )
    parser.add_argument(
        "--address", metavar="ADDR", help="with --executor ray: a running cluster (default: start one here)"
    )
    parser.add_argument(
        "--config", metavar="FILE.yaml", help="RMPflow configuration file (Isaac Sim / Lula layout)"
    )
    if out:
        parser.add_argument(
            "--out",
            metavar="FILE.parquet",
            help="write one row per run to this Parquet table; rerunning skips the runs already there",
        )


def _store(args: argparse.Namespace):
    """The opened result store of ``--out`` (or ``None``), or a problem line."""
    if args.out is None:
        return None, None
    from scenarios.results import ResultsError, ResultStore

    try:
        return ResultStore(args.out).open(), None
    except ResultsError as error:
        return None, f"--out: {error}"


def _executor(args: argparse.Namespace):
    from scenarios.executors import ExecutorUnavailable, make_executor

    try:
        return make_executor(args.executor, workers=args.workers, address=args.address), None
    except ExecutorUnavailable as error:
        return None, str(error)


def run(args: argparse.Namespace) -> int:
    """Generate, run and report; 0 when the suite ran, 2 on bad input."""
    from scenarios.commands.robot_arg import suite_robot
    from scenarios.fault_sweep import LEVELS, with_conditions
    from scenarios.faults import FaultError, parse_faults
    from scenarios.jobs import make_jobs
    from scenarios.output import jsonable
    from scenarios.rmpflow_config import read_config, with_config
    from scenarios.robot_source import label, load_robot
    from scenarios.suite import UnknownSuiteError, aggregate, generate
    from scenarios.sweep import sweep
    from scenarios.traps import METHODS, with_method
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
    robot, problem = suite_robot(args)
    if problem:
        problems.append(problem)
    methods = _methods(args, METHODS, problems)
    config, config_problems = read_config(args.config, load_robot(robot) if not problems else None)
    problems += config_problems
    faults = None
    if args.faults is not None:
        try:
            faults = parse_faults(args.faults)
        except FaultError as error:
            problems.append(f"--faults: {error}")
    if not (args.obstacle_speed >= 0.0 and args.obstacle_speed <= 10.0):
        problems.append(f"--obstacle-speed: must be in [0, 10] m/s (got {args.obstacle_speed})")
    options = {"obstacle_speed_mps": args.obstacle_speed} if args.obstacle_speed else {}
    if args.sweep_fault is not None and args.sweep_fault not in LEVELS:
        problems.append(f"--sweep-fault: unknown fault {args.sweep_fault!r}; valid: {', '.join(LEVELS)}")
    if (options or args.sweep_fault in ("speed", "blind")) and args.name != "reach-avoid":
        problems.append(
            "--obstacle-speed and --sweep-fault speed/blind: only the reach-avoid suite moves obstacles"
        )
    problems += _plot_problems(args)
    try:
        scenarios = generate(args.name, args.n, args.seed, robot, **options) if not problems else []
    except UnknownSuiteError as error:
        problems.append(str(error))
    if problems:
        return _bad(problems)
    if args.sweep_fault is not None:
        from scenarios.commands.bench_sweep import sweep as sweep_levels

        return sweep_levels(args, scenarios, faults, robot)
    scenarios = with_conditions(scenarios, faults=faults, actuation=args.actuation)
    if args.compare:
        jobs = [
            job
            for method in methods
            for job in make_jobs(
                [with_config(with_method(s, method), config) for s in scenarios], args.name, args.seed, method
            )
        ]
    else:
        jobs = make_jobs([with_config(s, config, args.resolver) for s in scenarios], args.name, args.seed)
    executor, problem = _executor(args)
    if problem:
        return _bad([problem])
    store, problem = _store(args)
    if problem:
        executor.close()
        return _bad([problem])
    try:
        rows, ran = sweep(jobs, executor, store, progress=not args.json)
    except KeyboardInterrupt:
        if store is not None:
            print(
                f"interrupted: {len(store.done())} run(s) kept in {args.out}; rerun to resume",
                file=sys.stderr,
            )
        else:
            print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        executor.close()
        if store is not None:
            store.close()
    if store is not None and not args.json:
        before = len(rows) - ran
        print(f"{args.out}: {len(rows)} run(s) of this sweep ({ran} ran now, {before} already there)")
    if args.plot:
        _plot(args, rows)
    if args.compare:
        return _compare(args, scenarios, rows)
    numbers = {
        "suite": args.name,
        "seed": args.seed,
        "robot": label(robot),
        "resolver": args.resolver or "deterministic",
        "actuation": args.actuation or "torque",
        "faults": faults.label() if faults is not None else "none",
        "obstacle_speed_mps": args.obstacle_speed,
        **aggregate(rows),
    }
    if args.json:
        print(json.dumps(jsonable(numbers)))
        return EXIT_OK

    def fmt(value, unit="", scale=1.0, digits=3):
        return "n/a" if value is None else f"{value * scale:.{digits}f}{unit}"

    print(
        f"suite {args.name} (seed {args.seed}, {numbers['robot']}, {numbers['resolver']}, "
        f"{numbers['runs']} runs, "
        f"{numbers['actuation']} actuation, faults {numbers['faults']}, "
        f"obstacles at {args.obstacle_speed:g} m/s)"
    )
    print(f"  success rate            {fmt(numbers['success_rate'], ' %', 100, 1)}")
    print(f"  collision rate          {fmt(numbers['collision_rate'], ' %', 100, 1)}")
    print(f"  collisions              {numbers['collisions']}")
    if args.obstacle_speed:
        print(f"    obstacle strikes      {numbers['obstacle_strikes']} (arm not moving toward it)")
    print(f"  joint-limit violations  {numbers['joint_limit_violations']}")
    print(f"  max velocity ratio      {fmt(numbers['max_velocity_ratio'])}")
    print(f"  median time to target   {fmt(numbers['median_time_to_target_s'], ' s')}")
    print(f"  min clearance           {fmt(numbers['min_clearance_m'], ' mm', 1000, 1)}")
    print(f"  median control step     {fmt(numbers['median_control_step_us'], ' us', 1, 0)}")
    print(
        f"  real-time factor        {fmt(numbers['median_real_time_factor'], 'x', 1, 1)} median, "
        f"{fmt(numbers['min_real_time_factor'], 'x', 1, 1)} slowest run"
    )
    return EXIT_OK


def _plot_problems(args: argparse.Namespace) -> list[str]:
    from scenarios.suite_plot import plot_problem

    problem = plot_problem(args.plot)
    if args.plot and args.sweep_fault is not None:
        problem = "--plot: not with --sweep-fault (a sweep prints each level it tried)"
    return [problem] if problem else []


def _plot(args: argparse.Namespace, rows: list[dict]) -> None:
    from scenarios.suite_plot import write_suite_plot

    title = f"suite {args.name} (seed {args.seed}, {args.robot}, {len(rows)} runs)"
    write_suite_plot(rows, args.plot, title)
    print(f"wrote {args.plot}", file=sys.stderr if args.json else sys.stdout)


def _bad(lines: list[str]) -> int:
    for line in lines:
        print(line, file=sys.stderr)
    return EXIT_BAD_INPUT


def _methods(args: argparse.Namespace, known, problems: list[str]) -> list[str]:
    """The methods ``--compare`` runs (:func:`scenarios.traps.pick_methods`); problems go to ``problems``."""
    from scenarios.traps import pick_methods

    methods, problem = pick_methods(args.methods, known)
    if problem or (args.methods is not None and not args.compare):
        problems.append(problem or "--methods: only with --compare")
    return methods


def _compare(args: argparse.Namespace, scenarios, all_rows: list[dict]) -> int:
    """Every method of :data:`scenarios.traps.METHODS` on the same scenarios: a table (or JSON) of numbers."""
    from scenarios.commands.compare_rows import (
        SCENE_KINDS,
        add_goal_clearances,
        add_planner,
        versus_deterministic,
    )
    from scenarios.output import jsonable
    from scenarios.suite import aggregate
    from scenarios.traps import METHODS

    table, outcomes = [], {}
    for method in _methods(args, METHODS, []):
        rows = sorted((r for r in all_rows if r["method"] == method), key=lambda r: r["index"])
        by_kind = {}
        for kind in SCENE_KINDS:
            subset = [r for r, s in zip(rows, scenarios, strict=True) if kind in s.tags]
            if subset:
                by_kind[kind] = aggregate(subset)["success_rate"]
        outcomes[method] = [bool(r["success"]) for r in rows]
        table.append(
            {"method": method, **aggregate(rows), **{f"success_rate_{k}": v for k, v in by_kind.items()}}
        )
    if "deterministic" in outcomes:
        for row in table:
            row.update(versus_deterministic(outcomes["deterministic"], outcomes[row["method"]]))
    report = {"suite": args.name, "seed": args.seed, "robot": args.robot, "methods": table}
    add_planner(report, scenarios, outcomes)
    add_goal_clearances(report, scenarios, outcomes)
    if args.json:
        print(json.dumps(jsonable(report)))
        return EXIT_OK

    def fmt(value, scale=1.0, digits=1):
        return "n/a" if value is None else f"{value * scale:.{digits}f}"

    print(f"suite {args.name} (seed {args.seed}, robot {args.robot}, {len(scenarios)} scenarios)")
    planner = report.get("planner")
    if planner is not None:
        print(
            f"rrt-connect: success {fmt(planner['success_rate'], 100)} %, median planning time "
            f"{fmt(planner['median_planning_time_s'], 1, 2)} s, median path length "
            f"{fmt(planner['median_path_length_rad'], 1, 2)} rad"
        )
        clear = {s["name"]: s["goal_clearance_m"] for s in report["scenarios"]}
        only = [f"{name} ({fmt(clear[name], 1000)} mm)" for name in report["planner_only"]]
        print(f"planner succeeds, every reactive method fails (goal clearance): {', '.join(only) or 'none'}")
        infeasible = [s["name"] for s in report["scenarios"] if not s["feasible"]]
        print(f"infeasible (no path found by the planner): {', '.join(infeasible) or 'none'}")
    print(_goal_clearance_line(report["scenarios"]))
    print(
        f"{'method':<30}{'success %':>10}{'of feasible %':>14}{'sym %':>8}{'asym %':>8}"
        f"{'collide %':>10}{'min clear mm':>13}{'median t s':>11}{'fixed':>7}{'lost':>6}"
        f"{'fixed of feasible failures':>28}"
    )
    for row in table:
        if row is planner:
            continue
        print(
            f"{row['method']:<30}{fmt(row['success_rate'], 100):>10}"
            f"{fmt(row.get('success_rate_feasible'), 100):>14}"
            f"{fmt(row.get('success_rate_symmetric'), 100):>8}"
            f"{fmt(row.get('success_rate_asymmetric'), 100):>8}{fmt(row['collision_rate'], 100):>10}"
            f"{fmt(row['min_clearance_m'], 1000):>13}{fmt(row['median_time_to_target_s'], 1, 2):>11}"
            f"{fmt(row.get('fixed_vs_deterministic'), 1, 0):>7}"
            f"{fmt(row.get('lost_vs_deterministic'), 1, 0):>6}"
            f"{_fixed_of_feasible(row):>28}"
        )
    return EXIT_OK


def _fixed_of_feasible(row: dict) -> str:
    """``"fixed / failures"`` over the feasible scenes, ``"n/a"`` without the planner or the deterministic."""
    part, whole = row.get("fixed_feasible_vs_deterministic"), row.get("deterministic_feasible_failures")
    return "n/a" if part is None or whole is None else f"{part} / {whole}"


def _goal_clearance_line(entries: list[dict]) -> str:
    """The goal clearances [mm] of the scenes some reactive method solves and of those none solves."""

    def summary(values: list[float]) -> str:
        if not values:
            return "none"
        mm = [1000 * value for value in values]
        return f"median {statistics.median(mm):.1f}, range {min(mm):.1f} to {max(mm):.1f} ({len(mm)})"

    reactive = [
        (any(s["success"].values()), s["goal_clearance_m"])
        for s in entries
        if s["goal_clearance_m"] is not None
    ]
    solved = [c for ok, c in reactive if ok]
    failed = [c for ok, c in reactive if not ok]
    return (
        f"goal clearance (clearest posture at the target, mm): scenes a reactive method solves "
        f"{summary(solved)}; scenes none solves {summary(failed)}"
    )
