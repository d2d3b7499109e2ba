"""Checks of a parsed scenario that need the robot, the resolvers and the leaves.

- ``robot`` is a registered robot or a URDF that loads (with its SRDF and Lula files); ``resolver`` a
  registered resolver; ``leaves`` keys are leaf names;
- ``start`` has one value per joint, each within the joint's limits;
- every mesh and point-cloud file can be read (missing, empty, no faces, non-finite points, unknown extension
  are errors of ``obstacles[i].file``);
- every target is within the reach estimate of :mod:`scenarios.reach` (farther from the shoulder than the
  summed link lengths is an error) and outside every static obstacle;
- if any target asks for an orientation, the first one does (later targets without one keep it);
- the resolver parameters and per-leaf overrides are accepted by the core (checked by building the flow).
"""

from __future__ import annotations

import difflib

import numpy as np

import robots
from scenarios.errors import ScenarioError
from scenarios.models import Scenario
from scenarios.obstacles import build_obstacle, point_distance
from scenarios.reach import reach_estimate
from scenarios.robot_source import label, load_robot


def resolver_names() -> list[str]:
    """Return the registered resolver names (``rmp.RESOLVERS``)."""
    try:
        import rmp

        return sorted(rmp.RESOLVERS)
    except (ImportError, AttributeError):
        return ["constrained", "deterministic"]


def leaf_names() -> list[str]:
    """Return the leaf names that ``[leaves.NAME]`` overrides may use (the core's ``rmp.leaves.LEAVES``)."""
    from rmp.leaves import LEAVES

    return sorted(LEAVES)


def leaf_parameters(name: str) -> list[str] | None:
    """Return the parameter names of leaf ``name`` (its class's ``defaults``), or ``None`` if unknown."""
    try:
        from rmp.leaves import LEAVES
    except ImportError:
        return None
    cls = LEAVES.get(name)
    defaults = getattr(cls, "defaults", None)
    return sorted(defaults) if isinstance(defaults, dict) else None


def _unknown(kind: str, name: str, valid: list[str]) -> str:
    close = difflib.get_close_matches(name, valid, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown {kind} {name!r}{hint} (valid: {', '.join(valid)})"


def problems(scenario: Scenario, *, resolver: str | None = None) -> list[tuple[str | None, str]]:
    """Return every ``(field, message)`` problem of ``scenario`` (empty when it can run).

    Args:
        scenario: the parsed scenario.
        resolver: a resolver name that replaces the scenario's (``rmp run --resolver``).

    """
    found: list[tuple[str | None, str]] = []
    resolver_name = resolver or scenario.resolver
    valid_resolvers = resolver_names()
    if resolver_name not in valid_resolvers:
        found.append(("resolver", _unknown("resolver", resolver_name, valid_resolvers)))
    valid_leaves = leaf_names()
    for name, params in scenario.leaves.items():
        if name not in valid_leaves:
            found.append((f"leaves.{name}", _unknown("leaf", name, valid_leaves)))
            continue
        valid_params = leaf_parameters(name)
        for key in params if valid_params is not None else ():
            if key not in valid_params:
                found.append((f"leaves.{name}.{key}", _unknown("parameter", key, valid_params)))
    if any(t.has_orientation for t in scenario.targets) and not scenario.targets[0].has_orientation:
        found.append(("targets[0]", "the first target needs an orientation when a later one has one"))
    try:
        robot = load_robot(scenario.robot)
    except robots.UnknownRobot:
        valid = robots.names()
        found.append(("robot", _unknown("robot", scenario.robot, valid) + "; or a URDF file"))
        return found
    except robots.RobotError as error:
        found.append(("robot", str(error)))
        return found
    found += _start_problems(scenario, robot)
    files = _file_problems(scenario)
    found += files or _target_problems(scenario, robot)
    if not found:
        found += _build_problems(scenario, resolver_name)
    return found


def check_scenario(scenario: Scenario, file: str, *, resolver: str | None = None) -> None:
    """Raise a :class:`ScenarioError` naming ``file`` if ``scenario`` has any problem (:func:`problems`)."""
    found = problems(scenario, resolver=resolver)
    if found:
        raise ScenarioError.collect(file, found)


def _start_problems(scenario: Scenario, robot) -> list[tuple[str, str]]:
    if scenario.start == "home":
        return []
    q = np.asarray(scenario.start, dtype=float)
    if q.shape != (robot.nq,):
        return [("start", f"{robot.name} has {robot.nq} joints, got {q.size} values")]
    found = []
    for i, (value, low, high) in enumerate(zip(q, robot.q_min, robot.q_max, strict=True)):
        if not low <= value <= high:
            found.append(
                (
                    f"start[{i}]",
                    f"outside the limits of {robot.joint_names[i]} "
                    f"[{low:.4g}, {high:.4g}] rad (got {value:g})",
                )
            )
    return found


def _target_problems(scenario: Scenario, robot) -> list[tuple[str, str]]:
    shoulder, reach = reach_estimate(robot)
    folder = scenario.source_dir or "."
    static = [
        (i, build_obstacle(spec, folder)) for i, spec in enumerate(scenario.obstacles) if spec.motion is None
    ]
    found = []
    for i, target in enumerate(scenario.targets):
        p = np.asarray(target.position, dtype=float)
        distance = float(np.linalg.norm(p - shoulder))
        if distance > reach:
            found.append(
                (
                    f"targets[{i}].position",
                    f"out of reach: {distance:.3f} m from the shoulder of {label(scenario.robot)}, "
                    f"which reaches at most {reach:.3f} m",
                )
            )
        for j, primitive in static:
            if point_distance(primitive, p) < 0.0:
                found.append((f"targets[{i}].position", f"inside obstacles[{j}]"))
    return found


def _file_problems(scenario: Scenario) -> list[tuple[str, str]]:
    """Read every mesh and point-cloud file once; a file that cannot be used is a problem of its field."""
    from rmp.errors import GeometryFileError

    found = []
    for i, spec in enumerate(scenario.obstacles):
        if getattr(spec, "file", None) is None:
            continue
        try:
            build_obstacle(spec, scenario.source_dir or ".")
        except GeometryFileError as error:
            found.append((f"obstacles[{i}].file", f"{spec.type} file {error.path}: {error.reason}"))
    return found


def _build_problems(scenario: Scenario, resolver_name: str) -> list[tuple[str | None, str]]:
    """Build the flow once so the core validates resolver parameters and leaf overrides."""
    from scenarios.build import build_flow, core_available

    if not core_available():
        return []
    from rmp.errors import RmpError

    try:
        build_flow(scenario, resolver=resolver_name)
    except ScenarioError as error:
        return list(error.problems)
    except (RmpError, TypeError, ValueError) as error:
        return [(None, f"the controller rejects this scenario: {error}")]
    return []
