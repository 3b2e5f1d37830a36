"""Layout of the packages (issue 11): no import cycles, modules that fit in a head.

The import graph is read from the source (``ast``), not by importing: every
``import`` / ``from … import`` of a module, at module level or inside a
function (a lazy import still closes a cycle), except those under
``if TYPE_CHECKING:`` (annotations only, never run). ``from pkg import name``
is an edge to ``pkg.name`` when that is a module, else to ``pkg``; importing
``pkg.sub`` also runs ``pkg/__init__.py``, so it is an edge to ``pkg`` too,
unless the importer lives inside ``pkg`` (a package importing its own
submodules is no cycle).

Asserted for both packages (``ASSERTED``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("aotfit", "aotsim")
ASSERTED = ("aotfit", "aotsim")
MAX_LINES = 500

#: modules allowed over MAX_LINES, with the reason (name -> reason)
LONG_MODULES: dict[str, str] = {
    "aotsim.case": (
        "one job, a case file read into plain objects: the table of keys with their "
        "units and defaults, the builders that read it and the Case object (overrides, "
        "replace) belong together; 717 lines with the hook-load-only reading and the pump (issue 9)"
    ),
}

#: import cycles known and being fixed elsewhere: members -> reason
KNOWN_CYCLES: dict[frozenset[str], str] = {}


def _modules() -> dict[str, Path]:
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
    mods = _modules()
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


def _asserted(name: str) -> bool:
    return any(name == p or name.startswith(p + ".") for p in ASSERTED)


def _cycle_path(graph: dict[str, set[str]], comp: frozenset[str]) -> str:
    """One closed path through a cycle, for the failure message."""
    start = min(comp)
    path, seen = [start], {start}
    while True:
        nxt = sorted(w for w in graph[path[-1]] if w in comp)
        back = [w for w in nxt if w == start]
        if back and len(path) > 1:
            return " -> ".join(path + [start])
        fresh = [w for w in nxt if w not in seen]
        if not fresh:
            return " -> ".join(path + [nxt[0]])
        path.append(fresh[0])
        seen.add(fresh[0])


def test_graph_sees_the_known_edges():
    g = import_graph()
    assert "aotsim.wob" in g["aotsim.solver.frontend"]
    assert "aotsim.solver.kernels" in g["aotsim.solver.numpy_twin"]
    assert "aotsim.solver" in g["aotsim.runner"]  # a lazy import inside a function counts
    # TYPE_CHECKING-only imports do not
    assert "aotsim.friction" not in g["aotsim.solver.kernels"]


def test_no_import_cycles():
    g = import_graph()
    bad = [
        _cycle_path(g, c)
        for c in cycles(g)
        if c not in KNOWN_CYCLES and any(_asserted(m) for m in c)
    ]
    assert not bad, "import cycles:\n  " + "\n  ".join(bad)


@pytest.mark.parametrize("pkg", ASSERTED)
def test_modules_fit_in_a_head(pkg):
    long = {}
    for name, path in _modules().items():
        if name == pkg or name.startswith(pkg + "."):
            n = len(path.read_text(encoding="utf-8").splitlines())
            if n > MAX_LINES:
                long[name] = n
    unexplained = {m: n for m, n in long.items() if m not in LONG_MODULES}
    assert not unexplained, (
        f"modules over {MAX_LINES} lines (split them along their seams, or add them to "
        f"LONG_MODULES with a reason): {unexplained}"
    )
    stale = [m for m in LONG_MODULES if (m == pkg or m.startswith(pkg + ".")) and m not in long]
    assert not stale, f"LONG_MODULES lists modules no longer over {MAX_LINES} lines: {stale}"
    for m, why in LONG_MODULES.items():
        assert why.strip(), f"LONG_MODULES[{m!r}] needs a reason"
