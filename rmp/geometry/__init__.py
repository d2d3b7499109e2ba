"""Obstacles: primitives with closed-form point distances, triangle meshes and point clouds."""

from rmp.geometry.mesh import Mesh
from rmp.geometry.point_cloud import PointCloud
from rmp.geometry.primitives import PRIMITIVE_TYPES, Box, Capsule, Plane, Primitive, Sphere

__all__ = ["PRIMITIVE_TYPES", "Box", "Capsule", "Mesh", "Plane", "PointCloud", "Primitive", "Sphere"]
