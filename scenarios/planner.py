"""A planner to compare with: OMPL's RRT-Connect on a scenario, with the controller's collision model.

A configuration is valid when it is inside the joint limits and every control sphere of the robot
(:attr:`robots.Robot.spheres`, the spheres the collision leaf uses) is clear of every obstacle
(signed distance of the centre minus the radius ``>= 0``). Goal configurations are found by damped
least-squares inverse kinematics of the tool position from the start and from seeded random configurations,
kept when valid and within 5 mm of the target; RRT-Connect then plans from the start to any of them in joint
space (edges checked at OMPL's default resolution). Self-collision is not checked. Planning time includes
the inverse kinematics. Optional: needs the ``planner`` extra (``pip install "rmp-centroids[planner]"``).

The result does not depend on the machine or its load: the inverse kinematics runs a fixed number of seeded
restarts, OMPL's random numbers are seeded from ``seed`` before every plan, and the planner stops after a
budget of state validity checks (:data:`CHECK_BUDGET`), not after a wall-clock time. The same scenario and
seed give the same success and the same path anywhere; only ``planning_time_s`` is measured.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from rmp.geometry.obstacle_set import ObstacleSet
from rmp.leaves.postures import PostureModel, clearances
from scenarios.build import build_flow
from scenarios.schema import Scenario

INSTALL_HINT = 'the planner row needs OMPL: pip install "rmp-centroids[planner]"'
CHECK_BUDGET = 20000
"""State validity checks (edge checks included) RRT-Connect may spend on one plan before it gives up."""
IK_RESTARTS = 100
"""Seeded random configurations the goal inverse kinematics starts from, after the start configuration."""


def available() -> bool:
    """Whether OMPL's Python bindings import."""
    try:
        from ompl import base, geometric  # noqa: F401
    except ImportError:
        return False
    return True


class _Collision:
    def __init__(self, robot, obstacles):
        self.robot = robot
        self.obstacles = ObstacleSet(obstacles)
        self.spheres = PostureModel(robot)  # the control spheres' centres and clearances
        self.frames = np.asarray(robot.spheres.frame_ids, dtype=int)
        self.centers = np.asarray(robot.spheres.centers, dtype=float)
        self.radii = np.asarray(robot.spheres.radii, dtype=float)

    def clearance(self, q: np.ndarray) -> float:
        return float(clearances(self.spheres, q[None], self.obstacles)[0])

    def valid(self, q: np.ndarray) -> bool:
        inside = np.all(q >= self.robot.q_min) and np.all(q <= self.robot.q_max)
        return bool(inside) and self.clearance(q) >= 0.0


def _ik_step(robot, collision: _Collision, data, frame: int, target, q, margin_m: float):
    """One damped least-squares step on the tool position error and the spheres closer than ``margin_m``.

    Rows: the tool's position Jacobian (error ``target - p``) and, for each control sphere ``i`` with
    clearance ``d_i < margin_m`` to its nearest obstacle (unit gradient ``n_i``), ``n_i^T J_i`` with the
    wanted increase ``margin_m - d_i``: the goal configurations keep the arm's body off the obstacles.
    """
    model = robot.model
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    err = target - data.oMf[frame].translation
    rows = [pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]]
    wanted = [err]
    pairs = zip(collision.frames, collision.centers, strict=True)
    world = np.array([data.oMf[int(f)].act(c) for f, c in pairs])
    if len(collision.obstacles):
        distances = collision.obstacles.distances(world)
        nearest = distances.argmin(axis=1)
        clearance = distances[np.arange(len(world)), nearest] - collision.radii
        close = np.flatnonzero(clearance < margin_m)
        if close.size:
            normals = collision.obstacles.terms(world[close], nearest[close], np.zeros((close.size, 3)))[0]
            for k, i in enumerate(close):
                f = int(collision.frames[i])
                jac = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)
                arm = world[i] - data.oMf[f].translation
                point = jac[:3] - pin.skew(arm) @ jac[3:]
                rows.append(3.0 * (normals[k] @ point)[None, :])
                wanted.append(3.0 * np.array([margin_m - clearance[i]]))
    a, b = np.vstack(rows), np.concatenate(wanted)
    step = a.T @ np.linalg.solve(a @ a.T + 1e-3 * np.eye(len(b)), b)
    norm = np.linalg.norm(step)
    step = step if norm < 0.3 else step * (0.3 / norm)
    return np.clip(q + step, robot.q_min, robot.q_max), float(np.linalg.norm(err))


def _ik(robot, collision: _Collision, target, q0, rng, wanted: int = 3, margin_m: float = 0.01):
    """Goal configurations: the tool within 5 mm of ``target`` and every control sphere clear (seeded)."""
    model, data = robot.model, robot.model.createData()
    frame = model.getFrameId(robot.ee_frame)
    goals = []
    starts = [q0] + [rng.uniform(robot.q_min, robot.q_max) for _ in range(IK_RESTARTS)]
    for q in starts:
        if len(goals) >= wanted:
            break
        q = q.copy()
        for _ in range(200):
            q, error = _ik_step(robot, collision, data, frame, target, q, margin_m)
            if error < 0.004 and collision.valid(q):
                break
        pin.framesForwardKinematics(model, data, q)
        if np.linalg.norm(target - data.oMf[frame].translation) < 0.005 and collision.valid(q):
            goals.append(q)
    return goals


def plan_scenario(scenario: Scenario, check_budget: int = CHECK_BUDGET, seed: int = 0) -> dict:
    """RRT-Connect from the start to the scenario's first target, deterministic in ``(scenario, seed)``.

    Args:
        scenario: the scene (robot, start, obstacles, first target).
        check_budget: state validity checks the planner may spend before it gives up.
        seed: seeds the inverse kinematics restarts and OMPL's random numbers.

    Returns:
        ``{"name", "success", "planning_time_s", "path_length_rad", "path", "checks"}``: ``path`` is the
        joint-space path ``(m, nq)`` [rad] as a list of lists, ``None`` (and no length) without one;
        ``checks`` the validity checks RRT-Connect made (absent when no goal configuration was found).

    Raises:
        ImportError: OMPL is not installed (:data:`INSTALL_HINT`).

    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs to stdout, which carries the JSON report
    setup = build_flow(scenario)
    robot = setup.robot
    collision = _Collision(robot, setup.obstacles)
    target = np.asarray(scenario.targets[0].position, dtype=float)
    start_time = time.perf_counter()
    rng = np.random.default_rng([seed, 11])
    goals = _ik(robot, collision, target, setup.q0, rng)
    result = {
        "name": scenario.name,
        "success": False,
        "planning_time_s": None,
        "path_length_rad": None,
        "path": None,
    }
    if not goals or not collision.valid(setup.q0):
        result["planning_time_s"] = time.perf_counter() - start_time
        return result
    n = robot.nq
    ou.RNG.setSeed(int(np.random.default_rng([seed, 12]).integers(1, 2**31 - 1)))  # before any sampler
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(robot.q_min[i]))
        bounds.setHigh(i, float(robot.q_max[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    checks = [0]

    def valid(state) -> bool:
        checks[0] += 1
        return collision.valid(np.array([state[i] for i in range(n)]))

    ss.setStateValidityChecker(valid)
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
    solved = ss.solve(ob.PlannerTerminationCondition(lambda: checks[0] >= check_budget))
    result["planning_time_s"] = time.perf_counter() - start_time
    result["checks"] = checks[0]
    if solved and ss.haveExactSolutionPath():
        path = ss.getSolutionPath()
        result["success"] = True
        result["path_length_rad"] = float(path.length())
        states = [path.getState(k) for k in range(path.getStateCount())]
        result["path"] = [[float(state[i]) for i in range(n)] for state in states]
    return result


def planner_rows(scenarios, check_budget: int = CHECK_BUDGET) -> tuple[dict, list[dict]]:
    """The ``rrt-connect`` row of a compare table and the per-scenario results.

    Row: ``method``, ``success_rate``, ``median_planning_time_s`` (over successes), ``median_path_length_rad``
    (joint-space length of the path, over successes).
    """
    results = [plan_scenario(s, check_budget, seed=i) for i, s in enumerate(scenarios)]
    ok = [r for r in results if r["success"]]
    row = {
        "method": "rrt-connect",
        "success_rate": len(ok) / len(results) if results else None,
        "median_planning_time_s": float(np.median([r["planning_time_s"] for r in ok])) if ok else None,
        "median_path_length_rad": float(np.median([r["path_length_rad"] for r in ok])) if ok else None,
    }
    return row, results
