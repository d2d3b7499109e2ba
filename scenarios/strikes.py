"""Who closed the gap: contact episodes that a moving obstacle began against an arm moving away from it.

``collisions`` counts every contact episode (MuJoCo contacts with the true meshes). Among them, an
*obstacle strike* is an episode whose contact was made by the obstacle alone: at the last control step
before the onset, the robot's point nearest to the obstacle (``p_r``, on its collision geometry, by coal)
was not moving toward the obstacle, while the obstacle was. With ``n`` the unit vector from ``p_r`` to the
obstacle's nearest point and the velocities taken over one control period ``dt``,

    v_arm = n . (p_r(q_{k}) - p_r(q_{k-1})) / dt <= 0    and    v_obstacle = -n . (c_{k} - c_{k-1}) / dt > 0,

with ``p_r(q)`` the same point of the link carried by the configuration and ``c`` the obstacle's reference
point. Such a contact happens only when an obstacle comes faster than the arm, within its velocity and
acceleration limits, can get out of its way (the arm was already retreating, or at rest); the others
(``collisions - obstacle_strikes``) are the arm driving into an obstacle, the controller's failures.
Static obstacles never strike. Both counts are reported; neither changes ``success``, which any contact
fails.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from scenarios.true_clearance import coal_obstacle

#: control steps searched back from an onset for a step at which the arm and the obstacle were apart
LOOK_BACK_STEPS = 10


def contact_onsets(contact: np.ndarray) -> np.ndarray:
    """Indices of the steps where a contact episode begins (rising edges of the per-step series)."""
    flags = np.asarray(contact, dtype=bool)
    return np.flatnonzero(flags & ~np.r_[False, flags[:-1]])


def _nearest(robot, data, gdata, q, obstacles):
    """``(distance, geometry index, obstacle index, robot point, obstacle point)`` of the closest pair."""
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, q)
    best = None
    request = coal.DistanceRequest()
    for j, obstacle in enumerate(obstacles):
        geometry, where = coal_obstacle(obstacle)
        for g, item in enumerate(robot.collision_model.geometryObjects):
            placement = gdata.oMg[g]
            result = coal.DistanceResult()
            link = coal.Transform3s(placement.rotation, placement.translation)
            distance = float(coal.distance(item.geometry, link, geometry, where, request, result))
            if best is None or distance < best[0]:
                best = (distance, g, j, result.getNearestPoint1().copy(), result.getNearestPoint2().copy())
    return best


def obstacle_strikes(robot, obstacles, moving, series: dict, dt: float) -> int:
    """Count the contact episodes of a run that were obstacle strikes (module docstring).

    Args:
        robot: the loaded robot (its ``collision_model`` is what coal measures).
        obstacles: the world's obstacles at time zero (primitives; their shapes are kept, the positions are
            taken from ``series``).
        moving: indices of the moving obstacles.
        series: the run's time series (``q``, ``contact``, ``obstacle_positions``; see
            :class:`scenarios.runner.RunResult`).
        dt: control period [s].

    """
    moving = set(moving)
    if not moving:
        return 0
    data, gdata = robot.model.createData(), pin.GeometryData(robot.collision_model)
    positions, q = series["obstacle_positions"], series["q"]
    strikes = 0
    for k in contact_onsets(series["contact"]):
        for back in range(1, LOOK_BACK_STEPS + 1):
            b = k - back
            if b < 0:
                break
            placed = [ob.moved(positions[b, i]) if i in moving else ob for i, ob in enumerate(obstacles)]
            distance, g, j, p_robot, p_obstacle = _nearest(robot, data, gdata, q[b], placed)
            if distance > 0.0:
                break
        else:
            continue
        if b < 0 or j not in moving:
            continue
        normal = (p_obstacle - p_robot) / max(np.linalg.norm(p_obstacle - p_robot), 1e-12)
        local = gdata.oMg[g].actInv(p_robot)
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, q[b + 1])
        v_arm = float(normal @ (gdata.oMg[g].act(local) - p_robot)) / dt
        v_obstacle = -float(normal @ (positions[b + 1, j] - positions[b, j])) / dt
        if v_arm <= 0.0 < v_obstacle:
            strikes += 1
    return strikes
