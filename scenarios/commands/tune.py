"""``rmp tune SUITE --trials N --out best.yaml``: tune the leaf gains on a seeded suite with Optuna.

Each trial runs the suite's ``--n`` scenarios (seed ``--seed``) with one set of gains, on the chosen
executor, and is scored by :mod:`scenarios.tune.score` (any collision or joint-limit violation makes it
infeasible; then success rate, median time to target, clearance). The study is stored (``--storage``,
default an SQLite file beside ``--out``) so the same command resumes it. The best configuration is written
to ``--out`` in the RMPflow layout with its numbers in a header comment, then re-evaluated, with the
starting configuration, on the held-out seed ``--holdout-seed``; both pairs of numbers are printed.
Exit status: 0 done, 2 bad input or a missing extra (nothing is written), 130 interrupted (finished trials
are kept in the storage).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 2, 130


def register(subparsers) -> None:
    """Add ``tune`` to ``subparsers``."""
    from scenarios.commands.bench_suite import add_sweep_options
    from scenarios.commands.robot_arg import add_robot_options
    from scenarios.suite import GENERATORS

    parser = subparsers.add_parser(
        "tune",
        help="tune the leaf gains on a seeded suite (Optuna; resumable)",
        description=(
            "Tune the leaf gains with Optuna. Each trial runs the suite's N scenarios (seed S) with one "
            "set of gains on the executor; a trial with any collision or joint-limit violation is "
            "infeasible, the rest are ranked by success rate, then median time to target, then clearance. "
            "The study is stored (--storage, default an SQLite file beside --out), so the same command "
            "resumes it. The best configuration is written to --out in the RMPflow layout and re-run on "
            "the held-out seed."
        ),
    )
    parser.add_argument("suite", metavar="SUITE", help=f"suite generator ({', '.join(sorted(GENERATORS))})")
    parser.add_argument("--trials", type=int, required=True, metavar="N", help="completed trials wanted")
    parser.add_argument("--n", type=int, default=8, metavar="N", help="scenarios per trial (default 8)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="tuning seed (default 0)")
    parser.add_argument("--holdout-seed", type=int, metavar="S", help="held-out seed (default: --seed + 1)")
    add_robot_options(parser)
    parser.add_argument("--resolver", metavar="NAME", help="resolver (default deterministic)")
    parser.add_argument("--workers", type=int, metavar="W", help="worker processes (default: all cores)")
    add_sweep_options(parser, out=False)
    parser.add_argument(
        "--storage", metavar="URL", help="Optuna storage (default sqlite:///OUT.db beside --out)"
    )
    parser.add_argument("--out", required=True, metavar="FILE.yaml", help="write the best configuration here")
    parser.add_argument("--plot", metavar="FILE.png", help="draw optimisation history and importances")
    parser.set_defaults(func=run)


def _problems(args: argparse.Namespace) -> list[str]:
    from scenarios.suite import GENERATORS
    from scenarios.validate import resolver_names

    found = []
    for flag, value, low in (("--trials", args.trials, 1), ("--n", args.n, 1), ("--seed", args.seed, 0)):
        if value < low:
            found.append(f"{flag}: must be >= {low} (got {value})")
    if args.holdout_seed is not None and args.holdout_seed < 0:
        found.append(f"--holdout-seed: must be >= 0 (got {args.holdout_seed})")
    if args.workers is not None and args.workers < 1:
        found.append(f"--workers: must be >= 1 (got {args.workers})")
    if args.suite not in GENERATORS:
        found.append(f"unknown suite {args.suite!r}; valid suites: {', '.join(sorted(GENERATORS))}")
    if args.resolver is not None and args.resolver not in resolver_names():
        found.append(f"--resolver: unknown resolver {args.resolver!r}; valid: {', '.join(resolver_names())}")
    for flag, value, suffixes in (("--out", args.out, (".yaml", ".yml")), ("--plot", args.plot, (".png",))):
        if value is None:
            continue
        if not value.lower().endswith(suffixes):
            found.append(f"{flag}: expected a {' or '.join(suffixes)} file (got {value})")
        if not Path(value).parent.is_dir():
            found.append(f"{flag}: folder {Path(value).parent} does not exist")
    return found


def _bad(lines: list[str]) -> int:
    for line in lines:
        print(line, file=sys.stderr)
    return EXIT_BAD_INPUT


def run(args: argparse.Namespace) -> int:
    """Tune, write, report (see the module docstring)."""
    from scenarios.commands.robot_arg import suite_robot
    from scenarios.rmpflow_config import read_config, with_config
    from scenarios.robot_source import label, load_robot
    from scenarios.suite import generate
    from scenarios.tune.study import OptunaMissing, TuneSetup, optuna_module

    problems = _problems(args)
    robot, problem = suite_robot(args)
    if problem:
        problems.append(problem)
    config, more = read_config(args.config, load_robot(robot) if not problems else None)
    problems += more
    if problems:
        return _bad(problems)
    try:
        optuna_module()
    except OptunaMissing as error:
        return _bad([str(error)])
    resolver = args.resolver or "deterministic"

    def suite(seed: int):
        return [with_config(s, None, resolver) for s in generate(args.suite, args.n, seed, robot)]

    setup = TuneSetup(
        args.suite, args.n, args.seed, label(robot), resolver, suite(args.seed), config, robot_source=robot
    )
    from scenarios.commands.bench_suite import _executor

    executor, problem = _executor(args)
    if problem:
        return _bad([problem])
    storage = args.storage or f"sqlite:///{Path(args.out).with_suffix('.db')}"
    try:
        return _tune(args, setup, executor, storage, suite)
    except KeyboardInterrupt:
        print(f"interrupted: finished trials are kept in {storage}; rerun to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        executor.close()


def _tune(args, setup, executor, storage: str, suite) -> int:
    import dataclasses

    from rmp.config import dump
    from scenarios.robot_source import load_robot
    from scenarios.tune.score import describe, evaluate
    from scenarios.tune.study import base_trial, best_trial, completed, open_study, optimize, trial_config

    study = open_study(setup, storage)
    done = len(completed(study))
    print(f"study {setup.study_name} in {storage}: {done} trial(s) done, {len(setup.space)} parameters")

    def report(number: int, numbers: dict) -> None:
        print(f"  trial {number}: {describe(numbers)}", flush=True)

    optimize(study, setup, executor, args.trials, progress=report)
    best, base = best_trial(study), base_trial(study)
    holdout_seed = args.seed + 1 if args.holdout_seed is None else args.holdout_seed
    held_out = suite(holdout_seed)
    best_config = trial_config(best, setup, "best")
    base_config = trial_config(base, setup, "base") if base is not None else best_config
    best_holdout = evaluate(best_config, held_out, executor)
    same = base is None or base.number == best.number
    base_holdout = best_holdout if same else evaluate(base_config, held_out, executor)
    best_tuning = {**best.user_attrs, "loss": best.value}
    header = "\n".join(
        [
            f"RMPflow configuration tuned by rmp tune: trial {best.number} of {len(completed(study))} "
            f"in study {setup.study_name}",
            f"suite {setup.suite}, {setup.n} scenarios, robot {setup.robot}, resolver {setup.resolver}",
            f"tuning seed {setup.seed}: {describe(best_tuning)}",
            f"held-out seed {holdout_seed}: {describe(best_holdout)}",
        ]
    )
    if best_config.joint_limit_buffers is None:  # a complete file, like rmp config dump's
        nq = load_robot(setup.robot_source).nq
        best_config = dataclasses.replace(best_config, joint_limit_buffers=(0.0,) * nq)
    dump(best_config, args.out, header)
    rows = [] if base is None else [(f"start (trial {base.number})", base, base_holdout)]
    rows.append((f"best (trial {best.number})", best, best_holdout))
    print(f"wrote {args.out}")
    for label, trial, holdout in rows:
        print(f"{label}:")
        print(f"  tuning seed {setup.seed:<6}  {describe({**trial.user_attrs, 'loss': trial.value})}")
        print(f"  held-out seed {holdout_seed:<4}  {describe(holdout)}")
    if args.plot:
        from scenarios.tune.plot import write_plot

        write_plot(study, args.plot)
        print(f"wrote {args.plot}")
    return EXIT_OK
