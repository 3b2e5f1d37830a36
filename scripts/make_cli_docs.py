#!/usr/bin/env python
"""Write ``docs/cli.md``, the command-line reference, from the click commands' own help.

``tests/test_cli_docs.py`` checks that the file matches what this script makes, so the
reference cannot drift from ``--help``. Run it after changing a command:
``python scripts/make_cli_docs.py``.
"""

from __future__ import annotations

from pathlib import Path

import click

ROOT = Path(__file__).resolve().parents[1]


def _walk(cmd: click.Command, name: str, out: list[str], parent=None) -> None:
    # the command's own context settings (help option names ...), inherited as click does
    settings = {"terminal_width": 100, "max_content_width": 100, **cmd.context_settings}
    ctx = click.Context(cmd, info_name=name.split()[-1], parent=parent, **settings)
    out.append(f"## `{name}`\n\n```\n{cmd.get_help(ctx).rstrip()}\n```\n")
    if isinstance(cmd, click.Group):
        for sub in sorted(cmd.list_commands(ctx)):
            _walk(cmd.get_command(ctx, sub), f"{name} {sub}", out, ctx)


def render() -> str:
    from aotfit.cli import main as aotfit_main
    from aotsim.cli import main as aotsim_main

    out = [
        "# Command-line reference\n",
        "Generated from the commands' `--help` by `scripts/make_cli_docs.py`; a test keeps "
        "it in step with the code. Every command with `--json` prints exactly one JSON "
        "object on stdout; bad input prints one line on stderr and exits with code 2.\n",
    ]
    _walk(aotfit_main, "aotfit", out)
    _walk(aotsim_main, "aotsim", out)
    return "\n".join(out)


def main() -> None:
    path = ROOT / "docs" / "cli.md"
    path.write_text(render(), encoding="utf-8")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
