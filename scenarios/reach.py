"""A conservative reach estimate of an arm, used to reject targets no configuration can reach.

The origin of each joint is fixed both in its parent link and in its child link (a revolute joint turns
about an axis through it), so the distance between the origins of consecutive joints is the same in every
configuration. By the triangle inequality the tool can be no farther from the *shoulder* (the origin of the
second joint) than the sum of those distances from the shoulder to the tool frame:

    |p_tool - o_2| <= sum_{j=3..n} |o_j - o_{j-1}| + |p_tool - o_n|.

That sum is the reach estimate; a target farther from the shoulder than it is certainly unreachable. A target
inside it may still be unreachable (joint limits, the base): the estimate only rejects the impossible.

The shoulder stays in place only if it lies on the first joint's axis; where it does not (the SO-ARM arms, the
URs), it turns about that axis at a fixed distance ``e``. The centre is then the foot ``c`` of the shoulder on
that axis, which never moves, and ``|p_tool - c| <= e + (the sum above)`` is the reach.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

import robots
from scenarios.models import RobotFile
from scenarios.robot_source import load_robot


@functools.cache
def reach_estimate(robot: str | RobotFile | robots.Robot) -> tuple[np.ndarray, float]:
    """Return ``(shoulder position (3,) [m], reach [m])`` of a robot (see module docstring).

    ``robot`` is a loaded robot or a scenario's ``robot``: a name, a URDF path or a ``[robot]`` table.
    """
    robot = robot if isinstance(robot, robots.Robot) else load_robot(robot)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.home)
    origins = [data.oMi[j].translation.copy() for j in range(2, model.njoints)]
    tool = data.oMf[model.getFrameId(robot.ee_frame)].translation.copy()
    points = np.vstack([*origins, tool])
    reach = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    jacobian = pin.computeJointJacobians(model, data, robot.home)
    axis = jacobian[3:, model.joints[1].idx_v] / np.linalg.norm(jacobian[3:, model.joints[1].idx_v])
    base = data.oMi[1].translation
    shoulder = base + float(np.dot(origins[0] - base, axis)) * axis
    reach += float(np.linalg.norm(origins[0] - shoulder))
    shoulder.setflags(write=False)
    return shoulder, reach
