"""``rmp bench step``: median and p90 microseconds per ``flow.step`` on the Panda."""

from __future__ import annotations

import argparse
import json


def register(subparsers) -> None:
    """Add ``step`` to the ``bench`` subparsers."""
    parser = subparsers.add_parser(
        "step",
        help="time flow.step on the Panda (per-step microseconds, scaling with obstacles)",
        description=(
            "Time flow.step on the Panda: target + joint limits + damping ('reach'); 'reach' plus a barrier "
            "on a user node, with J_dot given and by its default difference ('reach_node', 'reach_node_fd'); "
            "'reach' plus collision "
            "avoidance of every control sphere against 1, 5, 10, 20 and 50 sphere obstacles ('reach_avoid'), "
            "with each resolver; Pinocchio's kinematics pass alone ('kinematics') as the floor; one pillar "
            "as a box ('reach_box'), a point cloud of 1k/10k/100k points ('reach_cloud') and a mesh of "
            "1k/10k triangles ('reach_mesh'), the cost of a new 100k-point frame ('cloud_update'); and the "
            "Wasserstein resolver with 1, 2 and 4 stochastic leaves and K = 16, 32, 64 samples "
            "('wasserstein_S' rows, K in the samples column); Flow.step_batch on the 'reach_avoid' flow "
            "with 5 obstacles for B = 1, 16, 64, 256 states per call ('batch' rows: per-state microseconds, "
            "B in the batch column, the speedup over single steps; 'batch_threads' with one thread per "
            "core for B = 256, 1024, 4096); 'reach' plus self-collision avoidance "
            "near home and near self-contact, culled and on every pair ('self_collision', "
            "'self_collision_near', 'self_collision_coal', 'self_collision_coal_near'); the flows the trap "
            "and clutter suites run for each Wasserstein method ('suite_METHOD'), and one solve of the "
            "posture proposal's IK postures ('posture_solve', the IK starts in the samples column)."
        ),
    )
    parser.add_argument("--calls", type=int, default=2000, help="timed calls per case (default 2000)")
    parser.add_argument(
        "--json",
        action="store_true",
        help="print a JSON list of {case, resolver, obstacles, median_us, p90_us} (+ batch, speedup)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the table (or JSON); 0 on success, 2 on bad input."""
    import sys

    from scenarios import step_bench

    if args.calls < 10:
        print(f"rmp bench step: --calls must be >= 10 (got {args.calls})", file=sys.stderr)
        return 2
    rows = []
    if not args.json:
        print(table_line(None))
    for row in step_bench.run(calls=args.calls):
        rows.append(row)
        if not args.json:
            print(table_line(row), flush=True)
    if args.json:
        print(json.dumps([row.as_dict() for row in rows], indent=2))
    return 0


def table_line(row) -> str:
    """One line of the table: the header for ``None``, else the row; the case column fits every case name."""
    from scenarios import step_bench

    width = 2 + max(len(f"suite_{method}") for method in step_bench.SUITE_METHODS)  # the longest case name
    if row is None:
        return (
            f"{'case':<{width}}{'resolver':<15}{'obstacles':>10}{'samples':>8}{'median us':>12}{'p90 us':>10}"
            f"{'batch':>7}{'speedup':>9}"
        )
    return (
        f"{row.case:<{width}}{row.resolver:<15}{row.obstacles:>10}{row.samples or '-':>8}"
        f"{row.median_us:>12.1f}{row.p90_us:>10.1f}{row.batch or '-':>7}"
        f"{'-' if row.speedup is None else f'{row.speedup:.1f}x':>9}"
    )
