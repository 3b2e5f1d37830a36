"""docs/cli.md is exactly what the commands' --help says (regenerate: scripts/make_cli_docs.py).

The reference is rendered in a fresh interpreter: click caches each command's help
option the first time it is built, so help text rendered after other tests have
invoked commands directly could differ from what a user sees.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_cli_reference_matches_help():
    code = (
        "import sys; sys.path.insert(0, 'scripts'); import make_cli_docs; "
        "sys.stdout.write(make_cli_docs.render())"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    actual = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert actual == res.stdout, "docs/cli.md is stale: run python scripts/make_cli_docs.py"
