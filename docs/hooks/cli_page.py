"""Build-time page of the command-line reference: every ``rmp`` command's ``--help``.

The page is rendered from the argument parsers that ``scenarios.cli.build_parser`` builds, so it
lists every command and subcommand that exists, with the options and help texts the program prints.
"""

from __future__ import annotations

import argparse
import os

from mkdocs.structure.files import File, Files

#: Where the page goes, below the docs folder.
PAGE = "reference/cli.md"
#: The line width of the rendered help [characters].
WIDTH = 86


def commands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ("rmp",)):
    """Yield ``(path, parser)`` for ``parser`` and every subcommand below it, depth first."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from commands(child, (*path, name))


def markdown() -> str:
    """The page: one section per command, with its usage and options as ``--help`` prints them."""
    from scenarios.cli import build_parser

    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)
    try:
        found = list(commands(build_parser()))
        lines = [
            "# Command line",
            "",
            "Every command and subcommand of `rmp`, with its `--help` as the program prints it "
            "(this page is generated from the argument parsers when the site is built).",
            "",
            "`rmp` exits 0 on success, 1 when a run ran but failed (a target missed, a collision), "
            "and 2 on bad input (the message names the file and the field; nothing is written).",
            "",
        ]
        lines += [f"- [`{' '.join(path)}`](#{'-'.join(path)})" for path, _ in found[1:]]
        for path, parser in found:
            parser.prog = " ".join(path)
            lines += [
                "",
                f"## `{' '.join(path)}` {{#{'-'.join(path)}}}",
                "",
                "```text",
                parser.format_help().rstrip(),
                "```",
            ]
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    return "\n".join(lines) + "\n"


def on_files(files: Files, config) -> Files:
    """Add the generated command-line page to the site."""
    files.append(File.generated(config, PAGE, content=markdown()))
    return files
