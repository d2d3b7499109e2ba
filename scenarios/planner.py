"""A planner to compare with: OMPL's RRT-Connect on a scenario, with the controller's collision model.

A configuration is valid when it is inside the joint limits and every control sphere of the robot
(:attr:`robots.Robot.spheres`, the spheres the collision leaf uses) is clear of every obstacle
(signed distance of the centre minus the radius ``>= 0``). Goal configurations are found by damped
least-squares inverse kinematics of the tool position from the start and from seeded random configurations,
kept when valid and within 5 mm of the target; RRT-Connect then plans from the start to any of them in joint
space (edges checked at OMPL's default resolution). Self-collision is not checked. Planning time includes
the inverse kinematics. Optional: needs the ``planner`` extra (``pip install "rmp-centroids[planner]"``).
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

import robots
from rmp.geometry.obstacle_set import ObstacleSet
from scenarios.build import build_flow
from scenarios.schema import Scenario

INSTALL_HINT = 'the planner row needs OMPL: pip install "rmp-centroids[planner]"'


def available() -> bool:
    """Whether OMPL's Python bindings import."""
    try:
        from ompl import base, geometric  # noqa: F401
    except ImportError:
        return False
    return True


class _Collision:
    def __init__(self, robot, obstacles):
        self.robot, self.model = robot, robot.model
        self.data = robot.model.createData()
        self.obstacles = ObstacleSet(obstacles)
        self.frames = np.asarray(robot.spheres.frame_ids, dtype=int)
        self.centers = np.asarray(robot.spheres.centers, dtype=float)
        self.radii = np.asarray(robot.spheres.radii, dtype=float)

    def clearance(self, q: np.ndarray) -> float:
        pin.framesForwardKinematics(self.model, self.data, q)
        world = np.array(
            [self.data.oMf[int(f)].act(c) for f, c in zip(self.frames, self.centers, strict=True)]
        )
        return float((self.obstacles.distances(world).min(axis=1) - self.radii).min())

    def valid(self, q: np.ndarray) -> bool:
        inside = np.all(q >= self.robot.q_min) and np.all(q <= self.robot.q_max)
        return bool(inside) and self.clearance(q) >= 0.0


def _ik(robot, collision: _Collision, target, q0, rng, budget_s: float, wanted: int = 3):
    model, data = robot.model, robot.model.createData()
    frame = model.getFrameId(robot.ee_frame)
    goals, deadline = [], time.perf_counter() + budget_s
    starts = [q0] + [rng.uniform(robot.q_min, robot.q_max) for _ in range(200)]
    for q in starts:
        if len(goals) >= wanted or time.perf_counter() > deadline:
            break
        q = q.copy()
        for _ in range(150):
            pin.framesForwardKinematics(model, data, q)
            err = target - data.oMf[frame].translation
            if np.linalg.norm(err) < 0.005:
                break
            pin.computeJointJacobians(model, data, q)
            J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-3 * np.eye(3), err), robot.q_min, robot.q_max)
        pin.framesForwardKinematics(model, data, q)
        if np.linalg.norm(target - data.oMf[frame].translation) < 0.005 and collision.valid(q):
            goals.append(q)
    return goals


def plan_scenario(scenario: Scenario, time_limit_s: float = 2.0, seed: int = 0) -> dict:
    """RRT-Connect from the start to the scenario's first target.

    Returns:
        ``{"name", "success", "planning_time_s", "path_length_rad"}`` (``None`` length without a path).

    Raises:
        ImportError: OMPL is not installed (:data:`INSTALL_HINT`).

    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs to stdout, which carries the JSON report
    setup = build_flow(scenario)
    robot = robots.load(scenario.robot)
    collision = _Collision(robot, setup.obstacles)
    target = np.asarray(scenario.targets[0].position, dtype=float)
    start_time = time.perf_counter()
    rng = np.random.default_rng([seed, 11])
    goals = _ik(robot, collision, target, setup.q0, rng, 0.5 * time_limit_s)
    result = {"name": scenario.name, "success": False, "planning_time_s": None, "path_length_rad": None}
    if not goals or not collision.valid(setup.q0):
        result["planning_time_s"] = time.perf_counter() - start_time
        return result
    n = robot.nq
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(robot.q_min[i]))
        bounds.setHigh(i, float(robot.q_max[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: collision.valid(np.array([s[i] for i in range(n)])))
    start = space.allocState()
    for i in range(n):
        start[i] = float(setup.q0[i])
    goal = ob.GoalStates(ss.getSpaceInformation())
    for q in goals:
        state = space.allocState()
        for i in range(n):
            state[i] = float(q[i])
        goal.addState(state)
    ss.setStartState(start)
    ss.setGoal(goal)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    remaining = max(time_limit_s - (time.perf_counter() - start_time), 0.1)
    solved = ss.solve(remaining)
    result["planning_time_s"] = time.perf_counter() - start_time
    if solved and ss.haveExactSolutionPath():
        result["success"] = True
        result["path_length_rad"] = float(ss.getSolutionPath().length())
    return result


def planner_rows(scenarios, time_limit_s: float = 2.0) -> tuple[dict, list[dict]]:
    """The ``rrt-connect`` row of a compare table and the per-scenario results.

    Row: ``method``, ``success_rate``, ``median_planning_time_s`` (over successes), ``median_path_length_rad``
    (joint-space length of the path, over successes).
    """
    results = [plan_scenario(s, time_limit_s, seed=i) for i, s in enumerate(scenarios)]
    ok = [r for r in results if r["success"]]
    row = {
        "method": "rrt-connect",
        "success_rate": len(ok) / len(results) if results else None,
        "median_planning_time_s": float(np.median([r["planning_time_s"] for r in ok])) if ok else None,
        "median_path_length_rad": float(np.median([r["path_length_rad"] for r in ok])) if ok else None,
    }
    return row, results
