"""``aotfit`` command line: thin wrappers that parse options, call the library, print.

Every command has ``--json``, which prints exactly one JSON object on stdout and
nothing else. Bad input (an unreadable log, a malformed spec, a bad database)
prints one line on stderr and exits with code 2, no traceback. Heavy modules
are imported inside the commands so that ``aotfit --help`` starts quickly.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

from aotfit import __version__
from aotfit.cli_common import db_label as _label
from aotfit.cli_common import (
    bound_option,
    fit_bounds,
    log_descriptions,
    log_options,
    read_inputs,
)
from aotfit.jsonout import dumps as _dump


class _Group(click.Group):
    """A group that turns the library's input errors into one line and exit code 2."""

    def invoke(self, ctx: click.Context) -> Any:
        from aotfit.errors import DatabaseError

        try:
            return super().invoke(ctx)
        except (ValueError, DatabaseError, FileNotFoundError, PermissionError) as exc:
            if isinstance(exc, click.ClickException):
                raise
            click.echo(f"aotfit: error: {exc}", err=True)
            ctx.exit(2)


def _show_progress(as_json: bool) -> bool:
    return not as_json and sys.stderr.isatty()


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="aotfit")
def main() -> None:
    """Identify friction-model parameters from tribometer and shaker-rig logs."""


# --------------------------------------------------------------------------- fit
@main.command()
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--model", "spec", required=True, help="Model spec, e.g. 'stribeck+viscous'.")
@click.option(
    "--method",
    type=click.Choice(["pso+lsq", "pso", "lsq"]),
    default="pso+lsq",
    show_default=True,
    help="Global search, local refinement, or both.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the particle swarm.")
@click.option("--stages", is_flag=True, help="Fit per-stage steady means of tribometer logs.")
@click.option(
    "--db",
    "db_path",
    default="aotfit.sqlite",
    show_default=True,
    envvar="AOTFIT_DB",
    show_envvar=True,
    help="Parameter database to store the fit in: a file, sqlite:///PATH or "
    "postgresql://USER@HOST:PORT/DBNAME.",
)
@click.option("--no-db", is_flag=True, help="Do not store the fit.")
@click.option("--out", type=click.Path(dir_okay=False), help="Also write the JSON result here.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@bound_option
@log_options
def fit(
    logs,
    spec,
    method,
    seed,
    stages,
    db_path,
    no_db,
    out,
    as_json,
    bound_texts,
    terms_file,
    log_opts,
):
    """Fit MODEL to LOGS (jointly: shared parameters) and store it in the database."""
    from aotfit.identify import fit as run_fit
    from aotfit.models import parse_spec
    from aotfit.summary import format_fit

    if not no_db:
        from aotfit.db.target import parse_target

        parse_target(db_path)  # a malformed --db fails before the fit, not after it
    model = parse_spec(spec) if not terms_file else None
    read = read_inputs(logs, terms_file, log_opts)
    model = model or parse_spec(spec)
    result = run_fit(
        model,
        read,
        method=method,
        seed=seed,
        stages=stages,
        progress=_show_progress(as_json),
        bounds=fit_bounds(bound_texts, log_opts, read),
    )
    doc = result.to_dict()
    doc.setdefault("level_kind", getattr(result, "level_kind", "coefficient"))
    fit_id = None
    if not no_db:
        from aotfit.db import Database

        with Database(db_path) as db:
            fit_id = db.record_fit(doc, log_descriptions(read))
    doc_out = {**doc, "fit_id": fit_id, "db": None if no_db else _label(db_path)}
    if out:
        Path(out).write_text(_dump(doc_out) + "\n", encoding="utf-8")
    if as_json:
        keys = (
            "model",
            "method",
            "seed",
            "success",
            "message",
            "params",
            "metrics",
            "warnings",
            "logs",
            "elapsed_s",
            "fit_id",
            "target",
            "level_kind",
            "mode",
            "nfev",
            "restarts",
            "agree",
            "sign",
            "at_bound",
        )
        click.echo(_dump({k: doc_out[k] for k in keys}))
    else:
        click.echo(format_fit(doc_out))


# --------------------------------------------------------------------------- models
@main.command()
@click.option(
    "--terms",
    "terms_file",
    type=click.Path(dir_okay=False),
    help="Python file defining extra friction terms.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def models(terms_file, as_json):
    """List every friction term with its parameters, units and bounds."""
    from aotfit.models import all_terms, load_user_terms
    from aotfit.summary import format_terms

    if terms_file:
        load_user_terms(terms_file)
    terms = all_terms()
    if as_json:
        click.echo(_dump({"terms": [t.to_dict() for t in terms]}))
    else:
        click.echo(format_terms(terms))


# --------------------------------------------------------------------------- db
@main.group(cls=_Group)
def db() -> None:
    """Inspect, export and import the parameter database."""


def _db_option(f):
    return click.option(
        "--db",
        "db_path",
        default="aotfit.sqlite",
        show_default=True,
        envvar="AOTFIT_DB",
        show_envvar=True,
        help="Parameter database: a file, sqlite:///PATH or postgresql://USER@HOST:PORT/DBNAME.",
    )(f)


def _open_existing(db_path):
    from aotfit.db import open_existing

    return open_existing(db_path)


@db.command("list")
@_db_option
@click.option("--combo", help="Only this STEEL/FLUID/ROCK combination.")
@click.option("--model", "spec", help="Only fits of this model spec.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def db_list(db_path, combo, spec, as_json):
    """List the stored fits, newest last."""
    from aotfit.summary import format_table

    with _open_existing(db_path) as d:
        rows = d.list_fits(combo=combo, model=_canon(spec))
    if as_json:
        click.echo(_dump({"db": _label(db_path), "fits": rows}))
    else:
        cols = [
            "id",
            "created_at",
            "steel",
            "fluid",
            "rock",
            "model",
            "method",
            "rmse",
            "nrmse",
            "n_logs",
            "success",
            "level_kind",
        ]
        click.echo(format_table(rows, cols) if rows else "no fits")


def _canon(spec):
    if not spec:
        return None
    from aotfit.models import parse_spec

    return parse_spec(spec).spec


@db.command("show")
@click.argument("fit_id", type=int)
@_db_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def db_show(fit_id, db_path, as_json):
    """Show one fit: parameters with standard errors, metrics, logs, warnings."""
    from aotfit.summary import format_fit

    with _open_existing(db_path) as d:
        doc = d.get_fit(fit_id)
    click.echo(_dump(doc) if as_json else format_fit(doc))


@db.command("export")
@_db_option
@click.option(
    "--format", "fmt", type=click.Choice(["json", "csv"]), default="json", show_default=True
)
@click.option("--combo", help="Only this STEEL/FLUID/ROCK combination.")
@click.option("--model", "spec", help="The latest fit of this model per combination.")
@click.option(
    "--all", "all_fits", is_flag=True, help="Every fit, not only the latest per combination."
)
@click.option("--out", type=click.Path(dir_okay=False), help="Write to a file instead of stdout.")
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print one JSON object: format, out, number of sets, and the export itself "
    "(its document for --format json, its text for csv) unless --out took it.",
)
def db_export(db_path, fmt, combo, spec, all_fits, out, as_json):
    """Export parameter sets (JSON: the file aotsim reads) or a CSV table."""
    import json as _json

    with _open_existing(db_path) as d:
        text = d.export(fmt, combo=combo, model=_canon(spec), all_fits=all_fits)
    if out:
        Path(out).write_text(text if text.endswith("\n") else text + "\n", encoding="utf-8")
        if not as_json:
            click.echo(f"wrote {out}", err=True)
    if as_json:
        rows = text.strip().splitlines()
        n_sets = len(_json.loads(text)["sets"]) if fmt == "json" else max(len(rows) - 1, 0)
        doc = {"format": fmt, "out": out, "sets": n_sets}
        if not out:
            doc["export"] = _json.loads(text) if fmt == "json" else text
        click.echo(_dump(doc))
    elif not out:
        click.echo(text)


@db.command("import")
@click.argument("file", type=click.Path(dir_okay=False, exists=True))
@_db_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def db_import(file, db_path, as_json):
    """Import a JSON export (one transaction: all sets or none)."""
    from aotfit.db import Database

    with Database(db_path) as d:
        ids = d.import_export(Path(file))
    if as_json:
        click.echo(_dump({"db": _label(db_path), "imported": ids}))
    else:
        click.echo(f"imported {len(ids)} fit(s) into {_label(db_path)}: ids {ids}")


@db.command("schema")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (the schema).")
def db_schema(as_json):
    """Print the JSON Schema of the export format (what `db export` writes, `db import` reads)."""
    from aotfit.db import json_schema

    click.echo(_dump(json_schema()))


@db.command("migrate")
@_db_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def db_migrate(db_path, as_json):
    """Bring a database of an older schema version up to this aotkit's (one transaction).

    SQLite files are migrated whenever they are opened; a PostgreSQL database, shared
    by a lab, only by this command.
    """
    from aotfit.db import SCHEMA_VERSION, open_existing

    with open_existing(db_path, migrate=True) as d:
        before = d.migrated_from
    if as_json:
        click.echo(
            _dump({"db": _label(db_path), "from_version": before, "version": SCHEMA_VERSION})
        )
    elif before is None:
        click.echo(f"{_label(db_path)}: schema version {SCHEMA_VERSION}, nothing to migrate")
    else:
        click.echo(f"{_label(db_path)}: migrated from schema version {before} to {SCHEMA_VERSION}")


def _add_optional_commands() -> None:
    """Commands from sibling modules (compare, diagnose, explain, plan), when present."""
    try:
        from aotfit.cli_diagnose import COMMANDS
    except ImportError:
        return
    for cmd in COMMANDS:
        main.add_command(cmd)
    try:
        from aotfit.cli_plan import COMMANDS as PLAN_COMMANDS
    except ImportError:
        return
    for cmd in PLAN_COMMANDS:
        main.add_command(cmd)


_add_optional_commands()


if __name__ == "__main__":
    main()
