"""The house rules, read from the source: no import cycle, no module over 400 lines, one-way layers.

The import graph of the packages ``rmp``, ``robots``, ``viz`` and ``scenarios`` is built with :mod:`ast` from
every ``import`` and ``from ... import`` statement, at module level or inside a function (a deferred import
is still a dependency), relative ones included. Importing a submodule does not count as importing its
package's ``__init__``; ``from package import name`` counts the submodule ``package.name`` when there is one,
else the package itself.

Layers (each package's ``__init__`` docstring says the same): ``rmp`` imports none of the others; ``robots``
may import ``rmp``; ``viz`` may import ``rmp`` and ``robots``; ``scenarios`` may import all three.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rmp", "robots", "viz", "scenarios")
MAX_LINES = 400

#: Which packages each package may import (besides itself).
ALLOWED = {
    "rmp": set(),
    "robots": {"rmp"},
    "viz": {"rmp", "robots"},
    "scenarios": {"rmp", "robots", "viz"},
}

#: Modules allowed over MAX_LINES for now, each with the reason.
SIZE_ALLOWED: dict[str, str] = {}


def modules(root: Path, packages=PACKAGES) -> dict[str, Path]:
    """Dotted module name -> source file, for every ``.py`` file of ``packages`` under ``root``."""
    found = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def _owner(name: str, known: dict[str, Path]) -> str | None:
    """The longest prefix of ``name`` that is a known module."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in known:
            return candidate
        parts.pop()
    return None


def imports_of(module: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The known modules that ``module`` (source ``path``) imports anywhere in its body."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _owner(alias.name, known)
                if target:
                    out.add(target)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                target = f"{source}.{alias.name}"
                if target not in known:
                    target = _owner(source, known)
                if target:
                    out.add(target)
    out.discard(module)
    return out


@functools.cache
def import_graph(root: Path = ROOT, packages=PACKAGES) -> dict[str, set[str]]:
    """Module -> the modules it imports, for the packages' own modules (read once per tree)."""
    known = modules(root, packages)
    return {name: imports_of(name, path, known) for name, path in known.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component with more than one module, each as one cycle through it."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(start: str) -> None:  # iterative Tarjan
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    components.append(_cycle_through(sorted(component), graph))

    for name in sorted(graph):
        if name not in index:
            visit(name)
    return components


def _cycle_through(component: list[str], graph: dict[str, set[str]]) -> list[str]:
    """One cycle from the first module of ``component`` back to it, inside the component (breadth first)."""
    members, start = set(component), component[0]
    previous = {start: None}
    frontier = [start]
    while frontier:
        nxt = []
        for node in frontier:
            for child in sorted(graph[node] & members):
                if child == start:
                    path = [node]
                    while previous[path[-1]] is not None:
                        path.append(previous[path[-1]])
                    return [*reversed(path), start]
                if child not in previous:
                    previous[child] = node
                    nxt.append(child)
        frontier = nxt
    return component  # unreachable for a strongly connected component


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """``"a -> b"`` for every import across packages that :data:`ALLOWED` forbids."""
    bad = []
    for module, targets in sorted(graph.items()):
        mine = module.split(".")[0]
        for target in sorted(targets):
            theirs = target.split(".")[0]
            if theirs != mine and theirs not in ALLOWED[mine]:
                bad.append(f"{module} -> {target}")
    return bad


def oversized(root: Path = ROOT, packages=PACKAGES, limit: int = MAX_LINES) -> dict[str, int]:
    """Module -> line count, for every module over ``limit`` lines."""
    sizes = {name: len(path.read_text().splitlines()) for name, path in modules(root, packages).items()}
    return {name: count for name, count in sorted(sizes.items()) if count > limit}


# ----------------------------------------------------------------------------------------------------------
# the house


def test_no_import_cycle():
    found = cycles(import_graph())
    assert not found, "import cycles: " + "; ".join(" -> ".join(cycle) for cycle in found)


def test_no_module_over_400_lines():
    found = {name: count for name, count in oversized().items() if name not in SIZE_ALLOWED}
    assert not found, "modules over 400 lines: " + ", ".join(f"{n} ({c})" for n, c in found.items())


def test_size_allow_list_is_current():
    """An allowed module that shrank below the limit (or vanished) is taken off the list."""
    stale = sorted(set(SIZE_ALLOWED) - set(oversized()))
    assert not stale, f"remove from SIZE_ALLOWED (now within {MAX_LINES} lines): {stale}"


def test_layers_point_one_way():
    found = layer_violations(import_graph())
    assert not found, "imports against the layers (rmp < robots < viz < scenarios): " + ", ".join(found)


def test_every_package_docstring_states_its_layer():
    """Each package's ``__init__`` says what lives there and which packages it may import, truthfully.

    The docstring's ``Layer:`` paragraph names the packages it may import after "may import" (in double
    backquotes, or "no other package"): a top-level package names exactly its :data:`ALLOWED` set, a
    sub-package a part of it, and the sub-package's modules import no other package than it names.
    """
    graph, found = import_graph(), modules(ROOT)
    for name, path in found.items():
        if path.name != "__init__.py":
            continue
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        declared = declared_imports(doc)
        assert declared is not None, f"{name}: its docstring has no 'Layer: may import ...' paragraph"
        assert len(doc.split()) >= 20, f"{name}: the docstring should say what lives in the package"
        top = name.split(".")[0]
        declared -= {top}
        if name == top:
            assert declared == ALLOWED[top], f"{name}: the docstring declares {sorted(declared)}"
        assert declared <= ALLOWED[top], (
            f"{name}: declares {sorted(declared - ALLOWED[top])} against the layers"
        )
        used = {
            target.split(".")[0]
            for module, targets in graph.items()
            if module == name or module.startswith(name + ".")
            for target in targets
        } - {top}
        assert used <= declared, (
            f"{name}: imports {sorted(used - declared)}, which its docstring does not name"
        )


def declared_imports(doc: str) -> set[str] | None:
    """The project packages named by the ``Layer:`` paragraph's "may import ..." clause; ``None`` if none."""
    for paragraph in doc.split("\n\n"):
        text = " ".join(paragraph.split())
        if not text.startswith("Layer:"):
            continue
        match = re.search(r"may import (.*?)(?:;|\.\s|\.$|$)", text)
        if match is None:
            return None
        clause = match.group(1)
        if clause.startswith("no other package"):
            return set()
        return {word.split(".")[0] for word in re.findall(r"``([a-z_.]+)``", clause)} & set(PACKAGES)
    return None


# ----------------------------------------------------------------------------------------------------------
# the checks themselves, on a small tree of their own


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


@pytest.fixture
def tree(tmp_path):
    _write(
        tmp_path,
        {
            "rmp/__init__.py": '"""core."""\nfrom rmp.a import A\n',
            "rmp/a.py": "A = 1\n",
            "rmp/b.py": "def f():\n    from rmp.c import g\n    return g\n",  # a deferred import
            "rmp/c.py": "from . import b\n\ndef g():\n    return b\n",  # a relative import
            "rmp/sub/__init__.py": "",
            "rmp/sub/d.py": "from ..a import A\nimport scenarios.e\n",  # up a level, and a layer breach
            "scenarios/__init__.py": "",
            "scenarios/e.py": "from rmp import a\nfrom scenarios import f\n",
            "scenarios/f.py": "import scenarios.e as e\n" + "x = 1\n" * 401,
            "viz/__init__.py": "",
            "robots/__init__.py": "",
        },
    )
    return tmp_path


def test_graph_reads_every_kind_of_import(tree):
    graph = import_graph(tree)
    assert graph["rmp"] == {"rmp.a"}
    assert graph["rmp.b"] == {"rmp.c"}
    assert graph["rmp.c"] == {"rmp.b"}
    assert graph["rmp.sub.d"] == {"rmp.a", "scenarios.e"}
    assert graph["scenarios.e"] == {"rmp.a", "scenarios.f"}


def test_cycles_are_found_and_named(tree):
    found = cycles(import_graph(tree))
    assert sorted(found) == [["rmp.b", "rmp.c", "rmp.b"], ["scenarios.e", "scenarios.f", "scenarios.e"]]


def test_declared_imports_are_read_from_the_layer_paragraph():
    assert declared_imports("Core.\n\nLayer: may import no other package of the project.") == set()
    assert declared_imports("Top.\n\nLayer: may import ``rmp``, ``robots`` and\n``viz``; it is the top.") == {
        "rmp",
        "robots",
        "viz",
    }
    assert declared_imports("Figures.\n\nLayer: may import ``rmp`` (:mod:`rmp.centroids`); not ``viz``.") == {
        "rmp"
    }
    assert declared_imports("No layer paragraph here.") is None


def test_layer_breaches_and_large_modules_are_found(tree):
    assert layer_violations(import_graph(tree)) == ["rmp.sub.d -> scenarios.e"]
    assert oversized(tree) == {"scenarios.f": 402}
