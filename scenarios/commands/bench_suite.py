"""``rmp bench suite NAME``: run a seeded suite of random scenarios in parallel and print its numbers."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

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
    parser.add_argument("--robot", default="panda", help="robot name or URDF file (default panda)")
    parser.add_argument("--ee-frame", metavar="FRAME", help="tool frame of a --robot URDF")
    parser.add_argument("--srdf", metavar="FILE", help="SRDF of a --robot URDF")
    parser.add_argument("--lula", metavar="FILE", help="Lula robot description of a --robot URDF")
    parser.add_argument(
        "--package-dir", action="append", default=[], metavar="DIR", help="package folder of a --robot URDF"
    )
    parser.add_argument("--workers", type=int, metavar="W", help="worker processes (default: all cores)")
    parser.add_argument("--json", action="store_true", help="print only the numbers as JSON")
    parser.add_argument(
        "--compare",
        action="store_true",
        help="run every method of scenarios.traps.METHODS (resolver and detour leaf) on the suite and print "
        "one row per method (ignores --resolver); meant for the traps suite",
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
    parser.set_defaults(func=run)


def suite_robot(args: argparse.Namespace):
    """The robot of ``--robot`` and its options (a name, or a URDF table); ``(robot, problem or None)``."""
    import warnings

    import robots
    from scenarios.robot_source import load_robot
    from scenarios.schema import RobotFile

    given = {"ee_frame": args.ee_frame, "srdf": args.srdf, "lula": args.lula}
    given = {
        key: str(Path(value).resolve()) if key != "ee_frame" else value
        for key, value in given.items()
        if value
    }
    if not robots.is_path(args.robot) and not given and not args.package_dir:
        if args.robot not in robots.names():
            return (
                None,
                f"--robot: unknown robot {args.robot!r}; valid: {', '.join(robots.names())} or a URDF file",
            )
        return args.robot, None
    robot = RobotFile(
        urdf=str(Path(args.robot).resolve()),
        package_dirs=tuple(str(Path(d).resolve()) for d in args.package_dir),
        **given,
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            load_robot(robot)
    except robots.RobotError as error:
        return None, f"--robot: {error}"
    return robot, None


def run(args: argparse.Namespace) -> int:
    """Generate, run and report; 0 when the suite ran, 2 on bad input."""
    from scenarios.faults import FaultError, parse_faults
    from scenarios.output import jsonable
    from scenarios.suite import UnknownSuiteError, aggregate, generate, run_suite
    from scenarios.sweep import LEVELS, with_conditions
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
    try:
        scenarios = generate(args.name, args.n, args.seed, robot, **options) if not problems else []
    except UnknownSuiteError as error:
        problems.append(str(error))
    if problems:
        for line in problems:
            print(line, file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.compare:
        return _compare(args, scenarios)
    if args.sweep_fault is not None:
        from scenarios.commands.bench_sweep import sweep

        return sweep(args, scenarios, faults, robot)
    scenarios = with_conditions(scenarios, faults=faults, actuation=args.actuation)
    rows = run_suite(scenarios, resolver=args.resolver, workers=args.workers, progress=True)
    numbers = {
        "suite": args.name,
        "seed": args.seed,
        "robot": args.robot,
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
        f"suite {args.name} (seed {args.seed}, {args.robot}, {numbers['resolver']}, {numbers['runs']} runs, "
        f"{numbers['actuation']} actuation, faults {numbers['faults']}, "
        f"obstacles at {args.obstacle_speed:g} m/s)"
    )
    print(f"  success rate            {fmt(numbers['success_rate'], ' %', 100, 1)}")
    print(f"  collision rate          {fmt(numbers['collision_rate'], ' %', 100, 1)}")
    print(f"  collisions              {numbers['collisions']}")
    print(f"  joint-limit violations  {numbers['joint_limit_violations']}")
    print(f"  max velocity ratio      {fmt(numbers['max_velocity_ratio'])}")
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

    table = []
    for method in METHODS:
        rows = run_suite(
            [with_method(s, method) for s in scenarios], workers=args.workers, progress=not args.json
        )
        by_kind = {}
        for kind in ("symmetric", "asymmetric"):
            subset = [r for r, s in zip(rows, scenarios, strict=True) if kind in s.tags]
            if subset:
                by_kind[kind] = aggregate(subset)["success_rate"]
        table.append(
            {"method": method, **aggregate(rows), **{f"success_rate_{k}": v for k, v in by_kind.items()}}
        )
    if args.json:
        print(json.dumps(jsonable({"suite": args.name, "seed": args.seed, "methods": table})))
        return EXIT_OK

    def fmt(value, scale=1.0, digits=1):
        return "n/a" if value is None else f"{value * scale:.{digits}f}"

    print(f"suite {args.name} (seed {args.seed}, {len(scenarios)} scenarios)")
    print(
        f"{'method':<22}{'success %':>10}{'sym %':>8}{'asym %':>8}"
        f"{'collide %':>10}{'min clear mm':>13}{'median t s':>11}"
    )
    for row in table:
        print(
            f"{row['method']:<22}{fmt(row['success_rate'], 100):>10}"
            f"{fmt(row.get('success_rate_symmetric'), 100):>8}"
            f"{fmt(row.get('success_rate_asymmetric'), 100):>8}{fmt(row['collision_rate'], 100):>10}"
            f"{fmt(row['min_clearance_m'], 1000):>13}{fmt(row['median_time_to_target_s'], 1, 2):>11}"
        )
    return EXIT_OK
