"""The documentation site builds offline with ``mkdocs build --strict`` and holds what it promises."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.cli import build_parser
from tests.docs.pages import DOCS, ROOT

pytestmark = pytest.mark.slow  # one full build of the site, API pages included

KEY_PAGES = (
    "index.html",
    "getting-started/index.html",
    "concepts/index.html",
    "centroids/index.html",
    "tutorials/tree/index.html",
    "tutorials/custom-leaf/index.html",
    "tutorials/robot-loop/index.html",
    "reference/cli/index.html",
    "speed/index.html",
)
API_PAGES = ("rmp", "rmp.leaves", "rmp.maps", "rmp.resolvers", "rmp.centroids", "rmp.geometry", "robots",
             "scenarios", "viz")  # fmt: skip
#: Tags and attributes that make a browser fetch something (links with ``<a href>`` do not).
FETCHING = re.compile(
    r"<(?:script|img|iframe|source|video|audio|embed)\b[^>]*\bsrc=[\"']?(?:https?:)?//"
    r"|<link\b[^>]*\bhref=[\"']?(?:https?:)?//"
    r"|url\([\"']?(?:https?:)?//"
    r"|@import\s+[\"']?(?:https?:)?//",
    re.I,
)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "--config-file",
            str(ROOT / "mkdocs.yml"),
            "--site-dir",
            str(out),
        ],  # fmt: skip
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**__import__("os").environ, "NO_MKDOCS_2_WARNING": "1"},
        timeout=600,
    )
    assert build.returncode == 0, build.stdout + build.stderr
    return out


def test_key_pages_and_every_api_page_are_built(site):
    for page in KEY_PAGES:
        assert (site / page).is_file(), page
    for package in API_PAGES:
        html = (site / "reference" / "api" / package / "index.html").read_text()
        assert f'id="{package}' in html  # mkdocstrings rendered the package's modules
    leaves = (site / "reference" / "api" / "rmp.leaves" / "index.html").read_text()
    assert "CollisionAvoidance" in leaves and "policy" in leaves
    assert "Wasserstein" in (site / "reference" / "api" / "rmp.resolvers" / "index.html").read_text()


def test_every_module_is_on_an_api_page(site):
    sys.path.insert(0, str(DOCS / "hooks"))
    try:
        import api_pages
    finally:
        sys.path.remove(str(DOCS / "hooks"))
    modules = api_pages.modules(ROOT)
    assert {"rmp.flow", "rmp.leaves.target", "scenarios.cli", "viz.snapshot"} <= set(modules)
    for module in modules:
        page = api_pages.page_of(module)
        if module == page:
            continue  # the page itself opens with the package docstring
        assert f'id="{module}"' in (site / "reference" / "api" / page / "index.html").read_text(), module


def test_the_command_line_page_has_every_command_s_help(site):
    html = (site / "reference" / "cli" / "index.html").read_text()
    parser = build_parser()
    names = [action for action in parser._actions if hasattr(action, "choices") and action.choices]
    commands = list(names[0].choices)
    assert {"run", "check", "bench", "tune", "robot"} <= set(commands)
    for command in commands:
        assert f'id="rmp-{command}"' in html, command
    for sub in ("rmp-bench-suite", "rmp-bench-step", "rmp-robot-spheres", "rmp-config-dump"):
        assert f'id="{sub}"' in html
    assert "--sweep-fault" in html and "--executor" in html  # the options, as --help prints them


def test_nothing_is_fetched_from_the_network(site):
    offenders = []
    for path in [*site.rglob("*.html"), *site.rglob("*.css")]:
        for match in FETCHING.finditer(path.read_text(errors="replace")):
            offenders.append(f"{path.relative_to(site)}: {match.group(0)}")
    assert offenders == []
    assert "fonts.googleapis" not in (site / "index.html").read_text()


def test_math_is_served_from_the_site(site):
    html = (site / "centroids" / "index.html").read_text()
    assert 'src="../javascripts/mathjax/tex-svg.js"' in html
    assert (site / "javascripts" / "mathjax" / "tex-svg.js").stat().st_size > 1_000_000
    assert html.count('class="arithmatex"') > 10  # the formulas are left for MathJax, as TeX


#: What holds formulas (left for MathJax) or code (shown as it is) in a built page.
KEEPS = re.compile(r'<(span|div) class="arithmatex">.*?</\1>|<pre\b.*?</pre>|<code\b.*?</code>', re.S)
#: TeX that escaped the math extension (it would show as raw text).
STRAY_TEX = re.compile(r"\\(?:sum|frac|qquad|lVert|rVert|mathbb|ddot|dot|top|bigl|bigr|min|max|sqrt)\b")


def test_every_formula_reaches_mathjax(site):
    stray = []
    for path in [
        site / "concepts" / "index.html",
        *site.glob("*/index.html"),
        *site.glob("tutorials/*/index.html"),
    ]:
        html = path.read_text()
        for opening, kind in (("\\[", "div"), ("\\(", "span")):
            assert html.count(opening) == html.count(f'<{kind} class="arithmatex">{opening}'), (path, opening)
        stray += [f"{path.relative_to(site)}: {m.group(0)}" for m in STRAY_TEX.finditer(KEEPS.sub("", html))]
    assert stray == []
