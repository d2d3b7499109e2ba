"""rmp-centroids: Riemannian Motion Policies on Pinocchio, composed as policy centroids.

>>> import robots, rmp
>>> robot = robots.load("panda")
>>> flow = rmp.Flow(robot, resolver=rmp.Deterministic())
>>> target = flow.add(rmp.leaves.Target(robot.ee_frame, position=[0.5, 0.2, 0.4]))
>>> flow.add(rmp.leaves.Damping())  # doctest: +ELLIPSIS
Damping(...)
>>> flow.step(robot.home, 0 * robot.home).shape
(7,)
"""

from rmp import centroids, config, distributions, errors, leaves, maps
from rmp.algebra import Pullback, Rmp, pullback, regularized_solve
from rmp.controller import Command, Controller
from rmp.flow import Flow, FlowReport
from rmp.geometry.mesh import Mesh
from rmp.geometry.point_cloud import PointCloud
from rmp.geometry.primitives import Box, Capsule, Plane, Primitive, Sphere
from rmp.kinematics import Kinematics
from rmp.resolvers import RESOLVERS, Constrained, Deterministic, Problem, Sampled, Wasserstein, make_resolver

__all__ = [
    "RESOLVERS",
    "Box",
    "Capsule",
    "Command",
    "Constrained",
    "Controller",
    "Deterministic",
    "Flow",
    "FlowReport",
    "Kinematics",
    "Mesh",
    "Plane",
    "PointCloud",
    "Primitive",
    "Problem",
    "Pullback",
    "Rmp",
    "Sampled",
    "Sphere",
    "Wasserstein",
    "centroids",
    "config",
    "distributions",
    "errors",
    "leaves",
    "make_resolver",
    "maps",
    "pullback",
    "regularized_solve",
]
