#!/usr/bin/env python
"""Write the component graph of aotfit and aotsim into docs/architecture.md.

A *component* is a subpackage (``aotfit.logs``) or a top-level module
(``aotfit.data``) of either package; the CLI modules (``cli``, ``cli_*``) are
one component per package. An edge A -> B means some module of A imports some
module of B (``scripts/import_graph.py`` reads the imports from the source).
The leaves that nearly everything imports (errors, units, JSON helpers) are
listed apart so that the graph shows the data flow.

The graph goes between the ``<!-- graph:begin -->`` / ``<!-- graph:end -->``
markers of docs/architecture.md, the tree of every package and module with the
first paragraph of its docstring between ``<!-- tree:begin -->`` /
``<!-- tree:end -->``; ``tests/test_layout.py`` checks that the page is current.
Run: ``python scripts/make_architecture_docs.py``.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from import_graph import PACKAGES, ROOT, import_graph  # noqa: E402

DOC = ROOT / "docs" / "architecture.md"
BEGIN, END = "<!-- graph:begin -->", "<!-- graph:end -->"
TREE_BEGIN, TREE_END = "<!-- tree:begin -->", "<!-- tree:end -->"
#: imported from nearly everywhere: shown as a note, not as edges
LEAVES = ("aotfit.errors", "aotfit.htmlout", "aotfit.jsonout", "aotsim.errors", "aotsim.units")


def component(module: str) -> str:
    """``aotfit.logs.parse`` -> ``aotfit.logs``; ``aotsim.cli.field`` -> ``aotsim.cli``."""
    parts = module.split(".")
    if len(parts) == 1:
        return module
    head = parts[1]
    if head == "cli" or head.startswith("cli_"):
        head = "cli"
    return f"{parts[0]}.{head}"


def component_graph() -> dict[str, set[str]]:
    """Component -> the components it imports (no self edges, no leaves, no package roots)."""
    out: dict[str, set[str]] = {}
    for mod, targets in import_graph().items():
        a = component(mod)
        if a in ("aotfit", "aotsim") or a in LEAVES:
            continue
        out.setdefault(a, set())
        for t in targets:
            b = component(t)
            if b != a and b not in LEAVES and b not in ("aotfit", "aotsim"):
                out[a].add(b)
    return out


def render() -> str:
    """The Markdown between the markers: a mermaid graph and the same edges as a list."""
    g = component_graph()
    lines = ["```mermaid", "graph TD"]
    for a in sorted(g):
        for b in sorted(g[a]):
            lines.append(f"    {a.replace('.', '_')}[{a}] --> {b.replace('.', '_')}[{b}]")
    lines.append("```")
    lines.append("")
    lines.append("| component | imports |")
    lines.append("|---|---|")
    for a in sorted(g):
        deps = ", ".join(f"`{b}`" for b in sorted(g[a])) or "—"
        lines.append(f"| `{a}` | {deps} |")
    lines.append("")
    lines.append(
        "Imported from nearly everywhere and left out above: "
        + ", ".join(f"`{m}`" for m in LEAVES)
        + "."
    )
    return "\n".join(lines) + "\n"


def summary_line(path: Path) -> str:
    """The first paragraph of a module's docstring on one line (empty when it has none)."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return " ".join(doc.strip().split("\n\n")[0].split())


def render_tree() -> str:
    """Every package folder and module of PACKAGES, indented, with its docstring's first line."""
    lines = ["```"]

    def walk(folder: Path, depth: int) -> None:
        pad = "    " * depth
        init = folder / "__init__.py"
        lines.append(f"{pad}{folder.name}/".ljust(34) + summary_line(init))
        for f in sorted(folder.glob("*.py")):
            if f.name != "__init__.py":
                lines.append(f"{pad}    {f.name}".ljust(34) + summary_line(f))
        for sub in sorted(d for d in folder.iterdir() if (d / "__init__.py").is_file()):
            walk(sub, depth + 1)

    for pkg in PACKAGES:
        walk(ROOT / pkg, 0)
    lines.append("```")
    return "\n".join(lines) + "\n"


def _between(text: str, begin: str, end: str, body: str) -> str:
    i, j = text.index(begin), text.index(end)
    return text[: i + len(begin)] + "\n" + body + text[j:]


def updated(text: str) -> str:
    """``text`` with the blocks between the markers replaced by :func:`render_tree` and
    :func:`render`."""
    return _between(_between(text, TREE_BEGIN, TREE_END, render_tree()), BEGIN, END, render())


def main() -> None:
    DOC.write_text(updated(DOC.read_text(encoding="utf-8")), encoding="utf-8")
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
