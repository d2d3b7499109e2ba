"""What each leaf of a flow's compiled program reads: its kind and its packed floats and ints.

One function per leaf kind writes the leaf's parameters in the order the matching ``_run_*`` helper of
:mod:`rmp.kernels.fused` (or :mod:`rmp.kernels.fields`) reads them; :data:`FUSED` maps each leaf class to its
map class and that function. :class:`rmp.fused.Plan` concatenates the segments into the program's arrays.
"""

from __future__ import annotations

import numpy as np

from rmp.geometry import distance
from rmp.geometry.mesh import Mesh
from rmp.geometry.point_cloud import PointCloud
from rmp.kernels import fields
from rmp.kernels import fused as kernel
from rmp.leaves.collision import CollisionAvoidance
from rmp.leaves.cspace import CSpaceTarget
from rmp.leaves.damping import Damping
from rmp.leaves.joint_limits import JointLimits
from rmp.leaves.orientation import OrientationTarget
from rmp.leaves.self_collision import SelfCollisionAvoidance
from rmp.leaves.target import Target
from rmp.leaves.velocity_cap import JointVelocityCap
from rmp.maps.culled_distance import CulledPairDistance
from rmp.maps.frame_axis import FrameAxes
from rmp.maps.frame_position import FramePosition
from rmp.maps.joints import JointLimitDistance, JointSpace
from rmp.maps.sphere_distance import SphereObstacleDistance

TARGET_GAINS = (
    "accel_p_gain",
    "accel_d_gain",
    "accel_norm_eps",
    "max_metric_scalar",
    "min_metric_scalar",
    "metric_alpha_length_scale",
    "min_metric_alpha",
    "proximity_metric_boost_scalar",
    "proximity_metric_boost_length_scale",
)
LIMIT_GAINS = (
    "accel_potential_gain",
    "accel_potential_exploder_length_scale",
    "accel_potential_exploder_eps",
    "accel_damper_gain",
    "metric_scalar",
    "metric_length_scale",
    "metric_exploder_eps",
    "metric_velocity_gate_length_scale",
)
BARRIER_GAINS = (
    "repulsion_gain",
    "repulsion_std_dev",
    "damping_gain",
    "damping_std_dev",
    "damping_robustness_eps",
    "damping_velocity_gate_length_scale",
    "metric_scalar",
    "metric_exploder_std_dev",
    "metric_exploder_eps",
    "metric_modulation_radius",
)


def flat_floats(*parts) -> np.ndarray:
    """The parts (arrays, numbers) flattened into one float64 array."""
    return np.concatenate([np.asarray(part, dtype=float).reshape(-1) for part in parts])


def flat_ints(*parts) -> np.ndarray:
    """The parts (arrays, numbers) flattened into one int64 array."""
    return np.concatenate([np.asarray(part, dtype=np.int64).reshape(-1) for part in parts])


def _gains(leaf, names) -> list[float]:
    return [getattr(leaf, name) for name in names]


def _target(leaf):
    m = leaf.map
    floats = flat_floats(leaf.weight, m._offsets[0], leaf.position, _gains(leaf, TARGET_GAINS))
    return kernel.TARGET, floats, flat_ints(m._joints[0])


def _axes(leaf):
    m = leaf.map
    gains = (leaf.accel_p_gain, leaf.accel_d_gain, leaf.metric_scalar)
    return (
        kernel.AXES,
        flat_floats(leaf.weight, m._rotation, leaf.goal, gains),
        flat_ints(m._joint, len(m._index), m._index),
    )


def _limits(leaf):
    m = leaf.map
    floats = flat_floats(leaf.weight, m.q_min, m.q_max, _gains(leaf, LIMIT_GAINS))
    return kernel.LIMITS, floats, flat_ints(len(m.index), m.index)


def _damping(leaf):
    index = leaf.map.index
    return (
        kernel.DAMPING,
        flat_floats(leaf.weight, leaf.accel_d_gain, leaf.metric_scalar),
        flat_ints(len(index), index),
    )


def _cspace(leaf):
    gains = (leaf.position_gain, leaf.damping_gain, leaf.metric_scalar, leaf.robust_position_term_thresh)
    return _joint_vector(kernel.CSPACE, leaf, leaf.posture, gains)


def _velocity_cap(leaf):
    gains = (leaf.velocity_damping_region, leaf.damping_gain, leaf.metric_weight, leaf.metric_exploder_eps)
    return _joint_vector(kernel.VELOCITY_CAP, leaf, leaf.v_cap, gains)


def _joint_vector(kind: int, leaf, vector, gains):
    """A joint-space leaf with a per-joint vector (a posture, velocity caps) and four gains."""
    index = leaf.map.index
    return kind, flat_floats(leaf.weight, vector, gains), flat_ints(len(index), index, len(vector))


def _collision(leaf):
    m = leaf.map
    if m._has_fields:
        return _field_collision(leaf)
    obstacles = m.obstacles
    floats = _sphere_floats(leaf)
    assert len(floats) == obstacle_rows(leaf)[1] + 3 * len(obstacles)  # the layout obstacle_rows reads
    ints = flat_ints(
        len(m._radii), len(obstacles), -1, m._joints, obstacles.kinds
    )  # -1: pair offset, set later
    return kernel.COLLISION, floats, ints


def _sphere_floats(leaf) -> np.ndarray:
    m = leaf.map
    obstacles = m.obstacles
    return flat_floats(
        leaf.weight, m.cutoff, _gains(leaf, BARRIER_GAINS), m._radii, m._offsets, obstacles.params,
        obstacles.velocities,
    )  # fmt: skip


def _field_collision(leaf):
    """The collision entry with meshes or clouds among the obstacles (:func:`rmp.kernels.fields.run`).

    Floats: those of :func:`_collision` (its primitives only). Ints: the sphere count, the obstacle count
    (fields included), the pair offset, the primitive and field counts, the spheres' joints, the primitives'
    kinds and indices among all obstacles, the fields' indices, and a ``(kind, float start, int start)``
    header per field, relative to the entry's offsets (:func:`field_headers`). The fields' data
    (:func:`field_data`) are placed, and the headers written, when :class:`rmp.fused.Plan` lays the program
    out.
    """
    m = leaf.map
    S, primitives, count = len(m._radii), m.obstacles, len(m._field_list)
    sizes = (S, len(m.all_obstacles), -1, len(primitives), count)  # -1: pair offset, set later
    ints = flat_ints(
        sizes, m._joints, primitives.kinds, m._primitive_index, m._field_index, np.full(3 * count, -1)
    )
    return kernel.FIELD_COLLISION, _sphere_floats(leaf), ints


def field_headers(ints: np.ndarray) -> slice:
    """Where the field headers are in :func:`_field_collision`'s ints."""
    S, O, G = ints[0], ints[3], ints[4]  # noqa: E741
    start = 5 + S + 2 * O + G
    return slice(start, start + 3 * G)


def field_data(field) -> tuple[int, list, list]:
    """A mesh's or a cloud's ``(kind, float parts, int parts)``, as :mod:`rmp.kernels.fields` reads them."""
    if type(field) is Mesh:
        values, owner, origin, h = field.grid
        floats = [origin, h, field.exact_band_m, values, field.vertices]
        ints = [values.shape, len(field.vertices), len(field.faces), owner, field.faces, field.neighbors]
        return fields.MESH, floats, ints
    floats = [field.origin, field.h, field.radius, field.exact_m, field.points]
    return fields.CLOUD, floats, [field.shape, len(field.points), field._start, field._candidate]


def obstacle_rows(leaf) -> tuple[int, int]:
    """Where primitive 0's parameter row and velocity start in :func:`_collision`'s floats (either kind)."""
    spheres, count = len(leaf.map._radii), len(leaf.map.obstacles)
    params = 2 + len(BARRIER_GAINS) + 4 * spheres  # weight, cutoff, gains, radii, offsets (3 per sphere)
    return params, params + distance.PARAMS * count


def _self_collision(leaf):
    m, h = leaf.map, leaf.map.hulls
    joints, ends, radii, first, second, threshold = m._broad[:6]
    joint_a, joint_b, cutoff = m._narrow[3], m._narrow[4], m._narrow[6]
    sizes = (len(joints), len(first), len(h.vertices), len(h.neighbours), h.table.shape[1])
    floats = flat_floats(
        leaf.weight, threshold, cutoff, _gains(leaf, BARRIER_GAINS), ends, radii, h.centres, h.vertices
    )
    ints = flat_ints(
        sizes, joints, first, second, joint_a, joint_b, h.hulls, h.table, h.neighbours, h.offsets
    )
    return kernel.SELF_COLLISION, floats, ints


#: the field obstacles the program queries itself (a user's own DistanceField keeps the leaf's own path)
FIELDS = (Mesh, PointCloud)

#: leaf class -> (its map class, the packing function); a leaf fuses when both types match exactly
FUSED = {
    Target: (FramePosition, _target),
    OrientationTarget: (FrameAxes, _axes),
    JointLimits: (JointLimitDistance, _limits),
    Damping: (JointSpace, _damping),
    CSpaceTarget: (JointSpace, _cspace),
    JointVelocityCap: (JointSpace, _velocity_cap),
    CollisionAvoidance: (SphereObstacleDistance, _collision),
    SelfCollisionAvoidance: (CulledPairDistance, _self_collision),
}


def fusible(leaf) -> bool:
    """Whether ``leaf`` runs inside the compiled program (a built-in kind, exactly, on its own map)."""
    entry = FUSED.get(type(leaf))
    if entry is None or type(leaf.map) is not entry[0]:
        return False
    if type(leaf) is CollisionAvoidance:
        return not leaf.map._has_fields or all(type(o) in FIELDS for o in leaf.map._field_list)
    if type(leaf) is SelfCollisionAvoidance:
        return hasattr(leaf.map, "_broad")  # bound (a flow's leaves are)
    return True


def fusible_kinds() -> str:
    """The leaf classes that fuse (and batch), for error messages."""
    kinds = ", ".join(sorted(cls.__name__ for cls in FUSED))
    return f"{kinds} (CollisionAvoidance on primitives, Mesh and PointCloud obstacles)"
