"""Lula robot descriptions (Isaac Sim's ``robot_description.yaml``): read one, and write one for a robot.

The keys read (every other key of a real file is accepted and ignored; anything else is an error):

- ``cspace``: the controlled joints, a list of URDF joint names;
- ``default_q``: their home values [rad or m], one per ``cspace`` joint;
- ``acceleration_limits``: their acceleration limits [rad/s^2 or m/s^2], one per ``cspace`` joint;
- ``cspace_to_urdf_rules``: ``[{name, rule: fixed, value}]``, the value a joint outside ``cspace`` is locked
  at (joints outside ``cspace`` without a rule are locked at zero);
- ``collision_spheres``: ``[{LINK: [{center: [x, y, z], radius: r}, ...]}, ...]`` (or one mapping of links),
  centres in the link frame [m]; they replace the fitted control spheres.

Ignored keys: :data:`IGNORED_KEYS` (``api_version`` must still be a number).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from robots.urdf_file import RobotFileError

READ_KEYS = ("cspace", "default_q", "acceleration_limits", "cspace_to_urdf_rules", "collision_spheres")
"""Keys of a Lula robot description that :func:`read_lula` uses."""
IGNORED_KEYS = (
    "api_version",
    "root_link",
    "subtree_root_link",
    "jerk_limits",
    "composite_task_spaces",
    "self_collision_ignore",
    "self_collision_buffers",
)
"""Keys of real Lula files that are accepted and not used."""
RULES = ("fixed",)
"""The ``cspace_to_urdf_rules`` rules understood."""


class LulaError(RobotFileError):
    """A Lula robot description that is missing or malformed (the message names the file and the key)."""


@dataclass(frozen=True)
class LulaDescription:
    """What a Lula robot description says about a robot.

    Attributes:
        path: the file.
        cspace: controlled joint names, in the file's order.
        default_q: home value of each ``cspace`` joint, or ``None``.
        acceleration_limits: acceleration limit of each ``cspace`` joint, or ``None``.
        fixed: value of each joint outside ``cspace`` (from ``cspace_to_urdf_rules``).
        spheres: ``(link, centre (3,), radius)`` rows, or ``None`` when the file gives none.
        ignored: keys present in the file and not used.

    """

    path: Path
    cspace: tuple[str, ...]
    default_q: np.ndarray | None = None
    acceleration_limits: np.ndarray | None = None
    fixed: dict[str, float] = field(default_factory=dict)
    spheres: tuple[tuple[str, np.ndarray, float], ...] | None = None
    ignored: tuple[str, ...] = ()


def read_lula(path: str | Path) -> LulaDescription:
    """Read and check the Lula robot description at ``path`` (module docstring).

    Raises:
        LulaError: the file is missing, not YAML, not a mapping, has an unknown key or a malformed value.

    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise LulaError(path, f"cannot read the Lula robot description: {error.strerror or error}") from None
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise LulaError(path, f"malformed YAML: {error}") from None
    if not isinstance(data, dict):
        raise LulaError(path, f"a Lula robot description is a mapping of keys, got {type(data).__name__}")
    unknown = sorted(str(key) for key in data if key not in READ_KEYS + IGNORED_KEYS)
    if unknown:
        valid = ", ".join(READ_KEYS + IGNORED_KEYS)
        raise LulaError(path, f"unknown key {unknown[0]!r}; valid keys: {valid}")
    if "api_version" in data and not _is_number(data["api_version"]):
        raise LulaError(path, f"key 'api_version': expected a number, got {data['api_version']!r}")
    cspace = data.get("cspace")
    if not isinstance(cspace, list) or not cspace or not all(isinstance(j, str) for j in cspace):
        raise LulaError(path, f"key 'cspace': expected a non-empty list of joint names, got {cspace!r}")
    if len(set(cspace)) != len(cspace):
        raise LulaError(path, "key 'cspace': a joint is listed twice")
    return LulaDescription(
        path=path,
        cspace=tuple(cspace),
        default_q=_vector(data, "default_q", len(cspace), path, positive=False),
        acceleration_limits=_vector(data, "acceleration_limits", len(cspace), path, positive=True),
        fixed=_rules(data.get("cspace_to_urdf_rules"), path),
        spheres=_spheres(data.get("collision_spheres"), path),
        ignored=tuple(key for key in data if key in IGNORED_KEYS),
    )


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _vector(data: dict, key: str, size: int, path: Path, *, positive: bool) -> np.ndarray | None:
    if key not in data or data[key] is None:
        return None
    value = data[key]
    if not isinstance(value, list) or len(value) != size or not all(_is_number(x) for x in value):
        raise LulaError(
            path, f"key {key!r}: expected {size} finite numbers (one per cspace joint), got {value!r}"
        )
    array = np.array(value, dtype=float)
    if positive and np.any(array <= 0.0):
        raise LulaError(path, f"key {key!r}: every value must be > 0, got {value!r}")
    return array


def _rules(rules, path: Path) -> dict[str, float]:
    if rules is None:
        return {}
    if not isinstance(rules, list):
        raise LulaError(path, f"key 'cspace_to_urdf_rules': expected a list of rules, got {rules!r}")
    fixed = {}
    for i, rule in enumerate(rules):
        where = f"key 'cspace_to_urdf_rules[{i}]'"
        if not isinstance(rule, dict) or not isinstance(rule.get("name"), str):
            raise LulaError(path, f"{where}: expected {{name, rule, value}}, got {rule!r}")
        extra = sorted(set(rule) - {"name", "rule", "value"})
        if extra:
            raise LulaError(path, f"{where}: unknown key {extra[0]!r}; valid keys: name, rule, value")
        if rule.get("rule") not in RULES:
            raise LulaError(
                path, f"{where}: unknown rule {rule.get('rule')!r}; valid rules: {', '.join(RULES)}"
            )
        if not _is_number(rule.get("value")):
            raise LulaError(path, f"{where}: 'value' must be a finite number, got {rule.get('value')!r}")
        fixed[rule["name"]] = float(rule["value"])
    return fixed


def _spheres(entries, path: Path) -> tuple[tuple[str, np.ndarray, float], ...] | None:
    if entries is None:
        return None
    if isinstance(entries, dict):
        entries = [{link: spheres} for link, spheres in entries.items()]
    if not isinstance(entries, list):
        raise LulaError(
            path, f"key 'collision_spheres': expected a list of {{link: [spheres]}}, got {entries!r}"
        )
    rows = []
    for i, entry in enumerate(entries):
        where = f"key 'collision_spheres[{i}]'"
        if not isinstance(entry, dict) or len(entry) != 1:
            raise LulaError(path, f"{where}: expected one {{link: [{{center, radius}}, ...]}}, got {entry!r}")
        ((link, spheres),) = entry.items()
        if not isinstance(spheres, list):
            raise LulaError(path, f"{where}.{link}: expected a list of {{center, radius}}, got {spheres!r}")
        for k, sphere in enumerate(spheres):
            here = f"{where}.{link}[{k}]"
            if not isinstance(sphere, dict) or set(sphere) != {"center", "radius"}:
                raise LulaError(path, f"{here}: expected exactly the keys center, radius, got {sphere!r}")
            center, radius = sphere["center"], sphere["radius"]
            if not isinstance(center, list) or len(center) != 3 or not all(_is_number(x) for x in center):
                raise LulaError(path, f"{here}.center: expected 3 finite numbers [m], got {center!r}")
            if not _is_number(radius) or radius <= 0.0:
                raise LulaError(path, f"{here}.radius: expected a number > 0 [m], got {radius!r}")
            rows.append((str(link), np.array(center, dtype=float), float(radius)))
    return tuple(rows)


def lula_document(robot) -> dict:
    """Return the Lula robot description of ``robot`` as a mapping (see :func:`export_lula`)."""
    model, spheres = robot.model, robot.spheres
    by_link: dict[str, list[dict]] = {}
    for frame, center, radius in zip(spheres.frames, spheres.centers, spheres.radii, strict=True):
        by_link.setdefault(frame, []).append(
            {"center": [round(float(x), 6) for x in center], "radius": round(float(radius), 6)}
        )
    document = {
        "api_version": 1.0,
        "root_link": model.frames[1].name if model.nframes > 1 else "",
        "cspace": list(robot.joint_names),
        "default_q": [float(x) for x in robot.home],
        "acceleration_limits": [float(x) for x in robot.a_max],
        "jerk_limits": [float(x) for x in 10.0 * np.asarray(robot.a_max)],
        "cspace_to_urdf_rules": [
            {"name": name, "rule": "fixed", "value": float(value)} for name, value in robot.locked.items()
        ],
        "composite_task_spaces": [],
        "collision_spheres": [{link: rows} for link, rows in by_link.items()],
    }
    return document


def export_lula(robot, path: str | Path) -> Path:
    """Write ``robot``'s Lula robot description to ``path``; return the path.

    It holds the joints (``cspace``), home (``default_q``), acceleration limits, locked joints (as ``fixed``
    rules) and control spheres, so that ``robots.load(robot's URDF, lula=path)`` gives back the same robot.
    ``jerk_limits`` (ten times the acceleration limits) is written for Lula's sake and ignored on reading.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = "# Lula robot description written by rmp-centroids\n" + yaml.safe_dump(
        lula_document(robot), sort_keys=False, default_flow_style=None, width=100
    )
    path.write_text(text, encoding="utf-8")
    return path
