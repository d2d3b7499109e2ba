"""``rmp bench suite ... --plot FILE.png``: one picture of a suite's runs, per method (matplotlib, Agg).

Three panels share the methods (one row each, in the order they ran):

- success: the share of runs that reached every target without a collision [%], and the share with a
  collision in red;
- clearance: every run's minimum clearance [mm] of the control spheres (one dot per run, red below zero),
  with the median marked;
- time to target: the distribution over the successful runs [s] (a box plot: quartiles, whiskers at 1.5
  IQR, and the runs beyond as dots).

The picture is 1000 px wide. The output path is checked before the suite runs (:func:`plot_problem`), so a
bad one fails fast and writes nothing.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

WIDTH_IN, DPI = 10.0, 100
SUCCESS_COLOR, COLLISION_COLOR, CLEARANCE_COLOR, TIME_COLOR = "#3a7bd5", "#d64541", "#6c5ce7", "#20a060"


def plot_problem(path: str | None) -> str | None:
    """A line saying why ``path`` cannot take the plot (suffix, folder, a directory there), or ``None``."""
    if path is None:
        return None
    target = Path(path)
    if target.suffix.lower() != ".png":
        return f"--plot: expected a .png file (got {path})"
    folder = target.parent
    if not folder.is_dir():
        return f"--plot: folder {folder} does not exist"
    if target.is_dir():
        return f"--plot: {path} is a folder"
    if not os.access(folder, os.W_OK):
        return f"--plot: folder {folder} is not writable"
    return None


def _methods(rows: Sequence[dict]) -> list[str]:
    seen: dict[str, None] = {}
    for row in rows:
        seen.setdefault(str(row.get("method") or row.get("resolver")), None)
    return list(seen)


def write_suite_plot(rows: Sequence[dict], path: str | os.PathLike, title: str) -> Path:
    """Draw the suite's ``rows`` (one dict per run, the columns of the results table) to a PNG at ``path``.

    Written atomically (:func:`scenarios.output.write_bytes`). Returns the path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scenarios.output import write_bytes

    methods = _methods(rows)
    by_method = {m: [r for r in rows if str(r.get("method") or r.get("resolver")) == m] for m in methods}
    height = 1.6 + 0.42 * len(methods)
    fig, axes = plt.subplots(
        1, 3, figsize=(WIDTH_IN, height), sharey=True, gridspec_kw={"width_ratios": [1.0, 1.2, 1.2]}
    )
    y = np.arange(len(methods))[::-1]
    success = [100.0 * np.mean([bool(r["success"]) for r in by_method[m]]) for m in methods]
    collided = [100.0 * np.mean([(r.get("collisions") or 0) > 0 for r in by_method[m]]) for m in methods]
    ax = axes[0]
    ax.barh(y, success, color=SUCCESS_COLOR, height=0.6)
    ax.barh(y, collided, color=COLLISION_COLOR, height=0.3)
    for yi, value, m in zip(y, success, methods, strict=True):
        ax.text(value + 2, yi, f"{value:.0f}% of {len(by_method[m])}", va="center", fontsize=8)
    ax.set_xlim(0, 140)
    ax.set_xticks([0, 25, 50, 75, 100])
    ax.set_yticks(y, methods)
    ax.set_xlabel("runs [%]")
    ax.set_title("success (red: collided)", fontsize=10)

    ax = axes[1]
    rng = np.random.default_rng(0)
    for yi, m in zip(y, methods, strict=True):
        values = [r["min_clearance_m"] for r in by_method[m] if r.get("min_clearance_m") is not None]
        values = 1000.0 * np.array([v for v in values if np.isfinite(v)])
        if not len(values):
            continue
        jitter = yi + rng.uniform(-0.18, 0.18, len(values))
        colors = np.where(values < 0.0, COLLISION_COLOR, CLEARANCE_COLOR)
        ax.scatter(values, jitter, s=9, c=colors, alpha=0.7, linewidths=0)
        ax.plot([np.median(values)] * 2, [yi - 0.3, yi + 0.3], color="black", linewidth=1.5)
    ax.axvline(0.0, color=COLLISION_COLOR, linewidth=0.8)
    ax.set_xlabel("minimum clearance [mm] (| median)")
    ax.set_title("clearance", fontsize=10)

    ax = axes[2]
    times = [
        [
            r["time_to_target_s"]
            for r in by_method[m]
            if r["success"] and r.get("time_to_target_s") is not None
        ]
        for m in methods
    ]
    filled = [k for k, t in enumerate(times) if t]
    if filled:
        box = ax.boxplot(
            [times[k] for k in filled],
            positions=[y[k] for k in filled],
            orientation="horizontal",
            widths=0.5,
            patch_artist=True,
            manage_ticks=False,
            flierprops={"markersize": 3},
            medianprops={"color": "black"},
        )
        for patch in box["boxes"]:
            patch.set(facecolor=TIME_COLOR, alpha=0.5)
    else:
        ax.text(0.5, 0.5, "no successful run", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel("time to target [s] (successful runs)")
    ax.set_title("time to target", fontsize=10)
    for ax in axes:
        ax.grid(axis="x", alpha=0.3)
    axes[0].set_ylim(-0.6, len(methods) - 0.4)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    plt.close(fig)
    return write_bytes(Path(path), buffer.getvalue())
