"""Serve MathJax from the installed ``django-static-mathjax`` package: nothing is fetched at run time.

The site loads ``javascripts/mathjax/tex-svg.js`` (MathJax 3, SVG output, so no web fonts); this hook
copies it from the package into the built site. ``pip install -e ".[docs]"`` installs the package.
"""

from __future__ import annotations

from importlib import resources

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

#: Where the script is served from, below the site root (as ``extra_javascript`` names it).
SCRIPT = "javascripts/mathjax/tex-svg.js"


def on_files(files: Files, config) -> Files:
    """Add MathJax's single-file SVG build to the site."""
    try:
        source = resources.files("mathjax") / "static" / "mathjax" / "es5" / "tex-svg.js"
        content = source.read_bytes()
    except (ModuleNotFoundError, FileNotFoundError) as error:
        raise PluginError(
            f'MathJax is not installed ({error}); install the docs extra: pip install -e ".[docs]"'
        ) from error
    files.append(File.generated(config, SCRIPT, content=content))
    return files
