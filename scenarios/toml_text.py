"""Writing a scenario back as TOML text, the file format that :func:`scenarios.schema.load_scenario` reads.

:func:`scenario_toml` is what a results table stores beside each run: the exact scenario that ran (resolver,
leaf parameters and all), so that any row can be run again with ``rmp run``. ``parse_scenario`` of
``tomllib.loads`` of the text gives back an equal :class:`~scenarios.schema.Scenario`.

Top-level scalars and arrays come first, then ``[tables]`` (nested tables by dotted names), then
``[[arrays of tables]]``, whose own nested tables are written inline. ``None`` values are left out (TOML has
no null, and every optional field of a scenario defaults to ``None``).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key, ensure_ascii=False)


def _value(value) -> str:
    """One TOML value (scalar, array or inline table)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML scenarios hold finite numbers only (got {value})")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value if v is not None) + "]"
    if isinstance(value, dict):
        items = [f"{_key(k)} = {_value(v)}" for k, v in value.items() if v is not None]
        return "{ " + ", ".join(items) + " }" if items else "{}"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def _is_table_array(value) -> bool:
    return isinstance(value, list | tuple) and bool(value) and all(isinstance(v, dict) for v in value)


def _table(data: dict, prefix: str, lines: list[str]) -> None:
    plain = {k: v for k, v in data.items() if v is not None}
    tables = {k: v for k, v in plain.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in plain.items() if _is_table_array(v)}
    for key, value in plain.items():
        if key not in tables and key not in arrays:
            lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in tables.items():
        name = f"{prefix}{_key(key)}"
        lines.extend(["", f"[{name}]"])
        _table(value, f"{name}.", lines)
    for key, value in arrays.items():
        name = f"{prefix}{_key(key)}"
        for item in value:
            lines.extend(["", f"[[{name}]]"])
            lines.extend(f"{_key(k)} = {_value(v)}" for k, v in item.items() if v is not None)


def dumps(data: dict) -> str:
    """Return ``data`` (str keys; bool, int, float, str, list and dict values) as TOML text."""
    lines: list[str] = []
    _table(data, "", lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def scenario_toml(scenario) -> str:
    """Return ``scenario`` (a :class:`~scenarios.schema.Scenario`) as TOML text that loads back equal.

    The text runs from any folder: the obstacle files of a scenario read from a file (``source_dir``) are
    written as absolute paths, and ``source_dir`` itself, which says where the scenario was read from, is
    left out (a loaded file gets its own folder there).
    """
    data = scenario.model_dump(mode="json", exclude_none=True)
    folder = data.pop("source_dir", "")
    if folder:
        for obstacle in data.get("obstacles", ()):
            if "file" in obstacle:
                obstacle["file"] = str((Path(folder) / obstacle["file"]).resolve())
    return dumps(data)
