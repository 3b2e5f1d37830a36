#!/usr/bin/env python
"""The import graph of aotfit and aotsim, read from the source (``ast``), not by importing.

Every ``import`` / ``from … import`` of a module, at module level or inside a
function (a lazy import still closes a cycle), except those under
``if TYPE_CHECKING:`` (annotations only, never run). ``from pkg import name``
is an edge to ``pkg.name`` when that is a module, else to ``pkg``; importing
``pkg.sub`` also runs ``pkg/__init__.py``, so it is an edge to ``pkg`` too,
unless the importer lives inside ``pkg`` (a package importing its own
submodules is no cycle).

Used by ``tests/test_layout.py`` (no cycles, module sizes) and by
``scripts/make_architecture_docs.py`` (the graph in ``docs/architecture.md``).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("aotfit", "aotsim")


def modules() -> dict[str, Path]:
    """Dotted name -> file, for every module of PACKAGES (a package is its __init__)."""
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = f
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement, skipping the bodies of ``if TYPE_CHECKING:``."""
    found: list[ast.Import | ast.ImportFrom] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of PACKAGES it imports."""
    mods = modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        here = name if is_pkg else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names)
                continue
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                src = ".".join(base + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            for a in node.names:
                sub = f"{src}.{a.name}"
                targets.add(sub if sub in mods else src)
        for t in targets:
            while t and t not in mods:  # `import aotsim.solver.kernels.x` style: nearest module
                t = t.rpartition(".")[0]
            if not t:
                continue
            # importing pkg.sub runs pkg/__init__ first (unless we are inside pkg)
            parts = t.split(".")
            for k in range(1, len(parts) + 1):
                anc = ".".join(parts[:k])
                inside = name == anc or name.startswith(anc + ".")
                if anc in mods and anc != name and (k == len(parts) or not inside):
                    graph[name].add(anc)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """Strongly connected components with more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[frozenset[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(frozenset(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return sorted(out, key=sorted)
