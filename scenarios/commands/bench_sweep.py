"""``rmp bench suite NAME --sweep-fault FAULT``: the level at which a fault first breaks the suite."""

from __future__ import annotations

import argparse
import json

EXIT_OK = 0


def sweep(args: argparse.Namespace, scenarios, faults, robot=None) -> int:
    """Bisect the levels of ``args.sweep_fault`` (:func:`scenarios.fault_sweep.sweep_fault`); print the table.

    ``--json`` prints the same numbers as one JSON object.

    ``faults`` (from ``--faults``) are kept on at every level, the swept one set to the level.
    """
    from scenarios.fault_sweep import LEVELS, fault_at, sweep_fault, with_conditions
    from scenarios.faults import Faults
    from scenarios.output import jsonable
    from scenarios.suite import aggregate, generate, run_suite

    name = args.sweep_fault
    quiet = args.json

    def run_level(level):
        batch = scenarios
        if name in ("speed", "blind") and level is not None:
            batch = generate(args.name, args.n, args.seed, robot or args.robot, obstacle_speed_mps=level)
        chosen = (faults or Faults()) if level is None else fault_at(name, level, faults)
        batch = with_conditions(batch, faults=chosen, actuation=args.actuation)
        rows = run_suite(batch, resolver=args.resolver, workers=args.workers, progress=not quiet)
        return aggregate(rows)

    result = sweep_fault(name, run_level)
    report = {
        "suite": args.name,
        "seed": args.seed,
        "robot": args.robot,
        "resolver": args.resolver or "deterministic",
        "actuation": args.actuation or "torque",
        **result,
    }
    if args.json:
        print(json.dumps(jsonable(report)))
        return EXIT_OK

    def fmt(value, scale=1.0, digits=1):
        return "n/a" if value is None else f"{value * scale:.{digits}f}"

    print(f"sweep of {name} on suite {args.name} (seed {args.seed}, {args.robot}, {args.n} runs per level)")
    print(
        f"{'level':>8}{'success %':>11}{'collisions':>12}{'strikes':>9}{'jl viol.':>10}"
        f"{'max v ratio':>13}  breaks"
    )
    rows = [{"level": "none", **result["baseline"], "breaks": []}, *result["levels"]]
    for row in rows:
        level = row["level"] if isinstance(row["level"], str) else f"{row['level']:g}"
        print(
            f"{level:>8}{fmt(row['success_rate'], 100):>11}{row['collisions']:>12}"
            f"{row.get('obstacle_strikes', 0):>9}"
            f"{row['joint_limit_violations']:>10}{fmt(row['max_velocity_ratio'], 1, 3):>13}  "
            f"{'; '.join(row['breaks']) or '-'}"
        )
    breaking = result["breaking_level"]
    if breaking is None:
        print(f"breaking level of {name}: none up to {LEVELS[name][-1]:g}")
    else:
        print(f"breaking level of {name}: {breaking:g}")
    return EXIT_OK
