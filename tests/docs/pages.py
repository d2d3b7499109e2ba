"""Read the code blocks of a documentation page and run them in order, as a reader would.

A page's fenced blocks are, by language:

- ``python``: run in order in one namespace per page (so a later block uses an earlier block's names);
- ``bash`` / ``console``: one command per line (``$`` prompts, ``\\`` continuations and ``#`` comments
  allowed); ``rmp ...`` runs through :func:`scenarios.cli.main` and ``python -m MODULE ...`` as that
  module's ``__main__``, each expected to exit 0, or with the status a trailing ``# exit N`` names.
  Sizes are made small (:data:`SMALL`: ``--n 1000`` runs 2 scenarios, 1 with ``--compare``), so a page
  runs in seconds;
- ``toml`` / ``yaml`` / ``json`` / ``xml``: a file the page's commands use, written to the working folder
  under the name of a ``<!-- file: NAME -->`` comment right above the block;
- ``text``: what a command or a block prints; shown, not run. Marked ``<!-- output -->``, it must be
  exactly the last lines that the block before it printed.

A ``<!-- no-run: REASON -->`` comment right above a block skips it; the reason is required, and only
what cannot run in CI may be skipped (joining a Ray cluster on other machines, installing packages).
``<!-- NAME -->`` names a block (tests may pick blocks by name). A page that holds
``<!-- test: slow -->`` is marked slow.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import re
import runpy
import shlex
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
#: Folders of ``docs/`` whose pages are not run here: generated reference pages, the gallery (its own tests).
NOT_RUN = ("reference", "gallery", "hooks")

PYTHON = {"python", "py"}
SHELL = {"bash", "console", "sh", "shell"}
FILES = {"toml", "yaml", "yml", "json", "xml"}
OUTPUT = {"text"}
#: Options whose values are made at most this small when a page's commands run.
SMALL = {"--n": 2, "--trials": 2, "--calls": 20}

FENCE = re.compile(
    r"^(?P<indent>[ ]*)```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ ]*$", re.M | re.S
)
COMMENT = re.compile(r"<!--\s*(.*?)\s*-->\s*$")


@dataclasses.dataclass(frozen=True)
class Block:
    """One fenced code block of a page."""

    page: str  # path below docs/
    line: int  # 1-based line of the opening fence
    lang: str
    body: str
    marker: str  # the HTML comment right above the fence, or ""

    @property
    def name(self) -> str:
        """The block's name: a plain ``<!-- name -->`` marker."""
        return self.marker if re.fullmatch(r"[\w-]+", self.marker) else ""

    @property
    def no_run(self) -> str | None:
        """The reason given in a ``<!-- no-run: REASON -->`` marker, else None."""
        match = re.fullmatch(r"no-run:\s*(.*)", self.marker, re.S)
        return match.group(1).strip() if match else None

    @property
    def file(self) -> str | None:
        """The file name of a ``<!-- file: NAME -->`` marker, else None."""
        match = re.fullmatch(r"file:\s*(\S+)", self.marker)
        return match.group(1) if match else None

    @property
    def where(self) -> str:
        return f"docs/{self.page}:{self.line}"


def pages() -> list[Path]:
    """Every page of ``docs/`` whose blocks run here."""
    return sorted(p for p in DOCS.rglob("*.md") if p.relative_to(DOCS).parts[0] not in NOT_RUN)


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of ``page``, in order."""
    text = page.read_text()
    found = []
    for match in FENCE.finditer(text):
        before = text[: match.start()].rstrip("\n").splitlines()
        comment = COMMENT.search(before[-1]) if before else None
        found.append(
            Block(
                page=str(page.relative_to(DOCS)),
                line=text.count("\n", 0, match.start()) + 1,
                lang=match.group("lang").lower(),
                body=textwrap.dedent(match.group("body")),
                marker=comment.group(1) if comment else "",
            )
        )
    return found


def is_slow(page: Path) -> bool:
    return "<!-- test: slow -->" in page.read_text()


def problems(block: Block) -> list[str]:
    """Why ``block`` would not be run or checked (an empty list when it is fine)."""
    if block.no_run is not None:
        return [] if len(block.no_run) > 10 else [f"{block.where}: a no-run block needs a reason"]
    if block.lang in PYTHON | SHELL | OUTPUT:
        return []
    if block.lang in FILES:
        return (
            [] if block.file else [f"{block.where}: a {block.lang} block needs <!-- file: NAME --> above it"]
        )
    return [
        f"{block.where}: block language {block.lang!r} is not one of "
        "python, bash, console, toml, yaml, json, xml, text"
    ]


def commands(body: str) -> list[tuple[list[str], int]]:
    """The commands of a shell block: ``(argv, expected exit status)`` per command."""
    found = []
    for line in body.replace("\\\n", " ").splitlines():
        line = line.strip()
        if line.startswith("$ "):
            line = line[2:]
        if not line or line.startswith("#"):
            continue
        expected = re.search(r"#\s*exit\s+(\d+)", line)
        found.append((shlex.split(line, comments=True), int(expected.group(1)) if expected else 0))
    return found


def small(argv: list[str]) -> list[str]:
    """``argv`` with each size of :data:`SMALL` made at most that small (one scenario with ``--compare``,
    which runs every method on each)."""
    out = list(argv)
    sizes = {**SMALL, "--n": 1} if "--compare" in out else SMALL
    for i, word in enumerate(out[:-1]):
        if word in sizes and out[i + 1].isdigit():
            out[i + 1] = str(min(int(out[i + 1]), sizes[word]))
    return out


def run_command(argv: list[str]) -> int:
    """Run one command of a shell block here, in this process; return its exit status."""
    if argv[0] == "rmp":
        from scenarios.cli import main

        return main(small(argv[1:]))
    if argv[:2] == ["python", "-m"] or argv[:2] == ["python3", "-m"]:
        saved = sys.argv
        sys.argv = [argv[2], *small(argv[3:])]
        try:
            runpy.run_module(argv[2], run_name="__main__", alter_sys=True)
        except SystemExit as exit_:
            return exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 1)
        finally:
            sys.argv = saved
        return 0
    raise AssertionError(
        f"{argv[0]!r}: a shell block runs only rmp and python -m commands (else mark it no-run)"
    )


def run_page(page: Path, folder: Path) -> tuple[dict, int]:
    """Run every block of ``page`` in order inside ``folder``; return the namespace and the blocks run.

    Raises:
        AssertionError: a command exits with another status than expected, or an ``<!-- output -->``
            block differs from what the block before it printed.

    """
    namespace: dict = {"__name__": "__docs__"}
    ran, printed = 0, None
    with contextlib.chdir(folder):
        for block in blocks(page):
            assert not problems(block), problems(block)
            if block.lang in OUTPUT and block.marker == "output":
                assert printed is not None, f"{block.where}: an output block follows no block that ran"
                shown = [line.rstrip() for line in block.body.strip().splitlines()]
                assert [line.rstrip() for line in printed.strip().splitlines()][-len(shown) :] == shown, (
                    f"{block.where}: the page shows\n{block.body}\nbut the block printed\n{printed}"
                )
            if block.no_run is not None or block.lang in OUTPUT:
                printed = None
                continue
            buffer = io.StringIO()
            with contextlib.redirect_stdout(Tee(buffer)):
                if block.lang in FILES:
                    Path(block.file).write_text(block.body)
                elif block.lang in PYTHON:
                    exec(compile(block.body, block.where, "exec"), namespace)
                else:
                    for argv, expected in commands(block.body):
                        status = run_command(argv)
                        assert status == expected, (
                            f"{block.where}: {shlex.join(argv)} exited {status}, not {expected}"
                        )
            printed = buffer.getvalue()
            ran += 1
    return namespace, ran


class Tee(io.TextIOBase):
    """Write to a buffer and to the stdout in place before (so pytest still captures it)."""

    def __init__(self, buffer: io.StringIO):
        self.buffer, self.out = buffer, sys.stdout

    def write(self, text: str) -> int:
        self.buffer.write(text)
        return self.out.write(text)

    def flush(self) -> None:
        self.out.flush()
