"""Obstacles: primitives with closed-form point distances, triangle meshes and point clouds.

What lives here: the primitives (:mod:`rmp.geometry.primitives`: sphere, box, capsule, plane) and their
distances, triangle meshes with a signed distance grid (:mod:`rmp.geometry.mesh`), indexed point clouds
(:mod:`rmp.geometry.point_cloud`), the distance query they share and the obstacle set the collision leaf
consumes. Reading them from scenario files and simulated cameras is ``scenarios``' business.

Layer: may import no other package of the project; inside ``rmp`` only its errors and kernels.
"""

from rmp.geometry.mesh import Mesh
from rmp.geometry.point_cloud import PointCloud
from rmp.geometry.primitives import PRIMITIVE_TYPES, Box, Capsule, Plane, Primitive, Sphere

__all__ = ["PRIMITIVE_TYPES", "Box", "Capsule", "Mesh", "Plane", "PointCloud", "Primitive", "Sphere"]
