"""The built-in scenarios (``scenarios/builtin/*.toml``, packaged as data) and how a source is resolved."""

from __future__ import annotations

import difflib
import functools
import tomllib
from importlib import resources
from pathlib import Path

from scenarios.errors import ScenarioError


def _folder():
    return resources.files("scenarios") / "builtin"


def builtin_names() -> list[str]:
    """Return the names of the built-in scenarios (file stems), sorted."""
    return sorted(
        entry.name[: -len(".toml")] for entry in _folder().iterdir() if entry.name.endswith(".toml")
    )


def builtin_text(name: str) -> str:
    """Return the TOML text of built-in scenario ``name``.

    Raises:
        ScenarioError: ``name`` is not a built-in scenario (the message lists close names and all valid ones).

    """
    entry = _folder() / f"{name}.toml"
    if not entry.is_file():
        names = builtin_names()
        close = difflib.get_close_matches(name, names, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise ScenarioError(
            name, None, f"no such file or built-in scenario; {hint}built-in scenarios: {', '.join(names)}"
        )
    return entry.read_text(encoding="utf-8")


@functools.cache
def builtin_summary(name: str) -> tuple[str, str, tuple[str, ...]]:
    """Return ``(robot, description, tags)`` of a built-in scenario, read without full validation."""
    try:
        data = tomllib.loads(builtin_text(name))
    except tomllib.TOMLDecodeError:
        return "?", "(malformed)", ()
    return str(data.get("robot", "panda")), str(data.get("description", "")), tuple(data.get("tags", ()))


def read_source(source: str | Path) -> tuple[str, str]:
    """Return ``(toml_text, label)`` of a scenario given as a file path or a built-in name.

    A source that names an existing file (or ends in ``.toml``) is a path; otherwise it is a built-in name.
    ``label`` is what error messages call the scenario (the path as given, or ``NAME.toml (built-in)``).

    Raises:
        ScenarioError: the file cannot be read, or the name is neither a file nor a built-in scenario.

    """
    text = str(source)
    path = Path(text)
    if path.is_file() or text.endswith(".toml") or "/" in text:
        try:
            return path.read_text(encoding="utf-8"), text
        except (OSError, UnicodeDecodeError) as error:
            reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
            raise ScenarioError(text, None, f"cannot read file: {reason}") from None
    return builtin_text(text), f"{text}.toml (built-in)"


def source_folder(source: str | Path) -> Path:
    """The folder that files named in scenario ``source`` are relative to (``builtin/`` for a built-in)."""
    text = str(source)
    path = Path(text)
    if path.is_file() or text.endswith(".toml") or "/" in text:
        return path.resolve().parent
    return Path(str(_folder()))
