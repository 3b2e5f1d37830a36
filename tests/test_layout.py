"""Layout of the packages (issue 11): no import cycles, modules that fit in a head.

The import graph is read from the source by ``scripts/import_graph.py`` (its
docstring says which imports count as edges).

Asserted for both packages (``ASSERTED``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from import_graph import cycles, import_graph, modules  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ASSERTED = ("aotfit", "aotsim")
MAX_LINES = 500

#: modules allowed over MAX_LINES, with the reason (name -> reason)
LONG_MODULES: dict[str, str] = {
    "aotfit.models.engine": (
        "520 lines after issue 20 merged two features into it (rate-and-state through the rig "
        "and the known-load coefficient target): the Series dataclass (about 170 lines) is "
        "its seam and moves to aotfit/models/series.py next (issue 21 reworks this kernel)"
    ),
}

#: import cycles known and being fixed elsewhere: members -> reason
KNOWN_CYCLES: dict[frozenset[str], str] = {}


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
    assert "aotsim.solver.wob" in g["aotsim.solver.frontend"]
    assert "aotsim.solver.kernels" in g["aotsim.solver.numpy_twin"]
    assert "aotsim.solver" in g["aotsim.field.runner"]  # a lazy import inside a function counts
    # TYPE_CHECKING-only imports do not
    assert "aotsim.case.friction" not in g["aotsim.solver.kernels"]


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
    for name, path in modules().items():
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


def test_architecture_page_shows_todays_graph():
    import make_architecture_docs as arch

    text = arch.DOC.read_text(encoding="utf-8")
    assert arch.updated(text) == text, (
        "docs/architecture.md is stale: run python scripts/make_architecture_docs.py"
    )


@pytest.mark.parametrize("pkg", ASSERTED)
def test_the_package_face_names_what_it_documents_and_imports_nothing_heavy(pkg):
    """``from aotfit import diagnose`` works; ``import aotfit`` alone loads no numeric stack."""
    import importlib
    import subprocess

    mod = importlib.import_module(pkg)
    clash = [n for n in mod._FACE if (ROOT / pkg / n).is_dir()]
    assert not clash, f"{clash} are subpackages of {pkg}: a face name would shadow them"
    for name, where in mod._FACE.items():
        obj = getattr(mod, name)
        assert obj is getattr(importlib.import_module(where), name), name
        assert name in mod.__doc__, f"{pkg}'s docstring does not name {name}"
    code = (
        f"import sys, {pkg}; heavy = [m for m in ('numpy', 'numba', 'lmfit', 'pandas', "
        "'matplotlib') if m in sys.modules]; print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"import {pkg} loads {out.stdout.strip()}"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        getattr(mod, "nope")
