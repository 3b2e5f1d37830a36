#!/usr/bin/env python
"""Write the component graph of aotfit and aotsim into docs/architecture.md.

A *component* is a subpackage (``aotfit.logs``) or a top-level module
(``aotfit.data``) of either package; the CLI modules (``cli``, ``cli_*``) are
one component per package. An edge A -> B means some module of A imports some
module of B (``scripts/import_graph.py`` reads the imports from the source).
The leaves that nearly everything imports (errors, units, JSON helpers) are
listed apart so that the graph shows the data flow.

The graph goes between the ``<!-- graph:begin -->`` / ``<!-- graph:end -->``
markers of docs/architecture.md; ``tests/test_layout.py`` checks that the page
is current. Run: ``python scripts/make_architecture_docs.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from import_graph import ROOT, import_graph  # noqa: E402

DOC = ROOT / "docs" / "architecture.md"
BEGIN, END = "<!-- graph:begin -->", "<!-- graph:end -->"
#: imported from nearly everywhere: shown as a note, not as edges
LEAVES = ("aotfit.errors", "aotfit.jsonout", "aotsim.errors", "aotsim.units")


def component(module: str) -> str:
    """``aotfit.logs.parse`` -> ``aotfit.logs``; ``aotsim.cli_field`` -> ``aotsim.cli``."""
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


def updated(text: str) -> str:
    """``text`` with the block between the markers replaced by :func:`render`."""
    i, j = text.index(BEGIN), text.index(END)
    return text[: i + len(BEGIN)] + "\n" + render() + text[j:]


def main() -> None:
    DOC.write_text(updated(DOC.read_text(encoding="utf-8")), encoding="utf-8")
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
