"""Parameter sets for the field commands: the one to use and the fits competing with it.

Both sources give the sets of an ``aotkit-parameter-sets`` export (the format
``aotfit db export`` writes, read by :func:`aotfit.db.load_parameter_sets`):
a database is exported in memory (:meth:`aotfit.db.Database.export`, every
fit), a file is read as it is. So a set from a database carries the same
provenance as one from a file (its fit id, its logs with their metadata, its
metrics).

:func:`competing_fits` picks, for one combination, the fits the data cannot
tell apart from the best one: fitted to the same logs (the same sha256 set)
and target, with a BIC within :data:`DELTA_BIC` of the best of them. The
model-form band (:mod:`aotsim.field.band`) runs them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

__all__ = ["DELTA_BIC", "SetSource", "read_sets", "competing_fits", "undetected_fits", "fit_id"]

#: fits within this BIC of the best one for the same data are competing explanations
DELTA_BIC = 10.0


class SetSource:
    """The latest set per combination and every set per combination, with a label."""

    def __init__(self, latest: dict[str, dict], every: dict[str, list[dict]], label: str):
        self.latest = latest
        self.every = every
        self.label = label

    def competing(self, combo: str, chosen: Mapping[str, Any]) -> list[dict[str, Any]]:
        """The fits competing with ``chosen`` for ``combo`` (see :func:`competing_fits`)."""
        return competing_fits(self.every.get(combo, []), chosen)

    def undetected(self, combo: str, chosen: Mapping[str, Any]) -> list[dict[str, Any]]:
        """The refits of ``chosen``'s data with one more term (see :func:`undetected_fits`)."""
        return undetected_fits(self.every.get(combo, []), chosen)


def fit_id(pset: Mapping[str, Any]) -> Any:
    """The set's fit id (provenance), or None."""
    return (pset.get("provenance") or {}).get("fit_id", pset.get("fit_id"))


def _rank(pset: Mapping[str, Any]) -> tuple:
    prov = pset.get("provenance") or {}
    fid = prov.get("fit_id")
    return (str(prov.get("created_at") or ""), fid if isinstance(fid, int) else -1)


def read_sets(db_path: str | None, params_file: str | None, model: str | None = None) -> SetSource:
    """Sets from a database (``--db``) or an export file (``--params``).

    ``model`` (a canonical spec) restricts the *latest* sets to that model; the
    competing fits are looked for among all models.
    """
    if params_file:
        from aotfit.db import load_parameter_sets

        load_parameter_sets(params_file)  # validates the document, names the file
        doc = json.loads(Path(params_file).read_text(encoding="utf-8"))
        label = str(params_file)
    elif db_path:
        from aotfit.db import open_existing, redact

        with open_existing(db_path) as db:
            doc = json.loads(db.export("json", all_fits=True))
        label = redact(str(db_path))
    else:
        raise ValueError("give a database or a parameter-set file")
    sets = doc.get("sets", []) if isinstance(doc, Mapping) else []
    if isinstance(doc, Mapping) and "model" in doc and "params" in doc:
        sets = [dict(doc)]
    every: dict[str, list[dict]] = {}
    for s in sets:
        combo = s.get("combo")
        if combo and "*" not in combo:
            every.setdefault(combo, []).append(dict(s))
    latest: dict[str, dict] = {}
    for combo, group in sorted(every.items()):
        pick = [s for s in group if model is None or s.get("model") == model]
        if pick:
            latest[combo] = max(pick, key=_rank)
    return SetSource(latest, every, label)


def _logs_key(pset: Mapping[str, Any]) -> tuple:
    logs = (pset.get("provenance") or {}).get("logs") or pset.get("logs") or []
    return tuple(sorted(str((lg or {}).get("sha256")) for lg in logs))


def _bic(pset: Mapping[str, Any]) -> float | None:
    b = (pset.get("metrics") or {}).get("bic")
    return float(b) if isinstance(b, (int, float)) else None


def competing_fits(
    group: Sequence[Mapping[str, Any]], chosen: Mapping[str, Any]
) -> list[dict[str, Any]]:
    """Fits of the same data as ``chosen`` within :data:`DELTA_BIC` of the best, but ``chosen``.

    Returns ``[{"set": pset, "delta_bic": ΔBIC to the best}]``, best first;
    one per model (its latest fit). Empty when ``chosen`` has no BIC or logs.
    """
    key = _logs_key(chosen)
    if _bic(chosen) is None or not any(key):
        return []
    same = [
        s
        for s in group
        if _logs_key(s) == key and s.get("target") == chosen.get("target") and _bic(s) is not None
    ]
    per_model: dict[str, Mapping[str, Any]] = {}
    for s in sorted(same, key=_rank):
        per_model[str(s.get("model"))] = s  # the latest fit of each model
    if not per_model:
        return []
    best = min(_bic(s) for s in per_model.values())  # type: ignore[type-var]
    out = [
        {"set": dict(s), "delta_bic": _bic(s) - best}  # type: ignore[operator]
        for s in per_model.values()
        if _bic(s) - best <= DELTA_BIC
        and fit_id(s) != fit_id(chosen)  # type: ignore[operator]
        and s.get("model") != chosen.get("model")
    ]
    return sorted(out, key=lambda d: d["delta_bic"])


def _terms(pset: Mapping[str, Any]) -> frozenset[str]:
    """The model's terms that reach the wall (lab nuisances such as ``replicate`` and
    ``offset`` left out: :mod:`aotsim.case.friction` drops them)."""
    from aotsim.case.friction import WALL_DROPPED

    return frozenset(str(pset.get("model") or "").split("+")) - {""} - set(WALL_DROPPED)


def undetected_fits(
    group: Sequence[Mapping[str, Any]], chosen: Mapping[str, Any]
) -> list[dict[str, Any]]:
    """Fits of the same data as ``chosen`` whose model is ``chosen``'s plus one term.

    The diagnosis tests each candidate term by such a refit (with its nuisance terms,
    e.g. ``replicate``, which do not count here: they never reach the wall) and keeps the
    model without it when the term does not count (``scripts/demo.py`` and
    ``scripts/diagnosed_fits.py`` store those refits). So a term here is one the lab
    logs did not detect; the band runs it at its detection limit
    (:func:`aotsim.field.band.band_cases`). Returns ``[{"term", "set"}]``, one per
    term (its latest refit), sorted by term.
    """
    key = _logs_key(chosen)
    if not any(key):
        return []
    base = _terms(chosen)
    latest: dict[str, Mapping[str, Any]] = {}
    for s in sorted(group, key=_rank):
        extra = _terms(s) - base
        if (
            _logs_key(s) == key
            and s.get("target") == chosen.get("target")
            and base < _terms(s)
            and len(extra) == 1
        ):
            latest[next(iter(extra))] = s
    return [{"term": t, "set": dict(latest[t])} for t in sorted(latest)]
