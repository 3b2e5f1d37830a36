"""``aotsim wob`` and ``aotsim sweep``: field answers per steel–fluid–rock combination.

Thin commands: they parse options, load the case and the parameter sets, call
:mod:`aotsim.field.combos` / :mod:`aotsim.field.sweep`, and print. ``--json`` prints one
JSON object; bad input exits with code 2 and one line on stderr (the group in
:mod:`aotsim.cli` does that).
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from aotfit.jsonout import dumps as _dump
from aotsim.cli.common import (
    INDEX_CHOICES,
    INDEX_OPTION_HELP,
    SET_OPTION_HELP,
    THREADS_OPTION_HELP,
)


def load_sets(db_path: str | None, params_file: str | None, model: str | None) -> tuple[dict, str]:
    """Parameter sets by combination from a database (latest per combo) or an export file."""
    src = load_source(db_path, params_file, model)
    return src.latest, src.label


def load_source(db_path: str | None, params_file: str | None, model: str | None):
    """The sets of a database or export file: latest per combination and every fit
    (:class:`aotsim.field.psets.SetSource`, whose ``competing`` the band runs)."""
    from aotsim.field.psets import read_sets

    canon = None
    if model:
        from aotfit.models import parse_spec

        canon = parse_spec(model).spec
    if not (db_path or params_file):
        raise click.UsageError("give --db DB or --params FILE")
    return read_sets(db_path, params_file, canon)


def _html_page(title: str, body: str) -> str:
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
        + title
        + "</title><style>body{font-family:sans-serif;margin:2em;max-width:70em}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;"
        "text-align:right}th{background:#eee}</style></head><body>" + body + "</body></html>"
    )


def _png_tag(path: Path) -> str:
    import base64

    data = base64.b64encode(path.read_bytes()).decode()
    return f"<img alt='{path.stem}' src='data:image/png;base64,{data}'>"


def write_wob_report(table, path: str | Path) -> Path:
    """Self-contained HTML: the ΔWOB table and the bar chart (embedded PNG)."""
    import tempfile

    from aotsim.field.combos import plot_wob_table

    path = Path(path)
    with tempfile.TemporaryDirectory() as tmp:
        png = Path(tmp) / "wob.png"
        plot_wob_table(table, png)
        img = _png_tag(png)
    import html

    head = (
        "<tr><th>combination</th><th>model</th><th>fit</th><th>ΔWOB [kN]</th>"
        "<th>net [kN]</th><th>static→dynamic [kN]</th>"
        "<th>90 % interval [kN]</th><th>model-form band [kN]</th><th>flags</th>"
        "<th>vibration length [m]</th>"
        "<th>friction before [kN]</th><th>after [kN]</th><th>hook load [kN]</th></tr>"
    )
    rows, notes = [], []
    for r in table.rows:
        iv = (
            f"{r.delta_wob_lo_N / 1e3:.2f} – {r.delta_wob_hi_N / 1e3:.2f}"
            if r.delta_wob_lo_N is not None
            else "–"
        )
        rows.append(
            f"<tr><td>{r.combo}</td><td>{r.model}</td><td>{r.fit_id}</td>"
            f"<td>{r.delta_wob_N / 1e3:.2f}</td><td>{_kn(r.indices.get('net_N'))}</td>"
            f"<td>{_kn(r.indices.get('static_to_dynamic_N'))}</td>"
            f"<td>{iv}</td><td>{_band_text(r, ' – ')}</td>"
            f"<td>{_flag_text(r)}</td>"
            f"<td>{r.vibration_length_m:.0f}</td><td>{r.friction_pre_N / 1e3:.1f}</td>"
            f"<td>{r.friction_avg_N / 1e3:.1f}</td><td>{r.hookload_avg_N / 1e3:.1f}</td></tr>"
        )
        cases = "".join(
            f"<li>{html.escape(c['name'])}: "
            + ("did not run" if c["delta_wob_N"] is None else f"{c['delta_wob_N'] / 1e3:.2f} kN")
            + "</li>"
            for c in (r.band or {}).get("cases", [])
        )
        if cases or r.notes:
            notes.append(
                f"<h3>{r.combo}</h3><ul>{cases}</ul>"
                + "".join(f"<p>{html.escape(n)}</p>" for n in r.notes)
            )
    miss = ("<p>No fit for: " + ", ".join(table.missing) + "</p>") if table.missing else ""
    legend = (
        f"<p>ΔWOB: the {_index_of(table)} reading (the case's [wob] index or --index); net: "
        "the mean wall friction the tool removes, what the bit feels; static→dynamic: the "
        "study's static friction at rest against the mean |friction| with the tool over "
        "the vibration zone (docs/solver.md). "
        "90 % interval: the fit's parameter uncertainty (--samples). Model-form band: the "
        "alternatives the lab data cannot decide (excitation reading, extrapolated terms, "
        "competing fits within ΔBIC 10, undetected terms at their detection limit, the tool "
        "spring when assumed, tool placement ±100 m). Flags: U = a parameter the "
        "fit did not identify matters at the wall, X = a term is extrapolated beyond the "
        "fitted speeds.</p>"
    )
    body = (
        f"<h1>ΔWOB per combination: {table.case}</h1>{img}{legend}<table>{head}"
        f"{''.join(rows)}</table>{miss}<h2>Band cases and notes</h2>{''.join(notes)}"
    )
    path.write_text(_html_page(f"ΔWOB {table.case}", body), encoding="utf-8")
    return path


def _kn(x) -> str:
    return "-" if x is None else f"{x / 1e3:.2f}"


def _index_of(table) -> str:
    return table.rows[0].index if table.rows else "net"


def _band_text(r, sep: str = "–") -> str:
    if r.band is None:
        return "-"
    return f"{r.band['low_N'] / 1e3:.1f}{sep}{r.band['high_N'] / 1e3:.1f}"


def _flag_text(r) -> str:
    return "".join(k for k, on in (("U", r.unidentified), ("X", r.extrapolated)) if on) or ""


def format_wob_table(table) -> str:
    lines = [f"case {table.case}" + (f", model {table.model}" if table.model else "")]
    mw = max([22] + [len(r.model) + 2 for r in table.rows])  # the model column fits every name
    hdr = (
        f"{'combination':<22}{'model':<{mw}}{'fit':>5}{'ΔWOB [kN]':>11}{'net':>8}{'st→dyn':>8}"
        f"{'90 % [kN]':>15}"
        f"{'band [kN]':>13}{'flags':>6}"
        f"{'vib. length [m]':>17}{'friction pre/avg [kN]':>23}{'hook load [kN]':>16}"
    )
    lines += [hdr, "-" * len(hdr)]
    for r in table.rows:
        iv = (
            f"{r.delta_wob_lo_N / 1e3:.2f}–{r.delta_wob_hi_N / 1e3:.2f}"
            if r.delta_wob_lo_N is not None
            else "-"
        )
        fr = f"{r.friction_pre_N / 1e3:.1f}/{r.friction_avg_N / 1e3:.1f}"
        lines.append(
            f"{r.combo:<22}{r.model:<{mw}}{str(r.fit_id):>5}{r.delta_wob_N / 1e3:>11.2f}"
            f"{_kn(r.indices.get('net_N')):>8}{_kn(r.indices.get('static_to_dynamic_N')):>8}"
            f"{iv:>15}{_band_text(r):>13}{_flag_text(r):>6}"
            f"{r.vibration_length_m:>17.0f}{fr:>23}{r.hookload_avg_N / 1e3:>16.1f}"
        )
    lines.append(
        f"ΔWOB: the {_index_of(table)} reading; net: the mean wall friction the tool removes "
        "(what the bit feels), st→dyn: the study's static friction at rest against the mean "
        "|friction| with the tool (docs/solver.md) [kN]"
    )
    if table.missing:
        lines.append("missing (no fit): " + ", ".join(table.missing))
    if any(r.band for r in table.rows):
        lines.append(
            "band: the model-form band (excitation reading, extrapolated terms, competing "
            "fits within ΔBIC 10, undetected terms at their detection limit, tool spring when "
            "assumed, tool ±100 m); flags: U unidentified parameter that matters, "
            "X term extrapolated beyond the fitted speeds"
        )
    for r in table.rows:
        for n in r.notes:
            lines.append(f"note {r.combo}: {n}")
    return "\n".join(lines)


@click.command("wob")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "--db",
    "db_path",
    help="Parameter database, latest fit per combination: a file, sqlite:///PATH or "
    "postgresql://USER@HOST:PORT/DBNAME.",
)
@click.option(
    "--params",
    "params_file",
    type=click.Path(dir_okay=False, exists=True),
    help="Parameter-set export (aotfit db export) instead of a database.",
)
@click.option(
    "--combo", "combos", multiple=True, help="STEEL/FLUID/ROCK (repeatable); default all 12."
)
@click.option("--model", help="Use the latest fit of this model spec per combination.")
@click.option(
    "--samples",
    type=int,
    default=0,
    show_default=True,
    help="Parameter sets drawn from each fit's covariance for a 90 % interval.",
)
@click.option("--seed", type=int, default=0, show_default=True)
@click.option(
    "--workers",
    type=int,
    default=0,
    show_default=True,
    help="Dask worker processes (0: run here, serially).",
)
@click.option("--scheduler", help="Address of a running Dask scheduler.")
@click.option("--threads", type=click.IntRange(min=1), metavar="N", help=THREADS_OPTION_HELP)
@click.option("--report", type=click.Path(dir_okay=False), help="Write an HTML report.")
@click.option("--set", "sets_", multiple=True, metavar="KEY=VALUE", help=SET_OPTION_HELP)
@click.option("--index", type=click.Choice(INDEX_CHOICES), help=INDEX_OPTION_HELP)
@click.option(
    "--band/--no-band",
    default=True,
    show_default=True,
    help="Model-form band per row (excitation reading, extrapolated terms, competing fits, "
    "undetected terms at their detection limit, the tool spring when assumed, tool "
    "placement ±100 m), each case run on a 2 m grid.",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def wob(
    case_file,
    db_path,
    params_file,
    combos,
    model,
    samples,
    seed,
    workers,
    scheduler,
    threads,
    report,
    sets_,
    index,
    band,
    as_json,
):
    """ΔWOB on CASE for every steel–fluid–rock combination with a fit, with its band."""
    from aotfit.db import parse_combo
    from aotsim.case import load_case
    from aotsim.cli.common import apply_index, apply_sets, where_to_run
    from aotsim.field.combos import combo_wob

    workers, scheduler = where_to_run(workers, scheduler, threads)
    for c in combos:
        parse_combo(c)
    case = apply_index(apply_sets(load_case(case_file), sets_), index)
    src = load_source(db_path, params_file, model)
    table = combo_wob(
        case,
        src.latest,
        combos or None,
        samples=samples,
        seed=seed,
        workers=workers,
        scheduler=scheduler,
        progress=not as_json and sys.stderr.isatty(),
        model=model,
        competing={c: src.competing(c, s) for c, s in src.latest.items()},
        band=band,
        undetected={c: src.undetected(c, s) for c, s in src.latest.items()},
    )
    if report:
        write_wob_report(table, report)
    if as_json:
        click.echo(_dump(table.to_dict()))
    else:
        click.echo(format_wob_table(table))
        if report:
            click.echo(f"report: {report}")


@click.command("sweep")
@click.argument("case_file", metavar="CASE", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "--vary",
    "varies",
    multiple=True,
    required=True,
    help="KEY=START:STOP:N or KEY=A,B,C with units, e.g. oscillator.frequency=8Hz:24Hz:5.",
)
@click.option("--combo", "combos", multiple=True, help="STEEL/FLUID/ROCK (repeatable).")
@click.option(
    "--db",
    "db_path",
    help="Parameter database: a file, sqlite:///PATH or postgresql://USER@HOST:PORT/DBNAME.",
)
@click.option(
    "--params",
    "params_file",
    type=click.Path(dir_okay=False, exists=True),
    help="Parameter-set export instead of a database.",
)
@click.option("--model", help="Use the latest fit of this model spec per combination.")
@click.option(
    "--workers",
    type=int,
    default=None,
    help="Worker processes of a local Dask cluster (default: CPU count; 0: serial).",
)
@click.option("--scheduler", help="Address of a running Dask scheduler (tcp://host:8786).")
@click.option("--threads", type=click.IntRange(min=1), metavar="N", help=THREADS_OPTION_HELP)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default="sweep.csv",
    show_default=True,
    help="CSV written as results arrive.",
)
@click.option("--resume", is_flag=True, help="Skip the points already in --out.")
@click.option(
    "--plots", type=click.Path(file_okay=False), help="Write heat maps / line plots here."
)
@click.option("--set", "sets_", multiple=True, metavar="KEY=VALUE", help=SET_OPTION_HELP)
@click.option("--index", type=click.Choice(INDEX_CHOICES), help=INDEX_OPTION_HELP)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def sweep_cmd(
    case_file,
    varies,
    combos,
    db_path,
    params_file,
    model,
    workers,
    scheduler,
    threads,
    out,
    resume,
    plots,
    sets_,
    index,
    as_json,
):
    """Sweep oscillator (or any case) parameters (Dask or threads); ΔWOB per point, combination."""
    from aotfit.db import parse_combo
    from aotsim.case import load_case
    from aotsim.cli.common import apply_index, apply_sets, where_to_run
    from aotsim.field.sweep import parse_vary, plot_sweep, sweep

    workers, scheduler = where_to_run(workers, scheduler, threads)
    case = apply_index(apply_sets(load_case(case_file), sets_), index)
    vs = [parse_vary(v) for v in varies]
    if db_path or params_file:
        sets, _ = load_sets(db_path, params_file, model)
        chosen = list(combos) or list(sets)
        for c in chosen:
            parse_combo(c)
            if c not in sets:
                raise click.BadParameter(f"no parameter set for {c}", param_hint="--combo")
        psets = {c: sets[c] for c in chosen}
    else:
        if combos:
            raise click.UsageError("--combo needs --db or --params")
        psets = {"case [friction]": None}
    res = sweep(
        case,
        vs,
        psets,
        workers=workers,
        scheduler=scheduler,
        out=out,
        resume=resume,
        progress=not as_json and sys.stderr.isatty(),
    )
    pngs = [str(p) for p in plot_sweep(res, plots)] if plots else []
    if as_json:
        click.echo(_dump(res.to_dict() | {"plots": pngs}))
        return
    click.echo(f"{len(res.rows)} points ({res.skipped} resumed) in {res.elapsed_s:.1f} s -> {out}")
    for combo, r in res.best().items():
        where = ", ".join(f"{k} = {r[k]:g}" for k in (v.key for v in vs))
        click.echo(f"  best for {combo}: ΔWOB {r['delta_wob_N'] / 1e3:.2f} kN at {where}")
    for p in pngs:
        click.echo(f"  plot: {p}")


COMMANDS = [wob, sweep_cmd]
