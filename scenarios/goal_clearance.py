"""A scenario's goal clearance: how near the obstacles the arm must be to put its tool on the target.

The goal clearance is the largest smallest clearance [m] between the arm's control spheres and the obstacles
over postures that put the tool on the scenario's first target: seeded position IK from
:data:`GOAL_STARTS` starts (:func:`rmp.leaves.postures.solve_ik`), once plain and once with each converged
solution pushed away from the obstacles in the tool's null space up to :data:`PUSH_MARGIN_M`, over the
solutions within :data:`REACH_TOLERANCE_M` of the target. It is a lower estimate of the best posture (more
starts can only find a clearer one) and negative when every posture found collides.

It tells why a reactive method fails where a planner succeeds: the collision leaf's barrier holds the
spheres off the obstacles by a standoff that its target's pull does not overcome, so a target reachable only
nearer than that is reachable by a planner (which needs only a clearance of 0) and not by the reactive
methods. The compare reports of ``rmp bench suite`` give it per scenario (``goal_clearance_m``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rmp.geometry import distance
from rmp.geometry.obstacle_set import ObstacleSet
from rmp.leaves.postures import PostureModel, clearances, solve_ik
from scenarios.obstacles import build_obstacle
from scenarios.robot_source import load_robot
from scenarios.schema import Scenario

#: IK starts drawn uniformly within the joint limits (one turn either way for continuous joints)
GOAL_STARTS = 256
#: clearance [m] below which a converged solution is pushed away from the obstacles
PUSH_MARGIN_M = 0.06
#: largest tool error [m] of a posture that counts as reaching the target
REACH_TOLERANCE_M = 0.005


@dataclass(frozen=True)
class GoalClearance:
    """The clearest posture found at a target.

    Attributes:
        clearance_m: its smallest control-sphere clearance [m] (``nan`` if no start reached the target).
        q: the posture (nq,) (``None`` if no start reached the target).
        reached: how many of the solutions (pushed and plain, ``2 starts``) reached the target.

    """

    clearance_m: float
    q: np.ndarray | None
    reached: int


def goal_clearance(robot, obstacles, target, starts: int = GOAL_STARTS, seed: int = 0) -> GoalClearance:
    """The clearest of the postures that put ``robot``'s tool on ``target`` (3,) [m] (module docstring).

    Args:
        robot: a :class:`robots.Robot`.
        obstacles: primitives (:mod:`rmp.geometry.primitives`).
        target: the tool position [m].
        starts: IK starts, seeded by ``seed``.
        seed: seed of the starts.

    Raises:
        rmp.errors.InvalidGain: if an obstacle is not a primitive (the message lists the valid types).

    """
    pm, obstacle_set = PostureModel(robot), ObstacleSet(obstacles)
    rng = np.random.default_rng(seed)
    low, high = np.maximum(pm.low, -np.pi), np.minimum(pm.high, np.pi)
    first, target = rng.uniform(low, high, (starts, len(low))), np.asarray(target, dtype=float)
    pushed, pushed_errors = solve_ik(pm, target, first, obstacle_set, PUSH_MARGIN_M)
    plain, plain_errors = solve_ik(pm, target, first)  # a push that cannot hold the tool loses no start
    Q = np.vstack([pushed, plain])[np.concatenate([pushed_errors, plain_errors]) < REACH_TOLERANCE_M]
    if not len(Q):
        return GoalClearance(math.nan, None, 0)
    clear = clearances(pm, Q, obstacle_set)
    best = int(np.argmax(clear))
    return GoalClearance(float(clear[best]), Q[best].copy(), len(Q))


def scenario_goal_clearance(scenario: Scenario, robot=None) -> float | None:
    """:func:`goal_clearance` [m] at ``scenario``'s first target, its obstacles where they start.

    ``None`` if an obstacle is not a primitive (a mesh, a cloud) or no posture reaches the target.
    ``robot`` is the scenario's robot if already loaded (otherwise it is loaded here).
    """
    built = [build_obstacle(spec, scenario.source_dir or ".") for spec in scenario.obstacles]
    if any(type(ob) not in distance.KINDS for ob in built):
        return None
    robot = load_robot(scenario.robot) if robot is None else robot
    value = goal_clearance(robot, built, scenario.targets[0].position).clearance_m
    return None if math.isnan(value) else value
