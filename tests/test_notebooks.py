"""The example notebooks run in a fresh kernel, draw the figures they show, and the docs
render them (issue 22). Executed with nbclient on the kernel of this environment."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import make_notebook_docs as nbdocs  # noqa: E402

NOTEBOOKS = sorted((ROOT / "examples").glob("*.ipynb"))


def test_there_is_a_notebook():
    assert [p.name for p in NOTEBOOKS] == ["notebook_walkthrough.ipynb"], NOTEBOOKS


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_draws_what_it_shows(path):
    nb = nbdocs.execute(path)  # an error cell raises CellExecutionError
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        kinds = {k for o in cell.get("outputs", []) for k in o.get("data", {})}
        errors = [o for o in cell.get("outputs", []) if o.output_type == "error"]
        assert not errors, errors
        if ".plot(" in cell.source:  # a cell that draws shows a figure
            assert "image/png" in kinds, cell.source
        if cell.source.strip().splitlines()[-1].strip() in ("d", "ex", "table", "res"):
            assert "text/html" in kinds, cell.source  # a result shows itself as a table
    # the page in docs/ shows this notebook's code, cell for cell
    page = (ROOT / "docs" / f"{path.stem}.md").read_text(encoding="utf-8")
    for src in nbdocs.code_cells(nb):
        assert f"```python\n{src}\n```" in page, (
            f"docs/{path.stem}.md is stale: run python scripts/make_notebook_docs.py"
        )
