"""``aotfit compare | diagnose | explain``: thin commands over :mod:`aotfit.diagnose`.

Each parses its options, calls the library, prints. ``--json`` prints exactly
one JSON object on stdout and nothing else; bad input prints one line on
stderr and exits with code 2; progress goes to stderr only on a terminal.
Heavy modules are imported inside the commands. ``COMMANDS`` lists them for
the ``aotfit`` group.
"""

from __future__ import annotations

import functools
import shlex
import sys

import click

from aotfit.cli_common import (
    bound_option,
    db_label,
    fit_bounds,
    log_descriptions,
    log_options,
    read_inputs,
)
from aotfit.jsonout import dumps as _dump


def _input_errors(fn):
    """Turn the library's input errors into one stderr line and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except click.ClickException:
            raise
        except (ValueError, OSError) as exc:
            click.echo(f"aotfit: error: {exc}", err=True)
            sys.exit(2)

    return wrapper


def _common(f):
    f = click.option(
        "--png-dir",
        type=click.Path(file_okay=False),
        help="Write the report's figures as PNG files into this folder.",
    )(f)
    f = click.option(
        "--report",
        "report_path",
        type=click.Path(dir_okay=False),
        help="Write a self-contained HTML report (figures embedded).",
    )(f)
    f = click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")(f)
    f = click.option(
        "--seed",
        type=int,
        default=0,
        show_default=True,
        help="Seed of the particle swarm and the refit screens.",
    )(f)
    f = click.option(
        "--stages", is_flag=True, help="Fit per-stage steady means of tribometer logs."
    )(f)
    f = log_options(f)
    f = bound_option(f)
    f = click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False))(f)
    return f


def _progress(as_json: bool):
    if as_json or not sys.stderr.isatty():
        return None
    return lambda msg: click.echo(f"  … {msg}", err=True)


def _outputs(obj, report_path, png_dir, as_json):
    from aotfit.report import write_pngs, write_report

    paths = []
    if report_path:
        paths.append(str(write_report(obj, report_path)))
    if png_dir:
        paths += [str(p) for p in write_pngs(obj, png_dir)]
    if paths and not as_json:
        click.echo("wrote " + ", ".join(paths))


def _store_applied(result, data, db_path):
    """Store the refit of ``diagnose --apply`` with its logs; return its fit id (or None)."""
    if result.applied is None:
        return None
    from aotfit.db import Database

    doc = result.applied.to_dict()
    doc.setdefault("level_kind", getattr(result.applied, "level_kind", "coefficient"))
    with Database(db_path) as db:
        return db.record_fit(doc, log_descriptions(data))


def _command_line(logs, spec: str, extra: str = "") -> str:
    import shlex

    return (
        "aotfit fit "
        + " ".join(shlex.quote(p) for p in logs)
        + f" --model {shlex.quote(spec)}{extra}"
    )


@click.command()
@_common
@click.option(
    "--model",
    "specs",
    multiple=True,
    required=True,
    help="Model spec; repeat for every model to compare.",
)
@_input_errors
def compare(
    logs, specs, bound_texts, terms_file, stages, seed, log_opts, as_json, report_path, png_dir
):
    """Fit every --model on the same LOGs and print one comparison table."""
    from aotfit import diagnose as dg
    from aotfit.report import format_comparison

    data = read_inputs(logs, terms_file, log_opts)
    result = dg.compare(
        list(specs),
        data,
        stages=stages,
        seed=seed,
        progress=_progress(as_json),
        bounds=fit_bounds(bound_texts, log_opts, data),
    )
    click.echo(_dump(result.to_dict()) if as_json else format_comparison(result))
    _outputs(result, report_path, png_dir, as_json)


@click.command()
@_common
@click.option("--model", "spec", required=True, help="Model spec, e.g. 'stribeck'.")
@click.option("--apply", is_flag=True, help="Refit with the suggested model and show before/after.")
@click.option(
    "--db",
    "db_path",
    help="With --apply: store the refit in this parameter database (a file, sqlite:///PATH "
    "or postgresql://USER@HOST:PORT/DBNAME).",
)
@_input_errors
def diagnose(
    logs,
    spec,
    apply,
    db_path,
    bound_texts,
    terms_file,
    stages,
    seed,
    log_opts,
    as_json,
    report_path,
    png_dir,
):
    """Where --model fails on LOGs, which effect is missing, and what to fit next."""
    from aotfit import diagnose as dg
    from aotfit.report import format_diagnosis

    if db_path and not apply:
        raise click.UsageError("--db stores the refit of --apply: give --apply too")
    data = read_inputs(logs, terms_file, log_opts)
    bounds = fit_bounds(bound_texts, log_opts, data)
    result = dg.diagnose(
        spec,
        data,
        stages=stages,
        seed=seed,
        apply=apply,
        progress=_progress(as_json),
        bounds=bounds,
    )
    stored = _store_applied(result, data, db_path) if apply and db_path else None
    if as_json:
        doc = result.to_dict()
        if stored is not None:
            doc["applied"] = {**doc.get("applied", {}), "fit_id": stored, "db": db_label(db_path)}
        click.echo(_dump(doc))
    else:
        if stored is not None:
            click.echo(f"stored the refit as fit {stored} in {db_label(db_path)}")
        opts = (" --stages" if stages else "") + (f" --terms {terms_file}" if terms_file else "")
        opts += "".join(f" --bound {shlex.quote(t)}" for t in bound_texts)
        click.echo(
            format_diagnosis(result, next_command=_command_line(logs, result.suggested_model, opts))
        )
    _outputs(result, report_path, png_dir, as_json)


@click.command()
@_common
@click.option("--model", "spec", default="coulomb", show_default=True, help="Starting model spec.")
@click.option(
    "--max-steps",
    type=click.IntRange(0, 20),
    default=4,
    show_default=True,
    help="At most this many terms are added.",
)
@_input_errors
def explain(
    logs,
    spec,
    max_steps,
    bound_texts,
    terms_file,
    stages,
    seed,
    log_opts,
    as_json,
    report_path,
    png_dir,
):
    """Diagnose, add the top finding, refit; repeat until adequate, one line per step."""
    from aotfit import diagnose as dg
    from aotfit.report import format_step

    data = read_inputs(logs, terms_file, log_opts)
    on_step = None if as_json else (lambda s: click.echo(format_step(s)))
    result = dg.explain(
        spec,
        data,
        max_steps=max_steps,
        stages=stages,
        seed=seed,
        progress=_progress(as_json),
        on_step=on_step,
        bounds=fit_bounds(bound_texts, log_opts, data),
    )
    if as_json:
        click.echo(_dump(result.to_dict()))
    else:
        click.echo(f"verdict: {result.verdict} (final model {result.final_model})")
    _outputs(result, report_path, png_dir, as_json)


COMMANDS = [compare, diagnose, explain]
