"""The ``rmp`` command line.

Each subcommand lives in its own module under :mod:`scenarios.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func(args) -> int`` (the exit status).
``main(argv)`` is callable from tests: it returns the exit status instead of exiting.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: Top-level subcommands: ``rmp NAME ...``, one module each.
COMMANDS = ("list", "run", "check", "figure", "robot")
#: Benchmark subcommands: ``rmp bench NAME ...``, one module each.
BENCH_COMMANDS = ("bench_step", "bench_suite")

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _load(name: str):
    try:
        return importlib.import_module(f"scenarios.commands.{name}")
    except ModuleNotFoundError as error:
        if error.name == f"scenarios.commands.{name}":
            return None  # not built yet
        raise


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``rmp`` with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="rmp",
        description="Riemannian Motion Policies on Pinocchio and MuJoCo, composed as policy centroids.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        module = _load(name)
        if module is not None:
            module.register(sub)
    bench = sub.add_parser("bench", help="benchmarks: per-step timings and scenario suites")
    bench_sub = bench.add_subparsers(dest="bench_command", metavar="BENCH")
    for name in BENCH_COMMANDS:
        module = _load(name)
        if module is not None:
            module.register(bench_sub)
    bench.set_defaults(func=lambda args: _usage(bench))
    parser.set_defaults(func=lambda args: _usage(parser))
    return parser


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return EXIT_BAD_INPUT


def main(argv: list[str] | None = None) -> int:
    """Run ``rmp`` with ``argv`` (default ``sys.argv[1:]``) and return its exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse exits 2 on bad usage, 0 on --help
        return int(exit_.code or 0)
    if args.command in ("run", "bench", "figure"):
        from rmp.kernels.jit import COLD_CACHE

        if COLD_CACHE:
            print("compiling the control kernels (first use after an install or edit)", file=sys.stderr)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
