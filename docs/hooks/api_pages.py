"""Build-time pages of the API reference: one page per package, its modules found on disk.

The modules are discovered from the package folders at build time, so a module that moves or splits
is documented where it now lives with no edit here. Each module goes to the page of the longest
package prefix in :data:`PAGES` (``rmp.kernels.*`` is on the ``rmp`` page, ``rmp.leaves.*`` on its own).
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.structure.files import File, Files

#: The packages that get a page of their own, in the order of the navigation.
PAGES = (
    "rmp",
    "rmp.leaves",
    "rmp.maps",
    "rmp.resolvers",
    "rmp.centroids",
    "rmp.geometry",
    "robots",
    "scenarios",
    "viz",
)
#: Where the pages go, below the docs folder.
FOLDER = "reference/api"


def modules(root: Path) -> list[str]:
    """Every public module of the four top-level packages, as dotted names, sorted."""
    found = []
    for top in {name.split(".")[0] for name in PAGES}:
        for path in sorted((root / top).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            if any(part.startswith("_") and part != "__init__" for part in parts):
                continue  # private modules and __main__
            if not all((root / Path(*parts[:i]) / "__init__.py").exists() for i in range(1, len(parts))):
                continue  # a script folder inside a package is not importable
            found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return sorted(set(found))


def page_of(module: str) -> str:
    """The package in :data:`PAGES` whose page documents ``module``: the longest prefix."""
    owners = [page for page in PAGES if module == page or module.startswith(page + ".")]
    return max(owners, key=len)


def markdown(page: str, members: list[str]) -> str:
    """The page of ``page``: its package docstring, then each module in full."""
    lines = [
        f"# `{page}`",
        "",
        f"::: {page}",
        "    options:",
        "      members: false",
        "      show_root_heading: false",
        "      show_root_toc_entry: false",
        "",
    ]
    for module in members:
        if module == page:
            continue
        lines += [f"::: {module}", ""]
    return "\n".join(lines)


def on_files(files: Files, config) -> Files:
    """Add the generated API pages to the site."""
    root = Path(config["config_file_path"]).parent
    by_page: dict[str, list[str]] = {page: [] for page in PAGES}
    for module in modules(root):
        by_page[page_of(module)].append(module)
    for page, members in by_page.items():
        files.append(File.generated(config, f"{FOLDER}/{page}.md", content=markdown(page, members)))
    return files


#: A Sphinx cross-reference role left in a rendered docstring, e.g. ``:class:`~rmp.Flow```.
ROLE = re.compile(r":(?:py:)?(?:mod|class|func|meth|attr|data|exc|obj|const):(<code>)~?")


def on_page_content(html: str, page, config, files) -> str:
    """Drop the Sphinx role names that docstrings use (``:class:``, ``:func:``, ...): keep the code."""
    if page.file.src_uri.startswith(FOLDER):
        return ROLE.sub(r"\1", html)
    return html
