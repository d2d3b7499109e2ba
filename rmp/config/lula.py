"""The Isaac Sim / Lula RMPflow configuration layout, and how each of its names maps to this stack.

An RMPflow configuration file (YAML) has, at top level, ``joint_limit_buffers`` (one padding per joint [rad]
or [m]), ``rmp_params`` (one table per RMP family) and ``canonical_resolve`` (the resolver); Lula files also
carry ``body_cylinders`` and ``body_collision_controllers`` (base capsules for a sphere-versus-base
self-collision term) and sometimes ``api_version``.

Every parameter of a leaf here carries the same name as in Lula (``rmp.leaves.*.defaults``), so an
``rmp_params`` table maps name for name onto the leaf of the same family name. :data:`UNSUPPORTED` lists the
Lula names this stack does not implement (reported in one warning when a file sets them), and
:data:`RESOLVER_NAMES` renames ``canonical_resolve``'s keys to the resolver's keyword arguments.

This stack's own names that Lula lacks are valid too: ``joint_velocity_cap_rmp.max_velocity_ratio`` (the cap
as a fraction of each joint's velocity limit, where Lula's ``max_velocity`` is one absolute cap),
``joint_velocity_cap_rmp.metric_exploder_eps``, the ``self_collision_rmp`` table, and the resolver's
``ridge`` and ``metric_scale``.
"""

from __future__ import annotations

#: RMP families a configuration file may set, in the order files list them (``rmp_params.NAME``).
LEAF_SECTIONS = (
    "cspace_target_rmp",
    "joint_limit_rmp",
    "joint_velocity_cap_rmp",
    "target_rmp",
    "axis_target_rmp",
    "collision_rmp",
    "damping_rmp",
    "self_collision_rmp",
)

#: Lula parameters with no counterpart here, per ``rmp_params`` table (a whole table when the set is None).
UNSUPPORTED: dict[str, frozenset[str] | None] = {
    "cspace_target_rmp": frozenset({"inertia"}),
    "cspace_trajectory_rmp": None,
    "cspace_affine_rmp": None,
    "joint_limit_rmp": frozenset(),
    "joint_velocity_cap_rmp": frozenset({"max_velocity"}),
    "target_rmp": frozenset({"xi_estimator_gate_std_dev", "accept_user_weights"}),
    "axis_target_rmp": frozenset(
        {
            "proximity_metric_boost_scalar",
            "proximity_metric_boost_length_scale",
            "xi_estimator_gate_std_dev",
            "accept_user_weights",
        }
    ),
    "collision_rmp": frozenset(),
    "damping_rmp": frozenset({"inertia"}),
}

#: ``canonical_resolve`` key -> resolver keyword argument (:class:`rmp.resolvers.Deterministic` and kin).
RESOLVER_NAMES = {"max_acceleration_norm": "max_accel", "ridge": "ridge", "metric_scale": "metric_scale"}
#: ``canonical_resolve`` keys of Lula with no counterpart here.
RESOLVER_UNSUPPORTED = frozenset({"projection_tolerance", "verbose"})

#: Top-level keys: the ones this stack reads, metadata it accepts, and Lula's that it does not implement.
TOP_LEVEL = ("joint_limit_buffers", "rmp_params", "canonical_resolve")
TOP_LEVEL_METADATA = ("api_version",)
TOP_LEVEL_UNSUPPORTED = ("body_cylinders", "body_collision_controllers")
