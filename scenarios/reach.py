"""A conservative reach estimate of an arm, used to reject targets no configuration can reach.

The origin of each joint is fixed both in its parent link and in its child link (a revolute joint turns
about an axis through it), so the distance between the origins of consecutive joints is the same in every
configuration. By the triangle inequality the tool can be no farther from the *shoulder* (the origin of the
second joint) than the sum of those distances from the shoulder to the tool frame:

    |p_tool - o_2| <= sum_{j=3..n} |o_j - o_{j-1}| + |p_tool - o_n|.

That sum is the reach estimate; a target farther from the shoulder than it is certainly unreachable. A target
inside it may still be unreachable (joint limits, the base): the estimate only rejects the impossible.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

import robots


@functools.cache
def reach_estimate(robot: str | robots.Robot) -> tuple[np.ndarray, float]:
    """Return ``(shoulder position (3,) [m], reach [m])`` of a robot or robot name (see module docstring)."""
    robot = robots.load(robot) if isinstance(robot, str) else robot
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.home)
    origins = [data.oMi[j].translation.copy() for j in range(2, model.njoints)]
    tool = data.oMf[model.getFrameId(robot.ee_frame)].translation.copy()
    points = np.vstack([*origins, tool])
    reach = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    shoulder = origins[0]
    shoulder.setflags(write=False)
    return shoulder, reach
