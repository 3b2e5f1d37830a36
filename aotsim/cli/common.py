"""Pieces the ``aotsim`` commands share: ``--set``, parameter sets, the band of a run.

``--set KEY=VALUE`` (repeatable) takes the keys and unit strings of ``sweep
--vary`` (any dotted case key, a pint quantity converted to SI, e.g.
``oscillator.stiffness=5e6N/m``, ``operation.rop=10m/h``); a value that is
not a quantity is passed on as text (``oscillator.excitation=study``), and
the case validates it as it validates the file; ``none`` or ``default``
removes the key (``numerics.dt=none``: the stable default step).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import click

__all__ = [
    "SET_OPTION_HELP",
    "THREADS_OPTION_HELP",
    "parse_sets",
    "apply_sets",
    "apply_index",
    "INDEX_CHOICES",
    "INDEX_OPTION_HELP",
    "where_to_run",
    "load_law",
    "run_band",
]

SET_OPTION_HELP = (
    "Override a case key, KEY=VALUE with units as in sweep --vary (repeatable), "
    "e.g. oscillator.frequency=20Hz or oscillator.excitation=study."
)

#: the choices of ``--index``: :data:`aotsim.case.settings.WOB_INDICES` (not imported here,
#: so that ``--help`` stays fast; tests/aotsim/test_wob.py keeps the two equal)
INDEX_CHOICES = ("net", "static_to_dynamic")
INDEX_OPTION_HELP = (
    "Reading of ΔWOB that delta_wob_N and the band report: net (the mean wall friction "
    "the tool removes, what the bit feels) or static_to_dynamic (the study's static "
    "friction at rest against the mean |friction| with the tool, over the vibration "
    "zone). Default: the case's [wob] index (net). Both are always reported."
)

THREADS_OPTION_HELP = (
    "Run the scenarios on N threads in this process (the solver releases the GIL: "
    "no cluster to start, no data to ship; not with --workers or --scheduler)."
)


def where_to_run(
    workers: int | None, scheduler: str | None, threads: int | None
) -> tuple[int | None, str | None]:
    """(workers, scheduler) for :func:`aotsim.field.runner.execute` from the command's options.

    ``--threads N`` is ``scheduler="threads"`` with N workers; given with ``--workers``
    or ``--scheduler`` it is a usage error (exit 2), since the two say different things.
    """
    if threads is None:
        return workers, scheduler
    ctx = click.get_current_context()
    given = [
        f"--{name}"
        for name in ("workers", "scheduler")
        if ctx.get_parameter_source(name) not in (None, click.core.ParameterSource.DEFAULT)
    ]
    if given:
        raise click.UsageError(f"--threads runs here on threads: leave out {', '.join(given)}")
    return threads, "threads"


def parse_sets(items: Sequence[str]) -> dict[str, Any]:
    """``["KEY=VALUE", ...]`` → ``{KEY: SI number or text}``."""
    from aotsim.errors import CaseError
    from aotsim.field.sweep import parse_vary

    out: dict[str, Any] = {}
    for text in items:
        if "=" not in text:
            raise CaseError(f"expected KEY=VALUE, got {text!r}", key="--set")
        key, _, value = (p.strip() for p in text.partition("="))
        if not key or not value:
            raise CaseError(f"expected KEY=VALUE, got {text!r}", key="--set")
        if value.lower() in ("none", "default"):
            out[key] = None  # back to the default (the key removed)
            continue
        try:
            vary = parse_vary(f"{key}={value}")
        except CaseError:
            out[key] = value  # not a quantity: the case checks the text
            continue
        if len(vary.values) != 1:
            raise CaseError(f"one value per --set, got {value!r}", key=key)
        out[key] = vary.values[0]
    return out


def apply_sets(case: Any, items: Sequence[str]) -> Any:
    """The case with ``--set`` overrides applied (errors name the key)."""
    over = parse_sets(items)
    return case.replace(over) if over else case


def apply_index(case: Any, index: str | None) -> Any:
    """The case with ``--index`` as its ``[wob] index`` (unchanged when None)."""
    return case.replace({"wob.index": index}) if index else case


def load_law(
    params: str | None, db: str | None, combo: str | None
) -> tuple[Any, Mapping[str, Any] | None, list[dict], list[dict]]:
    """(wall friction or None, the parameter set, competing fits, undetected-term refits)
    from --params / --db (:mod:`aotsim.field.psets`)."""
    from aotsim.errors import CaseError
    from aotsim.case.friction import from_parameter_set, load_params_file

    if params and db:
        raise click.UsageError("give either --params or --db, not both")
    if db and not combo:
        raise click.UsageError("--db needs --combo STEEL/FLUID/ROCK")
    if combo and not (params or db):
        raise click.UsageError("--combo needs --params FILE or --db DB")
    if params:
        pset, label = load_params_file(params, combo)
        wf = from_parameter_set(pset, source=label)
        competing: list[dict] = []
        undetected: list[dict] = []
        if pset.get("combo"):
            from aotsim.field.psets import read_sets

            try:
                src = read_sets(None, params)
            except Exception:  # a bare {model, params} file: nothing to compare with
                src = None
            if src is not None:
                competing = src.competing(pset["combo"], pset)
                undetected = src.undetected(pset["combo"], pset)
        return wf, pset, competing, undetected
    if db:
        from aotsim.field.psets import read_sets

        src = read_sets(db, None)
        if combo not in src.latest:
            raise CaseError(f"no fit for combo {combo!r} in the database", file=src.label)
        pset = src.latest[combo]
        return (
            from_parameter_set(pset, source=f"{src.label}:{combo}"),
            pset,
            src.competing(combo, pset),
            src.undetected(combo, pset),
        )
    return None, None, [], []


def run_band(
    case: Any,
    wf: Any,
    nominal: float,
    flags: Mapping[str, Any],
    competing: Sequence[Mapping[str, Any]] = (),
    options: Mapping[str, Any] | None = None,
    undetected: Sequence[Mapping[str, Any]] = (),
) -> tuple[dict[str, Any], list[str]]:
    """Run the band's cases of one law here, serially; returns (band, notes)."""
    from aotsim import solver
    from aotsim.field.answer import band_from_results, band_tasks
    from aotsim.case.friction import from_case_friction

    law = wf if wf is not None else from_case_friction(case.friction)
    cases, runs, notes = band_tasks(case, law, flags, competing, undetected)
    values: list[float | None] = []
    for over, alt in runs:
        try:
            values.append(solver.run(case.replace(over), alt, **dict(options or {})).delta_wob)
        except ValueError as exc:  # a case that cannot run (tool off the string, unstable)
            values.append(None)
            notes.append(f"band case {over} did not run: {' '.join(str(exc).split())}")
    return band_from_results(case, nominal, cases, values), notes
