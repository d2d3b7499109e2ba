"""rmp-centroids: Riemannian Motion Policies on Pinocchio, composed as policy centroids.

What lives here: the RMP algebra (:mod:`rmp.algebra`), the kinematics pass (:mod:`rmp.kinematics`), the
flow that pulls leaves back and resolves them (:mod:`rmp.flow`), leaf distributions
(:mod:`rmp.distributions`), the robot-loop controller (:mod:`rmp.controller`), typed errors
(:mod:`rmp.errors`), and the sub-packages :mod:`rmp.maps` (task maps, nodes), :mod:`rmp.leaves` (policies),
:mod:`rmp.resolvers` (joint-space centroids), :mod:`rmp.centroids` (the Wasserstein barycenter and the
paper's other centroids), :mod:`rmp.geometry` (obstacles), :mod:`rmp.config` (RMPflow configuration files)
and :mod:`rmp.kernels` (compiled inner loops).

Layer: may import no other package of the project. ``robots``, ``viz`` and ``scenarios`` build on it; a robot
comes in as an object (what ``robots.load`` returns, or anything shaped like it), never as an import.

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
