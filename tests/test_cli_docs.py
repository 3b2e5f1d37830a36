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


def _leaves(group, prefix):
    import click

    for name, cmd in sorted(group.commands.items()):
        if isinstance(cmd, click.Group):
            yield from _leaves(cmd, f"{prefix} {name}")
        else:
            yield f"{prefix} {name}", cmd


def test_every_command_has_json_as_the_readme_says():
    """README: "Every command has --json (exactly one JSON object on stdout)"."""
    from aotfit.cli import main as aotfit_main
    from aotsim.cli import main as aotsim_main

    assert "Every command has `--json`" in (ROOT / "README.md").read_text(encoding="utf-8")
    leaves = [*_leaves(aotfit_main, "aotfit"), *_leaves(aotsim_main, "aotsim")]
    assert len(leaves) >= 15
    missing = [name for name, cmd in leaves if "--json" not in {o for p in cmd.params
                                                                 for o in p.opts}]  # fmt: skip
    assert missing == []
