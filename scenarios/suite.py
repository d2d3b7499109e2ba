"""Scenario suites: seeded generators of random scenarios, and running many of them in parallel.

A generator ``(n, seed, robot) -> list[Scenario]`` is registered under a name in :data:`GENERATORS` with
:func:`generator`. Scenario ``i`` of a suite depends only on ``(seed, i)``: the first ``n`` scenarios of a
larger suite are the same.

``reach-avoid``: the target is the tool position of a random configuration (so it is reachable, up to
self-collision), drawn within the joint limits shrunk by 10 % and kept if it lies in a comfortable workspace
shell at least 0.35 m from the start tool position; one to three spheres or boxes sit near the straight
segment from the start tool position to the target, each clear of the target and of the robot at its start
configuration.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import sys
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

import robots
from scenarios.obstacles import point_distance
from scenarios.schema import Scenario

GENERATORS: dict[str, Callable[..., list[Scenario]]] = {}


def generator(name: str):
    """Register a suite generator under ``name`` (decorator)."""

    def register(function):
        GENERATORS[name] = function
        return function

    return register


class UnknownSuiteError(KeyError):
    """A suite name that is not registered; the message lists the valid ones."""

    def __init__(self, name: str):
        super().__init__(f"unknown suite {name!r}; valid suites: {', '.join(sorted(GENERATORS))}")

    def __str__(self) -> str:
        return self.args[0]


def generate(name: str, n: int, seed: int = 0, robot: str = "panda") -> list[Scenario]:
    """Return the ``n`` scenarios of suite ``name`` for ``seed``.

    Raises:
        UnknownSuiteError: ``name`` is not in :data:`GENERATORS`.

    """
    if name not in GENERATORS:
        raise UnknownSuiteError(name)
    return GENERATORS[name](n, seed, robot)


@functools.cache
def _robot_geometry(name: str):
    """Tool position and sample points along the links at the home configuration, and the FK data."""
    robot = robots.load(name)
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, robot.home)
    ee = model.getFrameId(robot.ee_frame)
    origins = [data.oMi[j].translation.copy() for j in range(1, model.njoints)]
    origins.append(data.oMf[ee].translation.copy())
    samples = [
        a + s * (b - a) for a, b in zip(origins[:-1], origins[1:], strict=True) for s in np.linspace(0, 1, 6)
    ]
    return data.oMf[ee].translation.copy(), np.array(samples), ee


def _tool_position(robot, q: np.ndarray, frame_id: int) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[frame_id].translation.copy()


def _reachable_target(robot, rng: np.random.Generator, start: np.ndarray, frame_id: int) -> np.ndarray:
    middle, half = 0.5 * (robot.q_min + robot.q_max), 0.5 * (robot.q_max - robot.q_min)
    for _ in range(1000):
        q = middle + 0.9 * half * rng.uniform(-1.0, 1.0, robot.nq)
        p = _tool_position(robot, q, frame_id)
        radial = float(np.hypot(p[0], p[1]))
        if 0.35 <= radial <= 0.7 and 0.12 <= p[2] <= 0.7 and p[0] > 0.0 and np.linalg.norm(p - start) >= 0.35:
            return p
    raise RuntimeError("no target found in the workspace shell after 1000 draws")


def _obstacle(rng, start, target, body_points, robot: str = "panda") -> dict | None:
    segment = target - start
    s = rng.uniform(0.35, 0.65)
    direction = rng.normal(size=3)
    direction -= direction.dot(segment) / segment.dot(segment) * segment
    direction /= np.linalg.norm(direction)
    center = start + s * segment + rng.uniform(0.0, 0.05) * direction
    size = float(rng.uniform(0.03, 0.06))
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
    if center[2] - extent < 0.03:  # above the floor
        return None
    if point_distance(primitive, target) < 0.12:
        return None
    if min(point_distance(primitive, p) for p in body_points) < 0.12:
        return None
    if start_clearance(robot, [primitive]) < 0.03:  # the control spheres, which reach past the link axes
        return None
    return spec


def start_clearance(robot: str, obstacles) -> float:
    """Smallest clearance [m] of ``robot``'s control spheres at its home configuration to ``obstacles``."""
    import rmp

    model = robots.load(robot)
    leaf = rmp.leaves.CollisionAvoidance(list(obstacles))
    rmp.Flow(model, leaves=[leaf, rmp.leaves.Damping()]).step(model.home, np.zeros(model.nv))
    return leaf.last_min_distance


@generator("reach-avoid")
def reach_avoid(n: int, seed: int = 0, robot: str = "panda") -> list[Scenario]:
    """Random feasible reach/avoid scenarios (see the module docstring)."""
    model = robots.load(robot)
    start, body_points, frame_id = _robot_geometry(robot)
    out = []
    for i in range(n):
        rng = np.random.default_rng([seed, i])
        obstacles: list[dict] = []
        while not obstacles:  # a target where no obstacle fits near the path is drawn again
            target = _reachable_target(model, rng, start, frame_id)
            wanted = int(rng.integers(1, 4))
            for _ in range(50):
                if len(obstacles) == wanted:
                    break
                spec = _obstacle(rng, start, target, body_points, robot)
                if spec is not None:
                    obstacles.append(spec)
        out.append(
            Scenario.model_validate(
                {
                    "name": f"reach-avoid-{seed}-{i}",
                    "description": f"random reach/avoid {i} of seed {seed}",
                    "robot": robot,
                    "targets": [{"position": target.round(4).tolist()}],
                    "obstacles": obstacles,
                    "duration_s": 4.0,
                    "seed": seed,
                    "tags": ["suite", "reach-avoid"],
                }
            )
        )
    return out


# ---------------------------------------------------------------------------------------------------------
# Running a suite


def _init_worker(robot: str) -> None:
    import warnings

    warnings.filterwarnings("ignore", message="no control spheres")
    robots.load(robot)  # once per worker


def _run_one(job: tuple[Scenario, str | None]) -> dict:
    from scenarios.runner import run_scenario

    scenario, resolver = job
    result = run_scenario(scenario, resolver=resolver)
    return {"name": scenario.name, "error": result.error, **result.metrics}


def run_suite(
    scenarios: Sequence[Scenario],
    *,
    resolver: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> list[dict]:
    """Run every scenario in parallel over ``workers`` processes (default: all cores); return their metrics.

    Results come back in the order of ``scenarios``. A tqdm progress bar goes to stderr when ``progress``.
    """
    from tqdm import tqdm

    jobs = [(scenario, resolver) for scenario in scenarios]
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs) or 1))
    bar = tqdm(total=len(jobs), file=sys.stderr, disable=not progress, desc="scenarios", unit="run")
    results: list[dict | None] = [None] * len(jobs)
    try:
        if workers == 1:
            _init_worker(scenarios[0].robot if scenarios else "panda")
            for index, job in enumerate(jobs):
                results[index] = _run_one(job)
                bar.update()
        else:
            method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
            context = multiprocessing.get_context(method)
            with context.Pool(workers, initializer=_init_worker, initargs=(scenarios[0].robot,)) as pool:
                for index, row in pool.imap_unordered(_indexed, list(enumerate(jobs))):
                    results[index] = row
                    bar.update()
    finally:
        bar.close()
    return [row for row in results if row is not None]


def _indexed(item):
    index, job = item
    return index, _run_one(job)


def aggregate(rows: Sequence[dict]) -> dict:
    """Suite numbers: success rate, collision rate, median time to target, minimum clearance, median step."""
    n = len(rows)
    times = [r["time_to_target_s"] for r in rows if r["success"] and r["time_to_target_s"] is not None]
    clearances = [r["min_clearance_m"] for r in rows if r["min_clearance_m"] is not None]
    steps = [r["control_step_us_median"] for r in rows if r["control_step_us_median"] is not None]
    return {
        "runs": n,
        "success_rate": sum(bool(r["success"]) for r in rows) / n if n else None,
        "collision_rate": sum(r["collisions"] > 0 for r in rows) / n if n else None,
        "median_time_to_target_s": float(np.median(times)) if times else None,
        "min_clearance_m": float(np.min(clearances)) if clearances else None,
        "median_control_step_us": float(np.median(steps)) if steps else None,
    }


# the traps and clutter generators register themselves in GENERATORS
import scenarios.clutter  # noqa: E402, F401
import scenarios.traps  # noqa: E402, F401
