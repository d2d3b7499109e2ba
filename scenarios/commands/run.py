"""``rmp run SCENARIO``: simulate one scenario, print what happened, optionally save series, plots, views.

Exit status: 0 the scenario succeeded, 1 it ran but failed (target missed, collision, controller error),
2 bad input (nothing is written), 130 interrupted by Ctrl-C (what ran is written to ``--out``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from scenarios.errors import ScenarioError
from scenarios.output import jsonable
from scenarios.robot_source import label, load_robot

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


def register(subparsers) -> None:
    """Add ``run`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "run",
        help="simulate a scenario and report its metrics",
        description=(
            "Simulate a scenario (a built-in name from 'rmp list', or a TOML file) in MuJoCo under RMP "
            "control and print a summary. Exit status: 0 success, 1 ran but failed (target missed or "
            "collision), 2 bad input, 130 interrupted."
        ),
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="built-in scenario name or path to a .toml file")
    parser.add_argument(
        "--resolver", metavar="NAME", help="resolver replacing the scenario's (see 'rmp list')"
    )
    parser.add_argument("--seed", type=int, metavar="N", help="seed replacing the scenario's")
    parser.add_argument(
        "--duration", type=float, metavar="S", help="simulated duration [s] replacing the scenario's"
    )
    parser.add_argument(
        "--config", metavar="FILE.yaml", help="RMPflow configuration file (Isaac Sim / Lula layout)"
    )
    parser.add_argument(
        "--actuation",
        choices=("torque", "position"),
        help="replace the scenario's actuation: exact torques, or position servos tracking the controller",
    )
    parser.add_argument("--json", action="store_true", help="print only the metrics as one JSON object")
    parser.add_argument("--out", metavar="DIR", help="write series.npz and summary.json (and plots) to DIR")
    parser.add_argument(
        "--plot", action="store_true", help="write PNG plots to --out DIR (default out/SCENARIO)"
    )
    parser.add_argument("--viz", action="store_true", help="show the run live in a meshcat viewer")
    parser.add_argument(
        "--speed", type=float, default=1.0, metavar="X", help="live viewer speed factor (default 1)"
    )
    parser.add_argument("--record", metavar="FILE.html", help="record the run to a self-contained HTML file")
    parser.add_argument("--snapshot", metavar="FILE.png", help="render a PNG of the final state (or at --at)")
    parser.add_argument("--at", type=float, metavar="T", help="simulated time [s] of --snapshot")
    parser.add_argument(
        "--trace",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="--snapshot: draw the tool's path up to the shown time (default on)",
    )
    parser.add_argument(
        "--ghosts", type=int, metavar="N", help="--snapshot: N translucent poses along the path (default 3)"
    )
    parser.set_defaults(func=run)


def _bad(lines: list[str]) -> int:
    for line in lines:
        print(line, file=sys.stderr)
    return EXIT_BAD_INPUT


def _option_problems(args: argparse.Namespace) -> list[str]:
    found = []
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        found.append(f"--duration: must be a positive number of seconds (got {args.duration})")
    if args.seed is not None and args.seed < 0:
        found.append(f"--seed: must be >= 0 (got {args.seed})")
    if not (math.isfinite(args.speed) and args.speed > 0):
        found.append(f"--speed: must be > 0 (got {args.speed})")
    if args.at is not None:
        if not (math.isfinite(args.at) and args.at >= 0):
            found.append(f"--at: must be a time >= 0 s (got {args.at})")
        if args.snapshot is None:
            found.append("--at: only applies with --snapshot FILE.png")
    for flag, value in (("--trace", args.trace), ("--ghosts", args.ghosts)):
        if value is not None and args.snapshot is None:
            found.append(f"{flag}: only applies with --snapshot FILE.png")
    if args.ghosts is not None and not 0 <= args.ghosts <= 12:
        found.append(f"--ghosts: must be 0 to 12 poses (got {args.ghosts})")
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        found.append(f"--out: {args.out} exists and is not a folder")
    for flag, value, suffix in (("--record", args.record, ".html"), ("--snapshot", args.snapshot, ".png")):
        if value is not None and not value.lower().endswith(suffix):
            found.append(f"{flag}: expected a {suffix} file (got {value})")
        if value is not None and not Path(value).parent.exists():
            found.append(f"{flag}: folder {Path(value).parent} does not exist")
    return found


def _observers(args: argparse.Namespace) -> list:
    observers = []
    if args.viz:
        try:
            from viz.live import LiveViewer

            observers.append(LiveViewer(speed=args.speed))
        except Exception as error:  # noqa: BLE001 - the run goes on headless
            print(
                f"warning: live viewer unavailable ({type(error).__name__}: {error}); running headless",
                file=sys.stderr,
            )
    if args.record:
        try:
            from viz.record import HtmlRecorder

            observers.append(HtmlRecorder(args.record))
        except Exception as error:  # noqa: BLE001
            print(
                f"warning: recorder unavailable ({type(error).__name__}: {error}); not recording",
                file=sys.stderr,
            )
    return observers


def run(args: argparse.Namespace) -> int:
    """Validate, simulate, report; return the exit status (see module docstring)."""
    from scenarios.build import build_flow
    from scenarios.rmpflow_config import read_config, with_config
    from scenarios.schema import load_scenario
    from scenarios.validate import check_scenario

    problems = _option_problems(args)
    try:
        scenario = load_scenario(args.scenario, check_robot=False)
        check_scenario(scenario, _label(args.scenario), resolver=args.resolver)
        config, config_problems = read_config(args.config, load_robot(scenario.robot))
        if config_problems:
            return _bad([*config_problems, *problems])
        scenario = with_config(scenario, config, args.resolver)
        setup = build_flow(scenario, resolver=args.resolver, seed=args.seed)
    except ScenarioError as error:
        return _bad([*error.lines(), *problems])
    if problems:
        return _bad(problems)

    from scenarios.runner import run_scenario

    result = run_scenario(
        scenario,
        seed=args.seed,
        duration=args.duration,
        observers=_observers(args),
        setup=setup,
        actuation=args.actuation,
    )
    out_dir = Path(args.out) if args.out else (Path("out") / scenario.name if args.plot else None)
    if out_dir is not None:
        _write_outputs(result, out_dir, plots=args.plot)
    if args.snapshot:
        _snapshot(result, setup, args)
    if args.json:
        print(json.dumps(jsonable(result.metrics)))
    else:
        print(summary_text(result))
        if out_dir is not None:
            print(f"  wrote {out_dir}/")
    if result.interrupted:
        print("interrupted: stopped early, wrote what ran", file=sys.stderr)
        return EXIT_INTERRUPTED
    if result.error:
        print(f"error: {result.error}", file=sys.stderr)
    return EXIT_OK if result.metrics["success"] else EXIT_FAILED


def _label(source: str) -> str:
    from scenarios.catalog import read_source

    return read_source(source)[1]


def summary_document(result) -> dict:
    """Return the ``summary.json`` contents: scenario, resolver, seed, status and the metrics."""
    return {
        "scenario": result.scenario.name,
        "robot": label(result.scenario.robot),
        "resolver": result.resolver,
        "seed": result.seed,
        "expect": result.scenario.expect,
        "interrupted": result.interrupted,
        "error": result.error,
        "targets_done": result.extra.get("targets_done"),
        "targets": len(result.scenario.targets),
        "metrics": result.metrics,
    }


def _write_outputs(result, out_dir: Path, *, plots: bool) -> None:
    from scenarios.output import write_json, write_npz

    out_dir.mkdir(parents=True, exist_ok=True)
    write_npz(out_dir / "series.npz", result.series)
    write_json(out_dir / "summary.json", summary_document(result))
    if plots:
        from scenarios.plots import write_plots

        write_plots(result, out_dir)


def _snapshot(result, setup, args: argparse.Namespace) -> None:
    path, at = args.snapshot, args.at
    try:
        from viz.overlay import motion
        from viz.snapshot import render_png

        q = (
            result.q_at(at)
            if at is not None
            else result.series["q"][-1]
            if len(result.series["q"])
            else setup.q0
        )
        t = at if at is not None else (float(result.series["t"][-1]) if len(result.series["t"]) else 0.0)
        obstacles = [
            prim.moved(setup.motions[i].position(t)) if i in setup.motions else prim
            for i, prim in enumerate(setup.obstacles)
        ]
        cloud = result.extra.get("camera_cloud")
        extra = {} if cloud is None else {"points": cloud.points}  # a depth camera's last cloud
        series = result.series
        shown = motion(
            series["t"], series["q"], series["ee_position"], t, 3 if args.ghosts is None else args.ghosts
        )
        extra["trace"] = shown.trace if args.trace is not False else None
        extra["ghosts"] = shown.ghosts
        extra["targets"] = [goal.position for goal in setup.goals]
        render_png(setup.robot, q, obstacles, path, width=640, height=480, **extra)
    except Exception as error:  # noqa: BLE001 - a snapshot is a bonus, never fatal
        print(f"warning: snapshot unavailable ({type(error).__name__}: {error})", file=sys.stderr)


def _mm(value: float | None) -> str:
    return "n/a" if value is None else f"{1000 * value:.1f} mm"


def summary_text(result) -> str:
    """Return a few lines saying what happened in a run."""
    m, s = result.metrics, result.scenario
    status = "SUCCESS" if m["success"] else "FAILED"
    lines = [f"{s.name} ({label(s.robot)}, {result.resolver}, seed {result.seed}): {status}"]
    done, total = result.extra.get("targets_done", 0), len(s.targets)
    if m["time_to_target_s"] is not None:
        lines.append(
            f"  reached {'the target' if total == 1 else f'all {total} targets'} at "
            f"{m['time_to_target_s']:.3f} s; final error {_mm(m['final_position_error_m'])}"
        )
    else:
        lines.append(f"  reached {done} of {total} target(s); final error {_mm(m['final_position_error_m'])}")
    if m["final_orientation_error_rad"] is not None:
        lines[-1] += f", {m['final_orientation_error_rad']:.3f} rad"
    lines.append(
        f"  min clearance {_mm(m['min_clearance_m'])} (control spheres), "
        f"true {_mm(m.get('min_true_clearance_m'))} (collision meshes, coal)"
    )
    lines.append(
        f"  {m['collisions']} collision(s), "
        f"{m['joint_limit_violations']} joint-limit violation(s), max |v|/v_max {m['max_velocity_ratio']:.2f}"
    )
    if m["control_step_us_median"] is not None:
        lines.append(
            f"  control step {m['control_step_us_median']:.0f} us median, "
            f"{m['control_step_us_p99']:.0f} us p99; "
            f"{m['real_time_factor']:.2f}x real time"
        )
    if s.expect == "stall":
        lines.append("  (a trap scenario: the deterministic resolver is expected to stall here)")
    return "\n".join(lines)
