"""A field answer: ΔWOB with its flags and its model-form band, for ``aotsim run`` and ``wob``.

:func:`flags_for` reads what the lab fit cannot vouch for at the wall from the
nominal run (:mod:`aotsim.field.flags`); :func:`band_tasks` turns the band's cases
(:mod:`aotsim.field.band`) into runs of :func:`aotsim.field.sweep.execute` (serial or on
Dask), and :func:`band_from_results` assembles them.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from aotsim.field.band import BandCase, assemble, band_cases, grid_overrides
from aotsim.field.flags import extrapolated, fitted_range, unidentified

__all__ = ["flags_for", "band_tasks", "band_from_results", "field_notes", "plan_notes"]

#: band case kinds that answer for a flagged parameter: how the band moved it
_KINDS = {"extrapolated": "extrapolated", "unidentified": "held", "undetected": "undetected"}


def flags_for(pset: Mapping[str, Any] | None, wf: Any, wall_speed: float) -> dict[str, Any]:
    """``{"fitted_range", "extrapolated", "unidentified", "notes"}`` of a set at a wall speed."""
    fr = fitted_range(pset)
    notes = []
    if pset is not None and fr.v_max is None:
        notes.append(
            "the parameter set records no fitted speed range (constants.v_max): "
            "extrapolation of speed-dependent terms not checked"
        )
    return {
        "fitted_range": fr,
        "wall_speed_m_s": wall_speed,
        "extrapolated": extrapolated(wf, fr, wall_speed),
        "unidentified": unidentified(pset, wf, wall_speed),
        "notes": notes,
    }


def field_notes(flags: Mapping[str, Any]) -> list[str]:
    """Sentences for a run's notes naming the extrapolated and unidentified parameters."""
    out = list(flags.get("notes", ()))
    for e in flags["extrapolated"]:
        out.append(
            f"{e['param']} ({e['term']}) is extrapolated: fitted up to "
            f"{e['fitted_up_to'] * 1e3:.3g} mm/s, used up to {e['used_up_to'] * 1e3:.3g} mm/s "
            f"at the wall ({abs(e['share']):.0%} of the friction there)"
        )
    for u in flags["unidentified"]:
        unit = "" if u["unit"] in ("", "-") else f" {u['unit']}"
        out.append(
            f"{u['param']} = {u['value']:.4g}{unit} is not identified by the fit "
            f"({u['reason']}) and matters at the wall"
        )
    return out


def band_tasks(
    case: Any,
    wf: Any,
    flags: Mapping[str, Any],
    competing: Sequence[Mapping[str, Any]] = (),
    undetected: Sequence[Mapping[str, Any]] = (),
) -> tuple[list[BandCase], list[tuple[dict, Any]], list[str]]:
    """The band's cases and the runs they need: ``(cases, [(overrides, law)], notes)``.

    The first run is the nominal law on the band's grid when the grid is
    coarser than the case's (its reference); then one run per case.
    """
    cases, notes = band_cases(
        case,
        wf,
        extrapolated=flags["extrapolated"],
        unidentified=flags["unidentified"],
        v_top=flags["fitted_range"].v_max,
        competing=competing,
        undetected=undetected,
    )
    grid = grid_overrides(case)
    runs: list[tuple[dict, Any]] = []
    if grid:
        runs.append((dict(grid), wf))
    for c in cases:
        runs.append(({**grid, **c.overrides}, wf if c.friction is None else c.friction))
    return cases, runs, notes


def band_from_results(
    case: Any, nominal: float, cases: Sequence[BandCase], values: Sequence[float | None]
) -> dict[str, Any]:
    """Assemble the band from the values of :func:`band_tasks`' runs (in order)."""
    grid = grid_overrides(case)
    if grid:
        return assemble(nominal, values[0], cases, values[1:], grid["numerics.ds"])
    return assemble(nominal, None, cases, values, case.numerics.ds)


def plan_notes(
    pset: Mapping[str, Any] | None,
    flags: Mapping[str, Any],
    band: Mapping[str, Any] | None,
    wall_speed: float,
) -> list[str]:
    """One line per flagged parameter: how much of the band it spans, and the test to pin it.

    A parameter is flagged when the fit extrapolates it to the wall, leaves it
    unidentified where it matters, or when the band runs its term at the lab logs'
    detection limit (an undetected term). Its span is the largest distance from the
    nominal answer of the band cases that vary it; the command is ``aotfit plan`` on the
    set's logs, with the model that carries the term, at the wall's sliding speed.
    """
    if band is None:
        return []
    nominal = band.get("nominal_N")
    flagged: dict[str, tuple[str, str]] = {}  # param -> (kind of band case, term)
    for e in flags.get("extrapolated", ()):
        flagged.setdefault(e["param"], ("extrapolated", e.get("term", "")))
    for u in flags.get("unidentified", ()):
        flagged.setdefault(u["param"], ("held", ""))
    for c in band.get("cases", ()):
        if c.get("kind") == "undetected":
            flagged.setdefault(c["name"].split(" ", 1)[0], ("undetected", "viscous"))
    if not flagged or nominal is None:
        return []
    from aotfit.plan import plan_command_for_set

    out = []
    for param, (kind, term) in flagged.items():
        cases = [
            c for c in band["cases"] if c.get("kind") == kind and c.get("delta_wob_N") is not None
        ]
        if kind == "held":  # the held-level case answers for every unidentified level parameter
            cases = [c for c in cases if param in c["name"]] or cases
        if not cases:
            continue
        span = max(abs(c["delta_wob_N"] - nominal) for c in cases)
        try:
            cmd = plan_command_for_set(pset or {}, wall_speed, add_terms=[term] if term else [])
        except ValueError as exc:  # no model or no log paths in the set
            cmd = f"aotfit plan (not for this set: {exc})"
        out.append(
            f"{param}: moves ΔWOB by up to {span / 1e3:.1f} kN of the band "
            f"({band['low_N'] / 1e3:.1f}–{band['high_N'] / 1e3:.1f} kN; "
            f"{', '.join(c['name'] for c in cases)}); the test that would pin it: {cmd}"
        )
    return out
