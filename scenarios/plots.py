"""PNG plots of a run (matplotlib, Agg backend; imported only by this module).

- ``tool_error.png``: tool position error [m] (and orientation error [rad] when asked) and clearance [m]
  against simulated time, with the tolerances and the active target;
- ``joints.png``: every joint against its position limits.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from scenarios.output import write_bytes


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    return write_bytes(path, buffer.getvalue())


def write_plots(result, out_dir: str | Path) -> list[Path]:
    """Write ``tool_error.png`` and ``joints.png`` of ``result`` into ``out_dir``; return their paths."""
    plt = _pyplot()
    out_dir = Path(out_dir)
    series, scenario = result.series, result.scenario
    t = series["t"]
    robot_limits = _limits(scenario.robot)
    paths = []

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax = axes[0]
    ax.plot(t, series["position_error"], label="position error [m]")
    ax.axhline(scenario.tolerance.position_m, color="gray", linestyle="--", linewidth=0.8, label="tolerance")
    if any(target.has_orientation for target in scenario.targets):
        ax.plot(t, series["orientation_error"], label="orientation error [rad]")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_ylabel("tool error")
    ax.set_title(f"{scenario.name}: {result.resolver}, seed {result.seed}")
    ax.legend(loc="upper right")
    ax = axes[1]
    clearance = series["clearance"]
    if np.isfinite(clearance).any():
        ax.plot(t, clearance, label="clearance [m]")
        ax.axhline(0.0, color="red", linewidth=0.8)
        if series["contact"].any():
            ax.fill_between(
                t,
                0,
                1,
                where=series["contact"],
                transform=ax.get_xaxis_transform(),
                color="red",
                alpha=0.2,
                label="contact",
            )
        ax.legend(loc="upper right")
    else:
        ax.text(0.5, 0.5, "no obstacles", transform=ax.transAxes, ha="center", va="center")
    ax.set_ylabel("clearance [m]")
    ax.set_xlabel("time [s]")
    fig.tight_layout()
    paths.append(_save(fig, out_dir / "tool_error.png"))
    plt.close(fig)

    q = series["q"]
    n = q.shape[1] if q.ndim == 2 else 0
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.4 * max(n, 1) + 0.6), sharex=True, squeeze=False)
    for i in range(n):
        ax = axes[i, 0]
        ax.plot(t, q[:, i])
        low, high = robot_limits[0][i], robot_limits[1][i]
        for bound in (low, high):
            if np.isfinite(bound):  # a continuous joint has none
                ax.axhline(bound, color="red", linestyle="--", linewidth=0.8)
        ax.set_ylabel(f"q{i + 1} [rad]")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{scenario.name}: joints and their limits")
    fig.tight_layout()
    paths.append(_save(fig, out_dir / "joints.png"))
    plt.close(fig)
    return paths


def _limits(robot_spec) -> tuple[np.ndarray, np.ndarray]:
    from scenarios.robot_source import load_robot

    robot = load_robot(robot_spec)
    return robot.q_min, robot.q_max
