"""Run metrics: what ``rmp run`` reports and ``--json`` prints, computed from the recorded time series.

- ``success``: every target reached and held in order, and no robot-obstacle contact with penetration;
- ``time_to_target_s``: simulated time the last target was first reached [s] (``None`` if not);
- ``final_position_error_m``: tool position error to the active (or last) target at the end [m];
- ``final_orientation_error_rad``: same for orientation [rad] (``None`` when no target asks for one);
- ``min_clearance_m``: minimum distance between the robot's control spheres and the obstacles the controller
  is given (for a camera scenario: the clouds it saw) [m] (``None`` without obstacles);
- ``min_true_clearance_m``: minimum distance between the robot's collision meshes (convex hulls) and the
  world's true obstacles, by coal, checked every few control steps [m] (``None`` without obstacles);
- ``collisions``: number of contact episodes (steps where a MuJoCo robot-obstacle contact with penetration
  begins);
- ``obstacle_strikes``: those of the contact episodes that a moving obstacle made against an arm that was
  not moving toward it (:mod:`scenarios.strikes`; 0 without moving obstacles);
- ``joint_limit_violations``: control steps with at least one joint outside its position limits;
- ``max_velocity_ratio``: ``max_t max_i |v_i| / v_max_i``;
- ``control_step_us_median``, ``control_step_us_p99``: wall time of ``flow.step`` [us];
- ``real_time_factor``: simulated time / wall time of the loop (> 1 is faster than real time); the set-up
  (flow, simulator, the cameras' OpenGL context) is not in the loop, everything each step does is.
"""

from __future__ import annotations

import numpy as np

METRIC_KEYS = (
    "success",
    "time_to_target_s",
    "final_position_error_m",
    "final_orientation_error_rad",
    "min_clearance_m",
    "min_true_clearance_m",
    "collisions",
    "obstacle_strikes",
    "joint_limit_violations",
    "max_velocity_ratio",
    "control_step_us_median",
    "control_step_us_p99",
    "real_time_factor",
)


def contact_episodes(in_contact: np.ndarray) -> int:
    """Count rising edges of a boolean per-step contact series."""
    flags = np.asarray(in_contact, dtype=bool)
    if flags.size == 0:
        return 0
    return int(flags[0]) + int(np.sum(flags[1:] & ~flags[:-1]))


def limit_violations(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray, tol: float = 1e-6) -> int:
    """Count rows of ``q`` (T, nq) with any joint outside ``[q_min - tol, q_max + tol]``."""
    q = np.asarray(q, dtype=float).reshape(-1, len(q_min))
    return int(np.sum(np.any((q < q_min - tol) | (q > q_max + tol), axis=1)))


def _finite_or_none(value) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if np.isfinite(value) else None


def summarize(
    *,
    series: dict[str, np.ndarray],
    robot,
    done: bool,
    time_to_target_s: float | None,
    final_position_error_m: float,
    final_orientation_error_rad: float | None,
    wall_s: float,
    sim_s: float,
    obstacle_strikes: int = 0,
) -> dict:
    """Return the metrics dict (keys :data:`METRIC_KEYS`, in that order) of one run."""
    collisions = contact_episodes(series["contact"])
    clearance = series["clearance"]
    min_clearance = float(np.min(clearance)) if clearance.size else np.inf
    true = series.get("true_clearance", np.zeros(0))
    true = true[np.isfinite(true)]
    v = series["v"]
    ratio = float(np.max(np.abs(v) / robot.v_max)) if v.size else 0.0
    step_us = series["step_us"]
    metrics = {
        "success": bool(done and collisions == 0),
        "time_to_target_s": _finite_or_none(time_to_target_s),
        "final_position_error_m": float(final_position_error_m),
        "final_orientation_error_rad": _finite_or_none(final_orientation_error_rad),
        "min_clearance_m": _finite_or_none(min_clearance),
        "min_true_clearance_m": float(np.min(true)) if true.size else None,
        "collisions": collisions,
        "obstacle_strikes": int(obstacle_strikes),
        "joint_limit_violations": limit_violations(series["q"], robot.q_min, robot.q_max),
        "max_velocity_ratio": ratio,
        "control_step_us_median": float(np.nanmedian(step_us)) if np.isfinite(step_us).any() else None,
        "control_step_us_p99": float(np.nanpercentile(step_us, 99)) if np.isfinite(step_us).any() else None,
        "real_time_factor": float(sim_s / wall_s) if wall_s > 0 else None,
    }
    assert tuple(metrics) == METRIC_KEYS
    return metrics
