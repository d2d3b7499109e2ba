"""Task maps.

Each returns stacked task values, velocities, Jacobians and ``Jdot q_dot`` (a :class:`TaskState`).
A :class:`Node` is a user-defined map on another map's output (the nodes of the RMP tree), and
:func:`check` compares a node's derivatives with finite differences.

Layer: may import no other package of the project; inside ``rmp`` the kinematics, errors, kernels and
:mod:`rmp.geometry` (never the leaves, the flow or the resolvers).
"""

from rmp.maps.base import TaskMap, TaskState, empty_state
from rmp.maps.check import NodeCheck, check
from rmp.maps.coal_distance import GeometryPairDistance
from rmp.maps.culled_distance import CulledPairDistance
from rmp.maps.frame_axis import FrameAxes
from rmp.maps.frame_position import FramePosition
from rmp.maps.joints import JointLimitDistance, JointSpace
from rmp.maps.node import Node
from rmp.maps.sphere_distance import SphereObstacleDistance

__all__ = [
    "CulledPairDistance",
    "FrameAxes",
    "FramePosition",
    "GeometryPairDistance",
    "JointLimitDistance",
    "JointSpace",
    "Node",
    "NodeCheck",
    "SphereObstacleDistance",
    "TaskMap",
    "TaskState",
    "check",
    "empty_state",
]
