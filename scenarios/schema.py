"""The scenario file format: pydantic models of a reach/avoid task, and how to load one.

A scenario is a TOML file::

    name = "free_reach"
    description = "Reach a point in free space"
    robot = "panda"                  # robots.names(), or a URDF file relative to this file
    start = "home"                   # or joint values [rad], one per joint
    duration_s = 3.0
    control_dt_s = 0.001             # control period [s] (1 kHz)
    physics_dt_s = 0.001             # MuJoCo step [s]; divides the control period
    resolver = "deterministic"       # rmp.RESOLVERS
    seed = 0
    expect = "success"               # or "stall" (a trap the deterministic resolver cannot solve)
    tags = ["reach"]
    joint_limit_buffers = [0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01]   # optional: limits padded [rad]
    actuation = "torque"             # or "position" (scenarios.actuation); [faults]: scenarios.faults
    hold_s = 0.2                     # the run ends once the last target has held this long [s]

    [resolver_params]                # keyword arguments of the resolver
    [leaves.target_rmp]              # per-leaf parameter overrides, production RMPflow names
    accel_p_gain = 30.0

    [tolerance]
    position_m = 0.01
    orientation_rad = 0.05

    [[targets]]                      # visited in order
    position = [0.5, 0.2, 0.4]       # [m], world frame
    axis = [0, 0, -1]                # optional: world direction of the tool's frame_axis ("z")
    # rpy = [3.1416, 0, 0]           # optional instead: full orientation, roll-pitch-yaw [rad]
    hold_s = 0.0                     # stay within tolerance this long [s]

    [[obstacles]]
    type = "sphere"                  # sphere | box | capsule | plane
    center = [0.4, 0.0, 0.4]
    radius = 0.05
    motion = { velocity = [0.0, 0.2, 0.0] }             # optional: constant velocity [m/s]
    # motion = { waypoints = [[...], [...]], speed_mps = 0.2, loop = true }

A robot given by URDF with options is a table instead (paths relative to the scenario file)::

    [robot]
    urdf = "arm.urdf"
    ee_frame = "tool"                # optional: the tool frame (default: the single leaf link)
    srdf = "arm.srdf"                # optional: disabled collision pairs, home
    lula = "robot_description.yaml"  # optional: controlled joints, home, limits, spheres
    home = [0.0, 0.5, 1.0, 0.0]      # optional [rad]
    package_dirs = ["meshes"]        # optional: folders resolving package:// mesh paths

Sizes are in metres, angles in radians, times in seconds. Unknown keys are errors (with a suggestion);
NaN and infinity are rejected everywhere. Checks that need the robot (joint count and limits of ``start``,
reach of the targets) live in :mod:`scenarios.validate`; :func:`load_scenario` runs both.

The models themselves are in :mod:`scenarios.models` (re-exported here): the modules that build, check or
generate scenarios import them from there, and this module, which reads files and runs the robot checks,
sits above them all.
"""

from __future__ import annotations

import difflib
import tomllib
import types
import typing
from pathlib import Path
from typing import Annotated, Any

import pydantic
from pydantic import BaseModel

from scenarios.errors import ScenarioError
from scenarios.models import (
    OBSTACLE_SPECS,
    BoxSpec,
    CapsuleSpec,
    Motion,
    NonNegative,
    ObstacleSpec,
    PlaneSpec,
    Positive,
    RobotFile,
    Scenario,
    SphereSpec,
    Start,
    TargetSpec,
    Tolerance,
    Vec3,
)
from scenarios.schema_world import CameraSpec, MeshSpec, PointsSpec

__all__ = [
    "OBSTACLE_SPECS",
    "BoxSpec",
    "CameraSpec",
    "CapsuleSpec",
    "MeshSpec",
    "Motion",
    "NonNegative",
    "ObstacleSpec",
    "PlaneSpec",
    "PointsSpec",
    "Positive",
    "RobotFile",
    "Scenario",
    "SphereSpec",
    "Start",
    "TargetSpec",
    "Tolerance",
    "Vec3",
    "load_scenario",
    "parse_scenario",
    "read_toml",
]


# ---------------------------------------------------------------------------------------------------------
# Parsing and error messages


def parse_scenario(data: dict[str, Any], file: str) -> Scenario:
    """Validate a decoded TOML table into a :class:`Scenario` (schema only, no robot checks).

    Raises:
        ScenarioError: one problem per offending field, each named like ``obstacles[2].radius``.

    """
    try:
        return Scenario.model_validate(data)
    except pydantic.ValidationError as error:
        problems, seen = [], set()
        for item in error.errors():
            field, message = _describe(item)
            if field not in seen:  # a union reports once per branch: keep the first
                seen.add(field)
                problems.append((field, message))
        raise ScenarioError.collect(file, problems) from None


def read_toml(text: str, file: str) -> dict[str, Any]:
    """Decode TOML ``text``; a syntax error becomes a :class:`ScenarioError` naming ``file``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(file, None, f"malformed TOML: {error}") from None


def load_scenario(source: str | Path, *, check_robot: bool = True) -> Scenario:
    """Load a scenario from a built-in name (``rmp list``) or a TOML file path, and validate it.

    Args:
        source: a built-in scenario name such as ``"free_reach"``, or a path to a ``.toml`` file.
        check_robot: also run the checks that load the robot (:func:`scenarios.validate.check_scenario`).

    Raises:
        ScenarioError: the file is missing, malformed or invalid (the message names file and field).

    """
    from scenarios.catalog import read_source, source_folder
    from scenarios.robot_source import resolve_paths
    from scenarios.validate import check_scenario

    text, label = read_source(source)
    scenario = parse_scenario(read_toml(text, label), label)
    if not label.endswith("(built-in)"):
        folder = Path(label).resolve().parent
        scenario = scenario.model_copy(update={"robot": resolve_paths(scenario.robot, folder)})
    scenario = scenario.model_copy(update={"source_dir": str(source_folder(source))})
    if check_robot:
        check_scenario(scenario, label)
    return scenario


def _describe(item: dict[str, Any]) -> tuple[str, str]:
    """Turn one pydantic error into ``(field path, message)``."""
    path, model = _walk(item["loc"])
    kind, ctx, value = item["type"], item.get("ctx", {}), item.get("input")
    if kind == "extra_forbidden":
        key = str(item["loc"][-1])
        valid = sorted(model.model_fields) if model is not None else []
        close = difflib.get_close_matches(key, valid, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        listing = f" (valid keys: {', '.join(valid)})" if valid else ""
        return path, f"unknown key {key!r}{hint}{listing}"
    if kind == "missing":
        return path, "required field is missing"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}[
            kind
        ]
        bound = next(iter(ctx.values()))
        bound = f"{bound:g}" if isinstance(bound, int | float) else bound
        return path, f"must be {op} {bound} (got {value!r})"
    if kind == "finite_number":
        return path, f"must be a finite number (got {value!r})"
    if kind in ("too_short", "too_long") and "field_type" in ctx:
        return path, f"expected {_length_text(ctx, kind)} (got {value!r})"
    if kind == "union_tag_invalid":
        return path, f"unknown obstacle type {ctx.get('tag')!r}; valid types: {', '.join(OBSTACLE_SPECS)}"
    if kind == "union_tag_not_found":
        return path, f"obstacle needs a 'type' ({', '.join(OBSTACLE_SPECS)})"
    if kind == "literal_error":
        return path, f"must be one of {ctx.get('expected')} (got {value!r})"
    message = item["msg"]
    if message.startswith("Value error, "):
        message = message[len("Value error, ") :]
    return path, f"{message} (got {value!r})" if kind != "value_error" else message


def _length_text(ctx: dict[str, Any], kind: str) -> str:
    if kind == "too_short":
        return f"at least {ctx.get('min_length')} item(s)"
    return f"at most {ctx.get('max_length')} item(s)"


def _walk(loc: tuple) -> tuple[str, type[BaseModel] | None]:
    """Format a pydantic location as ``a.b[2].c`` and find the model that holds its last key.

    Labels that pydantic inserts into locations (discriminator tags such as ``sphere``, union branches such
    as ``float``) are dropped from the path.
    """
    text, annotation, holder = "", Scenario, None
    for part in loc:
        annotation = _strip(annotation)
        while _is_union(annotation) and len(_members(annotation)) == 1:
            annotation = _strip(_members(annotation)[0])
        if _is_union(annotation):  # the part is a tag or branch label: pick that branch, add nothing
            annotation = OBSTACLE_SPECS.get(part) or _branch(annotation, str(part))
            continue
        origin, args = typing.get_origin(annotation), typing.get_args(annotation)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            holder = annotation
            field = annotation.model_fields.get(str(part))
            annotation = field.annotation if field is not None else None
        elif isinstance(part, int) and origin in (list, tuple):
            text += f"[{part}]"
            if origin is list or (len(args) == 2 and args[1] is Ellipsis):
                annotation = args[0] if args else None
            else:
                annotation = args[part] if part < len(args) else None
            continue
        elif origin is dict:
            annotation = args[1] if len(args) == 2 else None
        else:
            annotation = None
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text, holder


def _strip(annotation):
    while typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _is_union(annotation) -> bool:
    return typing.get_origin(annotation) in (typing.Union, types.UnionType)


def _members(annotation) -> list:
    return [arg for arg in typing.get_args(annotation) if arg is not type(None)]


def _branch(annotation, label: str):
    for arg in _members(annotation):
        plain = _strip(arg)
        name = getattr(plain, "__name__", None) or str(plain)
        if label == name or label.startswith(f"{name}[") or label.startswith(str(typing.get_origin(plain))):
            return arg
    return None
