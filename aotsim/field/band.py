"""The model-form band: ΔWOB under the alternatives the data cannot decide between.

The parameter-uncertainty interval (``aotsim wob --samples``) answers "how well
do the lab logs pin the parameters of this law". The band answers "what if a
modelling choice the logs cannot test went the other way". Its cases:

* **excitation reading** – the other of ``pressure_pair`` / ``study``
  (:mod:`aotsim.case.oscillator`);
* **extrapolated terms off** – a term the fit extrapolates to the wall's
  speeds (:func:`aotsim.field.flags.extrapolated`) removed: the viscous ``c_v``;
* **law held to the lab data** – when a level parameter is unidentified or the
  Stribeck decay is extrapolated: the level frozen at its value at the top of
  the fitted speed range, μ(v_top), as a Coulomb level (dynamics kept);
* **competing fits** – every other model fitted to the same logs within
  ΔBIC 10 of the best (:func:`aotsim.field.psets.competing_fits`);
* **undetected terms at their detection limit** – a term the diagnosis tested on
  these logs and did not count (its refit, :func:`aotsim.field.psets.undetected_fits`)
  may still be there below what the logs resolve. For the viscous term, whose share
  grows with speed (1.4 % of the OBM friction at the logs' 6 mm/s, about half at the
  wall's 235–423 mm/s), the case runs the refit with c_v at its one-sided 95 % upper
  limit, ĉ_v + 1.645·σ(c_v) from the refit's covariance: the largest c_v these logs
  cannot exclude at that level. (The other choice the issue offered, the smallest c_v
  the diagnosis would have counted, needs a refit per trial value; the upper limit
  comes with the refit.) Other tested terms enter as competing fits when within ΔBIC 10;
* **tool spring rate** – when the case marks the tool's data as assumed
  (``[oscillator] tool_data = "assumed"``, the default), the spring at each end of
  :data:`TOOL_SPRINGS`, from a soft shock tool to the study's stiff spring (ΔWOB about
  doubles between them on JHW-X: docs/validation.md). A pressure pair across a stiff
  spring cancels itself (the tool would not move), so the stiff case of a pressure-pair
  tool is the study's tool: its spring with its reading of the excitation;
* **tool placement ±100 m**.

Cheap by construction: a case is run on a coarser grid (:data:`BAND_DS`, 2 m,
or the case's own spacing if coarser; the time step then follows the grid)
and enters the band as its *difference* from the nominal law run on that same
grid, added to the nominal answer. On JHW-X the 2 m grid itself reads ΔWOB
between 5.7 % low and 1.0 % high of the 0.6 m grid, depending on the
combination, but a difference carries over: the band's cases agree with
direct 0.6 m runs of the same alternatives within 0.8 kN (≤ 1.3 %,
docs/validation.md §1); a case costs about a tenth of a 0.6 m run.
``low_N``/``high_N`` span the nominal and every case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

__all__ = [
    "BAND_DS",
    "PLACEMENT_STEP",
    "TOOL_SPRINGS",
    "UNDETECTED_TERMS",
    "UPPER_95",
    "BandCase",
    "band_cases",
    "detection_limit",
    "grid_overrides",
    "assemble",
]

#: grid spacing [m] of the band's runs (coarser cases keep their own)
BAND_DS = 2.0
#: tool placement moved by this much [m] either way
PLACEMENT_STEP = 100.0
#: spring rates [N/m] the band runs when the tool's data are assumed: a soft shock-tool
#: spring (2e6 N/m, about 11 400 lbf/in; shock tools run 1e6–1e7) and the study's
#: "high-stiffness spring" (1e8 N/m)
TOOL_SPRINGS = (2e6, 1e8)
#: from this rate [N/m] on a spring is the study's stiff one: a pressure pair across it
#: would cancel, so its band case runs the study's reading of the excitation
STIFF_SPRING = 1e7
#: one-sided 95 % quantile of the standard normal (the detection limit of a parameter)
UPPER_95 = 1.6448536269514722
#: terms whose detection limit the band runs: term -> its amplitude parameter (zero = absent)
_AMPLITUDE = {"viscous": "c_v"}
#: those terms: the refits the fitting scripts store when the diagnosis does not count them
UNDETECTED_TERMS = tuple(_AMPLITUDE)


@dataclass(frozen=True)
class BandCase:
    """One alternative: case overrides and/or another wall friction law."""

    name: str
    kind: str
    overrides: Mapping[str, Any] = field(default_factory=dict)
    friction: Any = None  # WallFriction; None: the nominal law


def _without(model: str, term: str) -> str:
    return "+".join(t for t in model.split("+") if t != term) or "coulomb"


def held_law(wf: Any, v_top: float) -> Any:
    """The level frozen at μ(v_top): a Coulomb level, dynamics and viscous kept."""
    from aotsim.field.flags import level_at

    mu = float(level_at(wf, v_top))
    terms = ["coulomb"] + [t for t in wf.model.split("+") if t not in ("coulomb", "stribeck")]
    return replace(wf, model="+".join(terms), mu_c=mu, mu_s=mu)


def detection_limit(refit: Mapping[str, Any], param: str) -> tuple[float, dict] | None:
    """``(limit, set)``: the refit with ``param`` at its one-sided 95 % upper limit.

    limit = |p̂| + :data:`UPPER_95` · σ(p̂) from the refit's standard error; None when the
    refit has no finite standard error for it (the limit is then not defined).
    """
    entry = (refit.get("params") or {}).get(param)
    if not isinstance(entry, Mapping):
        return None
    value, se = entry.get("value"), entry.get("stderr")
    if not isinstance(value, (int, float)) or not isinstance(se, (int, float)):
        return None
    if not (math.isfinite(value) and math.isfinite(se)) or se < 0:
        return None
    limit = abs(float(value)) + UPPER_95 * float(se)
    params = {
        k: dict(v) if isinstance(v, Mapping) else {"value": v} for k, v in refit["params"].items()
    }
    params[param]["value"] = limit
    return limit, {**refit, "params": params}


def band_cases(
    case: Any,
    wf: Any,
    *,
    extrapolated: Sequence[Mapping[str, Any]] = (),
    unidentified: Sequence[Mapping[str, Any]] = (),
    v_top: float | None = None,
    competing: Sequence[Mapping[str, Any]] = (),
    undetected: Sequence[Mapping[str, Any]] = (),
) -> tuple[list[BandCase], list[str]]:
    """The band's cases for one law on one case, and notes on cases left out.

    ``undetected``: ``[{"term", "set"}]``, the refits with a term the diagnosis did
    not count (:func:`aotsim.field.psets.undetected_fits`).
    """
    from aotsim.case.friction import from_parameter_set, set_label

    notes: list[str] = []
    other = "study" if case.oscillator.excitation == "pressure_pair" else "pressure_pair"
    out = [BandCase(f"excitation {other}", "excitation", {"oscillator.excitation": other})]
    if any(e["param"] == "c_v" for e in extrapolated):
        e = next(e for e in extrapolated if e["param"] == "c_v")
        out.append(
            BandCase(
                f"without c_v (fitted to {e['fitted_up_to'] * 1e3:.3g} mm/s, used to "
                f"{e['used_up_to'] * 1e3:.3g} mm/s)",
                "extrapolated",
                friction=replace(wf, c_v_per_n=0.0, model=_without(wf.model, "viscous")),
            )
        )
    level_bad = [u["param"] for u in unidentified if u["param"] in ("mu_c", "mu_s", "v_s", "delta")]
    stribeck_out = any(e["param"] == "v_s" for e in extrapolated)
    if level_bad or stribeck_out:
        why = f"unidentified {', '.join(level_bad)}" if level_bad else "Stribeck decay extrapolated"
        if v_top is None:
            notes.append(
                f"band: the law cannot be held to the lab data ({why}): the set records no "
                "fitted speed range"
            )
        else:
            held = held_law(wf, v_top)
            out.append(
                BandCase(
                    f"level held at mu({v_top * 1e3:.3g} mm/s) = {held.mu_c:.4g} ({why})",
                    "held",
                    friction=held,
                )
            )
    for comp in competing:
        s = comp["set"]
        try:
            alt = from_parameter_set(s)
        except ValueError as exc:
            notes.append(f"band: competing fit {set_label(s)} left out: {exc}")
            continue
        out.append(
            BandCase(
                f"fit {s.get('provenance', {}).get('fit_id')}: {s.get('model')} "
                f"(ΔBIC {comp['delta_bic']:.1f})",
                "competing",
                friction=alt,
            )
        )
    for u in undetected:
        param = _AMPLITUDE.get(u["term"])
        if param is None:
            continue
        got = detection_limit(u["set"], param)
        v_lab = ((u["set"].get("constants") or {}).get("v_max")) or v_top
        if got is None:
            notes.append(
                f"band: {u['term']} was tested on the lab logs and not counted, but its refit "
                f"{set_label(u['set'])} has no finite standard error for {param}: its "
                "detection limit is not defined"
            )
            continue
        limit, refit = got
        unit = ((u["set"].get("params") or {}).get(param) or {}).get("unit") or ""
        upto = f" up to {v_lab * 1e3:.3g} mm/s" if isinstance(v_lab, (int, float)) else ""
        try:
            law = from_parameter_set(refit)
        except ValueError as exc:
            notes.append(f"band: {u['term']} at its detection limit left out: {exc}")
            continue
        out.append(
            BandCase(
                f"{param} at the detection limit of the lab logs (<= {limit:.3g} {unit}{upto}; "
                f"fit {refit.get('provenance', {}).get('fit_id')}: {refit.get('model')}, "
                f"{param} + 1.645 sigma)".replace("  ", " "),
                "undetected",
                friction=law,
            )
        )
    osc = case.oscillator
    if getattr(osc, "tool_data", "assumed") == "assumed":
        for k in TOOL_SPRINGS:
            if abs(k - osc.stiffness) <= 0.01 * osc.stiffness:
                continue
            over: dict[str, Any] = {"oscillator.stiffness": k}
            if k < STIFF_SPRING:
                what = "a soft shock-tool spring"
            elif osc.excitation == "pressure_pair":
                # a pressure pair across a stiff spring cancels itself (docs/validation.md
                # §2: 4.5 kN): a stiff tool is the study's, driven as the study reads it
                over["oscillator.excitation"] = "study"
                what = "the study's stiff spring, F_u − F_d = F_e as the study reads it"
            else:
                what = "the study's stiff spring"
            out.append(
                BandCase(
                    f"tool spring {k:.3g} N/m ({what}; the case's {osc.stiffness:.3g} N/m "
                    "is assumed)",
                    "tool",
                    over,
                )
            )
    d0 = case.oscillator.distance_from_bit
    for d in (d0 - PLACEMENT_STEP, d0 + PLACEMENT_STEP):
        if 0 < d < case.well.total_depth:
            out.append(
                BandCase(
                    f"tool {d:.0f} m from the bit",
                    "placement",
                    {"oscillator.distance_from_bit": d},
                )
            )
    return out, notes


def grid_overrides(case: Any) -> dict[str, Any]:
    """Overrides putting a run on the band's grid (empty when the case is as coarse)."""
    if case.numerics.ds >= BAND_DS:
        return {}
    return {"numerics.ds": BAND_DS, "numerics.dt": None}


def assemble(
    nominal: float,
    reference: float | None,
    cases: Sequence[BandCase],
    values: Sequence[float | None],
    ds: float,
) -> dict[str, Any]:
    """The band of a run: ``{"low_N", "high_N", "cases": [{"name", "delta_wob_N"}], ...}``.

    ``reference`` is the nominal law on the band's grid (None: the cases ran
    on the nominal's grid); a case's value is nominal + (value − reference).
    """
    off = 0.0 if reference is None else nominal - reference
    rows = []
    for c, v in zip(cases, values):
        val = None if v is None or not math.isfinite(v) else v + off
        rows.append({"name": c.name, "kind": c.kind, "delta_wob_N": val})
    vals = [nominal] + [r["delta_wob_N"] for r in rows if r["delta_wob_N"] is not None]
    return {
        "low_N": min(vals),
        "high_N": max(vals),
        "nominal_N": nominal,
        "cases": rows,
        "grid_ds_m": ds,
        "method": (
            "cases on the nominal's grid"
            if reference is None
            else f"each case on a {ds:g} m grid, as its difference from the nominal law there"
        ),
    }
