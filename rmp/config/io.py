"""Reading and writing RMPflow configuration files (the Lula layout of :mod:`rmp.config.lula`)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from rmp.config import lula
from rmp.errors import RmpError


class ConfigError(RmpError, ValueError):
    """A configuration file that cannot be used; the message names the file, the key and the valid names."""

    def __init__(self, file: str, key: str | None, message: str):
        self.file, self.key = file, key
        super().__init__(f"{file}: {key}: {message}" if key else f"{file}: {message}")


class UnsupportedParameters(UserWarning):
    """A configuration file sets Lula parameters this stack does not implement (all listed in one warning)."""


@dataclass(frozen=True)
class RmpConfig:
    """Leaf and resolver parameters read from a configuration file.

    Attributes:
        leaves: leaf family name (``rmp.leaves.LEAVES``) -> parameter overrides.
        resolver: resolver keyword arguments (``max_accel``, ``ridge``, ``metric_scale``).
        joint_limit_buffers: padding of each joint's limits, both sides [rad] (or [m]); ``None`` for none.
        unsupported: the Lula names the file set that this stack does not implement (dotted paths).
        source: where the configuration came from (a path, or ``"defaults"``).

    """

    leaves: dict[str, dict[str, float]] = field(default_factory=dict)
    resolver: dict[str, float] = field(default_factory=dict)
    joint_limit_buffers: tuple[float, ...] | None = None
    unsupported: tuple[str, ...] = ()
    source: str = ""

    def same_parameters(self, other: RmpConfig) -> bool:
        """Whether both set the same leaf, resolver and buffer values (sources and warnings aside)."""
        return (self.leaves, self.resolver, self.joint_limit_buffers) == (
            other.leaves,
            other.resolver,
            other.joint_limit_buffers,
        )


def _leaf_defaults() -> dict[str, dict[str, float]]:
    from rmp.leaves import LEAVES

    return {name: dict(LEAVES[name].defaults) for name in lula.LEAF_SECTIONS}


def _resolver_defaults() -> dict[str, float]:
    import inspect

    from rmp.resolvers import Deterministic

    signature = inspect.signature(Deterministic)
    return {ours: float(signature.parameters[ours].default) for ours in lula.RESOLVER_NAMES.values()}


def defaults(robot=None) -> RmpConfig:
    """Return the stack's defaults as a configuration (zero joint-limit buffers for ``robot``, if given)."""
    buffers = None if robot is None else tuple(0.0 for _ in range(robot.nq))
    return RmpConfig(_leaf_defaults(), _resolver_defaults(), buffers, (), "defaults")


def _number(value, file: str, key: str) -> float:
    if isinstance(value, str):  # YAML 1.1 reads "1e-3" (no dot) as a string; Lula files are full of them
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(file, key, f"must be a number (got {value!r})")
    if not math.isfinite(value):
        raise ConfigError(file, key, f"must be finite (got {value!r})")
    return float(value)


def _table(value, file: str, key: str) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(file, key, f"must be a table of parameters (got {value!r})")
    return value


def _rmp_params(table: dict, file: str, unsupported: list[str]) -> dict[str, dict[str, float]]:
    ours = _leaf_defaults()
    sections = sorted(set(ours) | set(lula.UNSUPPORTED))
    leaves: dict[str, dict[str, float]] = {}
    for section, params in table.items():
        key = f"rmp_params.{section}"
        if section not in sections:
            raise ConfigError(file, key, f"unknown RMP {section!r}; valid: {', '.join(sections)}")
        params = _table(params, file, key)
        skip = lula.UNSUPPORTED.get(section, frozenset())
        if skip is None:
            unsupported.append(key)
            continue
        valid = sorted(set(ours[section]) | skip)
        for name, value in params.items():
            if name in skip:
                unsupported.append(f"{key}.{name}")
            elif name in ours[section]:
                leaves.setdefault(section, {})[name] = _number(value, file, f"{key}.{name}")
            else:
                raise ConfigError(
                    file, f"{key}.{name}", f"unknown parameter {name!r}; valid: {', '.join(valid)}"
                )
    return leaves


def _canonical_resolve(table: dict, file: str, unsupported: list[str]) -> dict[str, float]:
    valid = sorted(set(lula.RESOLVER_NAMES) | lula.RESOLVER_UNSUPPORTED)
    resolver = {}
    for name, value in table.items():
        key = f"canonical_resolve.{name}"
        if name in lula.RESOLVER_UNSUPPORTED:
            unsupported.append(key)
        elif name in lula.RESOLVER_NAMES:
            resolver[lula.RESOLVER_NAMES[name]] = _number(value, file, key)
        else:
            raise ConfigError(file, key, f"unknown parameter {name!r}; valid: {', '.join(valid)}")
    return resolver


def _buffers(value, file: str) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise ConfigError(file, "joint_limit_buffers", f"must be a list, one value per joint (got {value!r})")
    out = tuple(_number(v, file, f"joint_limit_buffers[{i}]") for i, v in enumerate(value))
    for i, v in enumerate(out):
        if v < 0:
            raise ConfigError(file, f"joint_limit_buffers[{i}]", f"must be >= 0 (got {v})")
    return out


def loads(text: str, file: str = "<config>", *, warn: bool = True) -> RmpConfig:
    """Read a configuration from YAML ``text`` (``file`` names it in errors).

    Raises:
        ConfigError: malformed YAML, a value that is not a finite number, or a name that is neither this
            stack's nor Lula's (the message lists the valid ones).

    Warns:
        UnsupportedParameters: once, listing every Lula name of the file that this stack does not implement.

    """
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ConfigError(file, None, f"malformed YAML: {error}") from None
    data = _table(data, file, "(top level)")
    known = (*lula.TOP_LEVEL, *lula.TOP_LEVEL_METADATA, *lula.TOP_LEVEL_UNSUPPORTED)
    unsupported: list[str] = []
    for key in data:
        if key not in known:
            raise ConfigError(file, str(key), f"unknown key {key!r}; valid: {', '.join(sorted(known))}")
        if key in lula.TOP_LEVEL_UNSUPPORTED:
            unsupported.append(key)
    leaves = _rmp_params(_table(data.get("rmp_params"), file, "rmp_params"), file, unsupported)
    resolver = _canonical_resolve(
        _table(data.get("canonical_resolve"), file, "canonical_resolve"), file, unsupported
    )
    buffers = _buffers(data["joint_limit_buffers"], file) if "joint_limit_buffers" in data else None
    config = RmpConfig(leaves, resolver, buffers, tuple(unsupported), file)
    if warn and unsupported:
        warnings.warn(unsupported_message(config), UnsupportedParameters, stacklevel=2)
    return config


def unsupported_message(config: RmpConfig) -> str:
    """The one-line warning listing the Lula parameters of ``config`` that are not implemented."""
    return (
        f"{config.source}: {len(config.unsupported)} Lula parameter(s) not implemented here, not used: "
        + ", ".join(config.unsupported)
    )


def load(path: str | Path, *, warn: bool = True) -> RmpConfig:
    """Read the configuration file at ``path`` (see :func:`loads`).

    Raises:
        ConfigError: the file is missing or unreadable, or its contents are invalid.

    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(str(path), None, f"cannot read the file ({error})") from None
    return loads(text, str(path), warn=warn)


def _scalar(value) -> str:
    """A number as YAML that every reader takes for a float (``1.0e-06``, never ``1e-06``)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    text = repr(float(value))
    mantissa, _, exponent = text.partition("e")
    if exponent and "." not in mantissa:
        text = f"{mantissa}.0e{exponent}"
    return text


def dumps(config: RmpConfig, header: str = "") -> str:
    """Return ``config`` as YAML in the Lula layout; ``header`` lines become comments at the top."""
    names = {ours: theirs for theirs, ours in lula.RESOLVER_NAMES.items()}
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    if config.joint_limit_buffers is not None:
        values = ", ".join(_scalar(v) for v in config.joint_limit_buffers)
        lines.extend(["", f"joint_limit_buffers: [{values}]"])
    lines.extend(["", "rmp_params:"])
    for section in lula.LEAF_SECTIONS:
        if section in config.leaves:
            lines.append(f"    {section}:")
            lines.extend(f"        {k}: {_scalar(v)}" for k, v in config.leaves[section].items())
    lines.extend(["", "canonical_resolve:"])
    lines.extend(f"    {names[k]}: {_scalar(v)}" for k, v in config.resolver.items())
    return "\n".join(lines).lstrip("\n") + "\n"


def dump(config: RmpConfig, path: str | Path, header: str = "") -> Path:
    """Write ``config`` (see :func:`dumps`) to ``path`` atomically; return the path."""
    from rmp.files import write_bytes

    return write_bytes(path, dumps(config, header).encode("utf-8"))
