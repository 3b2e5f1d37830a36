"""ΔWOB for every steel–fluid–rock combination, with the fit's uncertainty carried through.

For each combination with a parameter set (from the database or an export
file) the case is run with that set, using the case's ``[fluids.FLUID]`` table
for the fluid of the combination, and one row is reported. ``delta_wob_N`` is the
reading of the case's ``[wob] index``; ``indices`` holds both readings of the nominal
run (``net_N``, ``static_to_dynamic_N``; :mod:`aotsim.solver.wob`).

Uncertainty (``samples=N``): N parameter sets are drawn from the fit's
multivariate normal N(p̂, Σ) over the varied parameters, truncated to the
parameters' bounds by rejection (a draw outside the bounds is redrawn, up to
50 times, then clipped), and each is run; the row reports the sample mean of
ΔWOB and the 5th–95th percentile interval (90 %). Draws are seeded per
combination, so a table is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from aotsim.field.figures import plot_wob_table
from aotsim.field.names import ALL_COMBOS, FLUIDS, ROCKS, STEELS
from aotsim.field.sweep import Task, execute

__all__ = [
    "ALL_COMBOS",
    "FLUIDS",
    "ROCKS",
    "STEELS",
    "ComboRow",
    "WobTable",
    "combo_wob",
    "plot_wob_table",
    "sample_parameter_sets",
]


def sample_parameter_sets(pset: Mapping[str, Any], n: int, seed: int = 0) -> list[dict]:
    """``n`` parameter sets drawn from the set's covariance, truncated to the bounds.

    Returns copies of ``pset`` with drawn values. A set without a covariance
    cannot be sampled: ``ValueError``. A joint fit of G replicate logs with the
    ``replicate`` term (``stribeck+replicate+viscous``) has rep_1 … rep_{G−1} in its
    covariance: they are drawn with the rest (bounds of the model bound to G logs),
    so the shared parameters keep their fitted joint distribution; the wall ignores
    them.
    """
    from aotfit.models import parse_spec

    cov = pset.get("covariance")
    if not cov or not cov.get("names"):
        raise ValueError(f"{pset.get('combo', 'parameter set')}: no covariance to sample from")
    names = list(cov["names"])
    mat = np.array([[np.nan if x is None else x for x in row] for row in cov["matrix"]], float)
    if not np.all(np.isfinite(mat)):
        raise ValueError(
            f"{pset.get('combo', 'parameter set')}: the covariance is not finite "
            "(a parameter is not identifiable); refit before sampling"
        )
    # a joint fit of G logs with the replicate term varies rep_1 … rep_{G-1} too: the model
    # bound to G logs has their bounds (the wall drops them, so their draws only keep
    # the shared parameters' joint distribution, as fitted, and rep_G = −Σ the others)
    n_free_rep = sum(1 for k in names if k.startswith("rep_"))
    model = parse_spec(pset["model"]).bound(n_free_rep + 1)
    specs = {p.name: p for p in model.param_specs}
    unknown = [k for k in names if k not in specs or k not in pset["params"]]
    if unknown:
        raise ValueError(
            f"{pset.get('combo', 'parameter set')}: the covariance names {unknown}, which "
            f"{pset['model']!r} fitted to {n_free_rep + 1} log(s) does not have"
        )
    mean = np.array([_val(pset["params"][k]) for k in names])
    lo = np.array([specs[k].lower for k in names])
    hi = np.array([specs[k].upper for k in names])
    # eigen-decomposition: robust to a covariance that is only semi-definite by round-off
    w, V = np.linalg.eigh(0.5 * (mat + mat.T))
    L = V * np.sqrt(np.clip(w, 0, None))
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        for _try in range(50):
            x = mean + L @ rng.standard_normal(len(names))
            if np.all((x >= lo) & (x <= hi)):
                break
        x = np.clip(x, lo, hi)
        params = {
            k: dict(v) if isinstance(v, Mapping) else {"value": v}
            for k, v in pset["params"].items()
        }
        for k, xv in zip(names, x):
            params[k]["value"] = float(xv)
        last = f"rep_{n_free_rep + 1}"
        if n_free_rep and last in params:  # the derived deviation follows the drawn ones
            params[last]["value"] = -float(
                sum(params[f"rep_{g}"]["value"] for g in range(1, n_free_rep + 1))
            )
        out.append({**pset, "params": params})
    return out


def _val(v: Any) -> float:
    return float(v["value"] if isinstance(v, Mapping) else v)


@dataclass(frozen=True)
class ComboRow:
    """One combination's field answer (SI: N, m)."""

    combo: str
    model: str
    fit_id: Any
    delta_wob_N: float
    delta_wob_lo_N: float | None
    delta_wob_hi_N: float | None
    vibration_length_m: float
    friction_pre_N: float
    friction_avg_N: float
    hookload_pre_N: float
    hookload_avg_N: float
    samples: int = 0
    delta_wob_nominal_N: float = math.nan
    sample_delta_wob_N: tuple[float, ...] = field(default=(), repr=False)
    band: Mapping[str, Any] | None = None
    extrapolated: tuple[Mapping[str, Any], ...] = ()
    unidentified: tuple[Mapping[str, Any], ...] = ()
    fitted_range: Mapping[str, Any] | None = None
    notes: tuple[str, ...] = ()
    index: str = "net"
    indices: Mapping[str, float | None] = field(default_factory=dict)

    @property
    def flags(self) -> list[str]:
        """``unidentified`` / ``extrapolated`` when the row has such parameters."""
        return [k for k in ("unidentified", "extrapolated") if getattr(self, k)]

    @property
    def steel(self) -> str:
        return self.combo.split("/")[0]

    @property
    def fluid(self) -> str:
        return self.combo.split("/")[1]

    @property
    def rock(self) -> str:
        return self.combo.split("/")[2]

    def to_dict(self) -> dict[str, Any]:
        return {
            "combo": self.combo,
            "steel": self.steel,
            "fluid": self.fluid,
            "rock": self.rock,
            "model": self.model,
            "fit_id": self.fit_id,
            "delta_wob_N": self.delta_wob_N,
            "index": self.index,
            "indices": dict(self.indices),
            "delta_wob_lo_N": self.delta_wob_lo_N,
            "delta_wob_hi_N": self.delta_wob_hi_N,
            "delta_wob_nominal_N": self.delta_wob_nominal_N,
            "vibration_length_m": self.vibration_length_m,
            "friction_pre_N": self.friction_pre_N,
            "friction_avg_N": self.friction_avg_N,
            "hookload_pre_N": self.hookload_pre_N,
            "hookload_avg_N": self.hookload_avg_N,
            "samples": self.samples,
            "band": None if self.band is None else dict(self.band),
            "flags": self.flags,
            "extrapolated": [dict(e) for e in self.extrapolated],
            "unidentified": [dict(u) for u in self.unidentified],
            "fitted_range": None if self.fitted_range is None else dict(self.fitted_range),
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class WobTable:
    """The ΔWOB table of a case: one row per combination with a fit, and the missing ones."""

    case: str
    rows: tuple[ComboRow, ...]
    missing: tuple[str, ...]
    model: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "case": self.case,
            "model": self.model,
            "rows": [r.to_dict() for r in self.rows],
            "missing": list(self.missing),
        }

    def to_pandas(self):
        """One row per combination; SI units in the column names (:mod:`aotsim.field.show`)."""
        from aotsim.field.show import wob_frame

        return wob_frame(self)

    def plot(self, ax: Any = None) -> Any:
        """The report's bar chart (:func:`aotsim.field.figures.draw_wob_table`); the Axes."""
        from aotsim.field.figures import draw_wob_table

        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure(figsize=(8.5, 4.2)).add_subplot()
        return draw_wob_table(self, ax)

    def _repr_html_(self) -> str:
        from aotsim.field.show import wob_html

        return wob_html(self)

    def __repr__(self) -> str:
        from aotsim.field.show import wob_text

        return wob_text(self)


def combo_wob(
    case: Any,
    sets: Mapping[str, Mapping[str, Any]],
    combos: Sequence[str] | None = None,
    *,
    samples: int = 0,
    seed: int = 0,
    workers: int | None = 0,
    scheduler: str | None = None,
    options: Mapping[str, Any] | None = None,
    progress: bool = False,
    model: str | None = None,
    competing: Mapping[str, Sequence[Mapping[str, Any]]] | None = None,
    band: bool = True,
    undetected: Mapping[str, Sequence[Mapping[str, Any]]] | None = None,
) -> WobTable:
    """Run ``case`` for every combination in ``sets`` (``combo -> parameter set``).

    Parameters
    ----------
    combos : the combinations to report (default: all twelve); those without a set
        are listed in ``missing``.
    samples : parameter sets drawn per combination for the 90 % interval (0: none).
    workers, scheduler : as :func:`aotsim.field.sweep.execute` (default serial).
    competing : per combination, the fits competing with its set
        (:func:`aotsim.field.psets.competing_fits`), run as cases of the band.
    undetected : per combination, the refits with a term the diagnosis did not count
        (:func:`aotsim.field.psets.undetected_fits`): the band runs the term at its
        detection limit.
    band : add the model-form band (:mod:`aotsim.field.band`) to every row; its cases
        run after the nominal runs (they depend on the flags those give).
    """
    from aotsim.field.answer import (
        band_from_results,
        band_tasks,
        field_notes,
        flags_for,
        plan_notes,
    )
    from aotsim.case.friction import from_parameter_set

    wanted = list(combos) if combos else list(ALL_COMBOS)
    extra = [c for c in sets if c not in wanted and not combos]
    wanted += extra
    have = [c for c in wanted if c in sets]
    missing = tuple(c for c in wanted if c not in sets)
    tasks: list[Task] = []
    owner: dict[int, tuple[str, int]] = {}
    for ci, combo in enumerate(have):
        fluid = combo.split("/")[1]
        draws = [sets[combo]]
        if samples:
            draws += sample_parameter_sets(sets[combo], samples, seed=seed + 7919 * ci)
        for j, pset in enumerate(draws):
            owner[len(tasks)] = (combo, j)
            tasks.append(Task(len(tasks), combo, {}, fluid, pset))
    results = execute(
        case, tasks, workers=workers, scheduler=scheduler, options=options, progress=progress
    )
    # the flags of each combination, then its band's cases (one batch for all combinations)
    flags, bands, band_runs = {}, {}, []
    for combo in have:
        fluid = combo.split("/")[1]
        nominal = results[next(i for i, (c, j) in owner.items() if c == combo and j == 0)]
        wf = from_parameter_set(sets[combo])
        flags[combo] = flags_for(sets[combo], wf, nominal["wall_speed_m_s"] or 0.0)
        if band:
            cases, runs, notes = band_tasks(
                case.for_fluid(fluid),
                wf,
                flags[combo],
                (competing or {}).get(combo, ()),
                (undetected or {}).get(combo, ()),
            )
            first = len(band_runs)
            for over, law in runs:
                band_runs.append(Task(len(band_runs), combo, over, fluid, law, tolerant=True))
            bands[combo] = (cases, range(first, len(band_runs)), notes)
    band_results = (
        execute(
            case,
            band_runs,
            workers=workers,
            scheduler=scheduler,
            options=options,
            progress=progress,
        )
        if band_runs
        else {}
    )
    rows = []
    for combo in have:
        idx = [i for i, (c, _) in owner.items() if c == combo]
        nominal = results[idx[0]]
        draws = [results[i]["delta_wob_N"] for i in idx[1:]]
        if draws:
            mean = float(np.mean(draws))
            lo, hi = (float(x) for x in np.percentile(draws, [5, 95]))
        else:
            mean, lo, hi = nominal["delta_wob_N"], None, None
        s = sets[combo]
        notes = field_notes(flags[combo])
        row_band = None
        if combo in bands:
            cases, span, more = bands[combo]
            vals = [band_results[i]["delta_wob_N"] for i in span]
            row_band = band_from_results(
                case.for_fluid(combo.split("/")[1]), nominal["delta_wob_N"], cases, vals
            )
            notes += more + [
                f"band case {band_runs[i].overrides} did not run: {band_results[i]['error']}"
                for i in span
                if band_results[i].get("error")
            ]
            notes += plan_notes(s, flags[combo], row_band, nominal["wall_speed_m_s"] or 0.0)
        rows.append(
            ComboRow(
                combo=combo,
                model=str(s["model"]),
                fit_id=(s.get("provenance") or {}).get("fit_id"),
                delta_wob_N=mean,
                delta_wob_lo_N=lo,
                delta_wob_hi_N=hi,
                vibration_length_m=nominal["vibration_length_m"],
                friction_pre_N=nominal["friction_pre_N"],
                friction_avg_N=nominal["friction_avg_N"],
                hookload_pre_N=nominal["hookload_pre_N"],
                hookload_avg_N=nominal["hookload_avg_N"],
                samples=len(draws),
                delta_wob_nominal_N=nominal["delta_wob_N"],
                sample_delta_wob_N=tuple(draws),
                band=row_band,
                extrapolated=tuple(flags[combo]["extrapolated"]),
                unidentified=tuple(flags[combo]["unidentified"]),
                fitted_range=flags[combo]["fitted_range"].to_dict(),
                notes=tuple(notes),
                index=getattr(case, "wob_index", "net"),
                indices={
                    "net_N": nominal["delta_wob_net_N"],
                    "static_to_dynamic_N": nominal["delta_wob_static_to_dynamic_N"],
                },
            )
        )
    return WobTable(
        case=getattr(case, "name", "case"), rows=tuple(rows), missing=missing, model=model
    )
