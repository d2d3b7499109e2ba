"""Scenario suites: seeded generators of random scenarios, and running many of them in parallel.

A generator ``(n, seed, robot) -> list[Scenario]`` is registered under a name in :data:`GENERATORS` with
:func:`generator`. Scenario ``i`` of a suite depends only on ``(seed, i)``: the first ``n`` scenarios of a
larger suite are the same.

``reach-avoid``: the target is the tool position of a random configuration (so it is reachable, up to
self-collision), drawn within the joint limits shrunk by 10 % and kept if it lies in a comfortable workspace
shell at least 0.35 m from the start tool position; one to three spheres or boxes sit near the straight
segment from the start tool position to the target, each clear of the target and of the robot at its start
configuration. These lengths are laid out for arms whose tool reaches at least :data:`REFERENCE_REACH_M`
from the base axis (:func:`horizontal_reach`); for a smaller arm every length of the generator (shell,
distances, obstacle sizes and clearances) is multiplied by :func:`workspace_scale`, ``reach /
REFERENCE_REACH_M``, so a 0.4 m arm gets the same kind of problem as the xArm7. The random draws do not
depend on the scale. A run lasts 4 s, times :func:`duration_scale` for an arm with slow joints.
With ``obstacle_speed_mps > 0`` every obstacle also moves (:func:`scenarios.moving.add_motion`): it
sweeps back and forth across the path at up to that speed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from scenarios.generators import (  # noqa: F401 (REFERENCE_REACH_M, horizontal_reach: re-exported)
    GENERATORS,
    REFERENCE_REACH_M,
    generator,
    horizontal_reach,
    start_clearance,
    workspace_scale,
)
from scenarios.generators import robot_geometry as _robot_geometry
from scenarios.obstacles import point_distance
from scenarios.robot_source import load_robot
from scenarios.schema import RobotFile, Scenario

REFERENCE_JOINT_SPEED = 2.0
"""Median joint velocity limit [rad/s] for which a ``reach-avoid`` run lasts 4 s (longer for slower arms)."""


def duration_scale(robot: str | RobotFile) -> float:
    """Return the factor on the ``reach-avoid`` duration: ``max(1, 2 rad/s / median joint velocity limit)``.

    An arm whose joints are slower than :data:`REFERENCE_JOINT_SPEED` (the Kinova Jaco's 0.63-0.84 rad/s, the
    SO-ARM100's 1 rad/s) needs proportionally longer for the same motion; faster arms keep 4 s.
    """
    return max(1.0, REFERENCE_JOINT_SPEED / float(np.median(load_robot(robot).v_max)))


class UnknownSuiteError(KeyError):
    """A suite name that is not registered; the message lists the valid ones."""

    def __init__(self, name: str):
        super().__init__(f"unknown suite {name!r}; valid suites: {', '.join(sorted(GENERATORS))}")

    def __str__(self) -> str:
        return self.args[0]


def generate(name: str, n: int, seed: int = 0, robot: str | RobotFile = "panda", **options) -> list[Scenario]:
    """Return the ``n`` scenarios of suite ``name`` for ``seed`` (``robot``: a name, URDF path or table).

    ``options`` go to the generator (``obstacle_speed_mps`` of ``reach-avoid``).

    Raises:
        UnknownSuiteError: ``name`` is not in :data:`GENERATORS`.

    """
    if name not in GENERATORS:
        raise UnknownSuiteError(name)
    return GENERATORS[name](n, seed, robot, **options)


def _tool_position(robot, q: np.ndarray, frame_id: int) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[frame_id].translation.copy()


def _reachable_target(
    robot, rng: np.random.Generator, start: np.ndarray, frame_id: int, scale: float = 1.0
) -> np.ndarray:
    low, high = np.maximum(robot.q_min, -np.pi), np.minimum(robot.q_max, np.pi)  # continuous: one turn
    middle, half = 0.5 * (low + high), 0.5 * (high - low)
    for _ in range(1000):
        q = middle + 0.9 * half * rng.uniform(-1.0, 1.0, robot.nq)
        p = _tool_position(robot, q, frame_id)
        radial, height = float(np.hypot(p[0], p[1])) / scale, p[2] / scale
        far = np.linalg.norm(p - start) >= 0.35 * scale
        if 0.35 <= radial <= 0.7 and 0.12 <= height <= 0.7 and p[0] > 0.0 and far:
            return p
    raise RuntimeError("no target found in the workspace shell after 1000 draws")


def _obstacle(
    rng, start, target, body_points, robot: str | RobotFile = "panda", scale: float = 1.0
) -> dict | None:
    segment = target - start
    s = rng.uniform(0.35, 0.65)
    direction = rng.normal(size=3)
    direction -= direction.dot(segment) / segment.dot(segment) * segment
    direction /= np.linalg.norm(direction)
    center = start + s * segment + scale * rng.uniform(0.0, 0.05) * direction
    size = scale * float(rng.uniform(0.03, 0.06))
    if rng.uniform() < 0.5:
        spec = {"type": "sphere", "center": center.round(4).tolist(), "radius": round(size, 4)}
        from rmp.geometry import Sphere

        primitive = Sphere(center.round(4), round(size, 4))
        extent = size
    else:
        half = np.full(3, round(size * 0.8, 4))
        spec = {"type": "box", "center": center.round(4).tolist(), "half_extents": half.tolist()}
        from rmp.geometry import Box

        primitive = Box(center.round(4), half)
        extent = float(np.linalg.norm(half))
    if center[2] - extent < 0.03 * scale:  # above the floor
        return None
    if point_distance(primitive, target) < 0.12 * scale:
        return None
    if min(point_distance(primitive, p) for p in body_points) < 0.12 * scale:
        return None
    if start_clearance(robot, [primitive]) < 0.03 * scale:  # the control spheres, which reach past the links
        return None
    return spec


@generator("reach-avoid")
def reach_avoid(
    n: int, seed: int = 0, robot: str | RobotFile = "panda", obstacle_speed_mps: float = 0.0
) -> list[Scenario]:
    """Random feasible reach/avoid scenarios (module docstring); obstacles move at up to a speed [m/s]."""
    model = load_robot(robot)
    start, body_points, frame_id = _robot_geometry(robot)
    scale = workspace_scale(robot)
    out = []
    for i in range(n):
        rng = np.random.default_rng([seed, i])
        obstacles: list[dict] = []
        while not obstacles:  # a target where no obstacle fits near the path is drawn again
            target = _reachable_target(model, rng, start, frame_id, scale)
            wanted = int(rng.integers(1, 4))
            for _ in range(50):
                if len(obstacles) == wanted:
                    break
                spec = _obstacle(rng, start, target, body_points, robot, scale)
                if spec is not None:
                    obstacles.append(spec)
        if obstacle_speed_mps > 0.0:
            from scenarios.moving import add_motion

            obstacles = add_motion(obstacles, target, robot, obstacle_speed_mps, [seed, i])
        out.append(
            Scenario.model_validate(
                {
                    "name": f"reach-avoid-{seed}-{i}",
                    "description": f"random reach/avoid {i} of seed {seed}",
                    "robot": robot,
                    "targets": [{"position": target.round(4).tolist()}],
                    "obstacles": obstacles,
                    "duration_s": round(4.0 * duration_scale(robot), 2),
                    "seed": seed,
                    "tags": ["suite", "reach-avoid"],
                }
            )
        )
    return out


# ---------------------------------------------------------------------------------------------------------
# Running a suite


def run_suite(
    scenarios: Sequence[Scenario],
    *,
    resolver: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> list[dict]:
    """Run every scenario in parallel over ``workers`` processes (default: all cores); return their metrics.

    Results come back in the order of ``scenarios``, each ``{"name", "error", **metrics}``. A tqdm progress
    bar goes to stderr when ``progress``. (``rmp bench suite`` runs the same way through
    :func:`scenarios.sweep.sweep`, which also records rows and runs on other executors.)
    """
    from scenarios.executors import LocalExecutor
    from scenarios.jobs import make_jobs
    from scenarios.metrics import METRIC_KEYS
    from scenarios.rmpflow_config import with_config
    from scenarios.sweep import sweep

    jobs = make_jobs([with_config(s, None, resolver) for s in scenarios], "", 0)
    rows, _ = sweep(jobs, LocalExecutor(workers), None, progress=progress)
    return [{"name": r["scenario"], "error": r["error"], **{k: r[k] for k in METRIC_KEYS}} for r in rows]


def aggregate(rows: Sequence[dict]) -> dict:
    """Suite numbers: success and collision rates, median time to target, minimum clearance, median step.

    Also the safety numbers: ``collisions`` (contact episodes, all runs), ``obstacle_strikes`` (those of them
    that a moving obstacle made against an arm not moving toward it, :mod:`scenarios.strikes`),
    ``joint_limit_violations`` (control steps outside the limits, all runs) and ``max_velocity_ratio``
    (``max |v_i| / v_max_i`` over all runs);
    and the speed of the runs: ``median_real_time_factor`` and ``min_real_time_factor`` (simulated time over
    the wall time of each run's loop; ``None`` when no row has one).
    """
    n = len(rows)
    times = [r["time_to_target_s"] for r in rows if r["success"] and r["time_to_target_s"] is not None]
    clearances = [r["min_clearance_m"] for r in rows if r["min_clearance_m"] is not None]
    steps = [r["control_step_us_median"] for r in rows if r["control_step_us_median"] is not None]
    speeds = [r["real_time_factor"] for r in rows if r.get("real_time_factor") is not None]
    return {
        "runs": n,
        "success_rate": sum(bool(r["success"]) for r in rows) / n if n else None,
        "collision_rate": sum(r["collisions"] > 0 for r in rows) / n if n else None,
        "median_time_to_target_s": float(np.median(times)) if times else None,
        "min_clearance_m": float(np.min(clearances)) if clearances else None,
        "median_control_step_us": float(np.median(steps)) if steps else None,
        "collisions": int(sum(r.get("collisions", 0) for r in rows)),
        "obstacle_strikes": int(sum(r.get("obstacle_strikes") or 0 for r in rows)),
        "joint_limit_violations": int(sum(r.get("joint_limit_violations", 0) for r in rows)),
        "max_velocity_ratio": max(
            (r["max_velocity_ratio"] for r in rows if "max_velocity_ratio" in r), default=None
        ),
        "median_real_time_factor": float(np.median(speeds)) if speeds else None,
        "min_real_time_factor": float(np.min(speeds)) if speeds else None,
    }


# the traps and clutter generators register themselves in GENERATORS
import scenarios.clutter  # noqa: E402, F401
import scenarios.traps  # noqa: E402, F401
