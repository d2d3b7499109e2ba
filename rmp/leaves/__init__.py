"""RMP leaves: one file per policy, each docstring stating its task map, Jacobian, acceleration and metric.

``LEAVES`` maps the production RMPflow family names (used in scenario files) to the classes.

Layer: may import no other package of the project; inside ``rmp`` the algebra, kinematics, distributions,
errors, kernels, :mod:`rmp.maps` and :mod:`rmp.geometry` (never the flow or the resolvers).
"""

from rmp.leaves.base import Leaf, LeafTerms
from rmp.leaves.body_detour import BodyDetour
from rmp.leaves.collision import CollisionAvoidance, DistancePolicy
from rmp.leaves.cspace import CSpaceTarget
from rmp.leaves.damping import Damping
from rmp.leaves.detour import Detour
from rmp.leaves.joint_limits import JointLimits
from rmp.leaves.noisy import Noisy
from rmp.leaves.orientation import OrientationTarget
from rmp.leaves.posture import PostureProposal
from rmp.leaves.self_collision import SelfCollisionAvoidance
from rmp.leaves.target import Target
from rmp.leaves.velocity_cap import JointVelocityCap

LEAVES = {
    cls.name: cls
    for cls in (
        Target,
        OrientationTarget,
        CSpaceTarget,
        JointLimits,
        JointVelocityCap,
        Damping,
        CollisionAvoidance,
        SelfCollisionAvoidance,
        Detour,
        BodyDetour,
        PostureProposal,
    )
}

__all__ = [
    "LEAVES",
    "BodyDetour",
    "CSpaceTarget",
    "CollisionAvoidance",
    "Damping",
    "Detour",
    "DistancePolicy",
    "JointLimits",
    "JointVelocityCap",
    "Leaf",
    "LeafTerms",
    "Noisy",
    "OrientationTarget",
    "PostureProposal",
    "SelfCollisionAvoidance",
    "Target",
]
