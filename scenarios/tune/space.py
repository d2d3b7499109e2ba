"""The search space of a tuning run: every ``search_space`` entry of the leaves a suite's flows use.

A parameter is named ``FAMILY.NAME`` (``target_rmp.accel_p_gain``) and searched on a log scale between the
bounds its leaf declares. ``axis_target_rmp`` joins only when a scenario asks for an orientation, and
``collision_rmp`` only when one has obstacles (otherwise those leaves are not in the flow).
"""

from __future__ import annotations

from collections.abc import Sequence

from rmp.config import RmpConfig


def search_space(scenarios: Sequence) -> dict[str, tuple[float, float]]:
    """``{"FAMILY.NAME": (low, high)}`` for the leaves that ``scenarios`` use."""
    from rmp.leaves import LEAVES

    families = ["target_rmp", "cspace_target_rmp", "joint_limit_rmp", "joint_velocity_cap_rmp", "damping_rmp"]
    if any(t.has_orientation for s in scenarios for t in s.targets):
        families.insert(1, "axis_target_rmp")
    if any(s.obstacles for s in scenarios):
        families.append("collision_rmp")
    return {
        f"{family}.{name}": tuple(bounds)
        for family in families
        for name, bounds in LEAVES[family].search_space.items()
    }


def default_values(space: dict[str, tuple[float, float]], base: RmpConfig | None = None) -> dict[str, float]:
    """The value of each parameter of ``space`` in ``base`` (or the leaf's default), clipped to its bounds."""
    from rmp.leaves import LEAVES

    out = {}
    for key, (low, high) in space.items():
        family, name = key.split(".", 1)
        value = (base.leaves.get(family, {}) if base is not None else {}).get(name)
        value = LEAVES[family].defaults[name] if value is None else value
        out[key] = min(max(float(value), low), high)
    return out


def config_of(values: dict[str, float], base: RmpConfig | None = None, source: str = "") -> RmpConfig:
    """A full configuration: ``base`` (default: the stack's defaults) with ``values`` set."""
    from rmp.config import defaults

    base = base or defaults()
    start = defaults()
    leaves = {family: {**params, **base.leaves.get(family, {})} for family, params in start.leaves.items()}
    for key, value in values.items():
        family, name = key.split(".", 1)
        leaves.setdefault(family, {})[name] = float(value)
    resolver = {**start.resolver, **base.resolver}
    return RmpConfig(leaves, resolver, base.joint_limit_buffers, (), source)
