"""Which terms a model lacks, and whether the data can show each of them.

Every registered term the model lacks is a candidate, unless

* it is a level law while the model has a richer one (``stribeck`` only replaces
  ``coulomb``), or a second dynamics term;
* the data cannot identify it (the term's ``needs``): ``time`` (test time),
  ``varying_load`` (the normal load varies across or within the logs by more than
  5 % / 10 %), ``transients`` and ``presliding`` (raw samples with reversals, not
  per-stage means), ``replicates`` (two or more logs of one condition:
  :func:`replicate_set`).

Pre-sliding (``dahl``, ``lugre``) used to need a minimum number of samples per
reversal. That rule was wrong for logs with a position column, where the state
evolves with the measured displacement and a reversal spans as many samples as
the pre-sliding distance does, however few fall below half speed. Now the
candidate is always refitted when the data reverse, and ΔBIC and the
cross-validated error decide, as for every other term.

``replicate`` is not a candidate of its own: :func:`aotfit.diagnose.diagnose`
tests it first, as a nuisance, whenever there are several logs.
"""

from __future__ import annotations

import numpy as np

from aotfit.data import FitData
from aotfit.models import Model, all_terms, parse_spec
from aotfit.models.ratestate import LAWS


def load_varies(data: FitData) -> bool:
    """The normal load varies between logs/stages (> 5 %) or within them (> 10 %)."""
    normal = np.abs(data.series.normal)
    if not _load_known(data) or normal.size == 0:
        return False
    keys = data.log_index * 100000 + np.round(data.stage).astype(np.int64)
    meds = np.array([np.median(normal[keys == k]) for k in np.unique(keys)])
    ref = float(np.median(meds)) or 1.0
    spread_between = (meds.max() - meds.min()) / ref
    q05, q95 = np.quantile(normal, [0.05, 0.95])
    return bool(spread_between > 0.05 or (q95 - q05) / ref > 0.1)


def _load_known(data: FitData) -> bool:
    """The model sees the normal force: a force target, or coefficients with their load."""
    return data.target == "force" or bool(getattr(data.series, "per_normal", False))


def _reverses(v: np.ndarray) -> bool:
    s = np.sign(v)
    s = s[s != 0]
    return bool(np.count_nonzero(np.diff(s)) >= 2)


def needs_met(needs: str, data: FitData) -> str | None:
    """None when the data can identify a term with this ``needs``, else the reason not."""
    s = data.series
    if needs == "time" and (data.mode == "curve" or np.ptp(s.t) <= 0):
        return "the data carry no test time"
    if needs == "varying_load" and not load_varies(data):
        if not _load_known(data):
            return "no normal force is known"
        return "the normal load does not vary across or within the logs"
    if needs == "transients" and s.steady:
        return "steady (per-stage) data show no transients"
    if needs == "presliding":
        if s.steady:
            return "steady (per-stage) data show no pre-sliding"
        if not _reverses(s.v):
            return "no reversals to show pre-sliding"
    if needs == "replicates":
        return replicate_set(data)
    return None


#: logs are replicates of one condition when their median normal loads agree within this
REPLICATE_LOAD_RTOL = 0.05


def replicate_set(data: FitData) -> str | None:
    """None when the logs are replicates of one condition, else why they are not.

    Replicates: two or more logs of one kind, one steel–fluid–rock combination
    (where the logs name it) and one normal load (medians within 5 %). A load
    series is not a replicate set: a level per log would absorb the very load
    dependence that ``load_exponent`` tests.
    """
    if data.n_logs < 2:
        return "one log: no scatter between replicates"
    logs = data.logs
    if len({lg.kind for lg in logs}) > 1:
        return "the logs are of different kinds, not replicates"
    combos = {lg.combo for lg in logs if lg.combo}
    if len(combos) > 1:
        return "the logs are of different steel–fluid–rock combinations, not replicates"
    if _load_known(data):
        normal = np.abs(data.series.normal)
        meds = np.array([np.median(normal[data.log_index == i]) for i in range(data.n_logs)])
        ref = float(np.median(meds)) or 1.0
        if (meds.max() - meds.min()) / ref > REPLICATE_LOAD_RTOL:
            return (
                f"the logs are not replicates of one condition: their normal loads differ "
                f"({meds.min():.3g}–{meds.max():.3g} N)"
            )
    return None


def load_point_driven(data: FitData) -> str | None:
    """How rate-and-state couples to these logs: ``"given"`` (a rig stiffness in the
    metadata), ``"fitted"`` (every log a one-direction test whose velocity is derived
    from the load point's displacement: the stiffness is fitted), None (the velocity is
    the slip velocity)."""
    if data.series.stiffness > 0:
        return "given"
    if data.mode != "raw":
        return None
    vel = [lg.provenance.get("velocity") or {} for lg in data.logs]
    if vel and all(d.get("source") == "derived" and d.get("one_direction") for d in vel):
        return "fitted"
    return None


def with_term(model: Model, name: str, data: FitData) -> Model:
    """``model`` plus the candidate ``name``; a rate-and-state law on load-point-driven
    logs without a given stiffness comes with ``rig_stiffness`` (the coupling fitted)."""
    bigger = model.plus(name)
    if name in LAWS and load_point_driven(data) == "fitted" and not bigger.has("rig_stiffness"):
        bigger = bigger.plus("rig_stiffness")
    return bigger


def candidates(model: str | Model, data: FitData) -> list[tuple[str, str | None]]:
    """Every term the model lacks, with ``None`` when it is tested or the reason it is not."""
    model = parse_spec(model)
    out: list[tuple[str, str | None]] = []
    for term in all_terms():
        if model.has(term.name):
            continue
        reason = None
        if term.name == "replicate":
            reason = needs_met(term.needs, data) or "tested first, as a nuisance"
        elif term.builtin and term.role == "level":
            if term.name != "stribeck" or model.level.name != "coulomb":
                reason = (
                    "a richer level law is already in the model"
                    if term.name != "coulomb"
                    else "coulomb is the simplest level"
                )
        elif term.builtin and term.role == "dynamics" and not model.is_static:
            reason = "the model has dynamics already"
        elif term.needs == "rate_state" and not any(model.has(n) for n in LAWS):
            reason = "extends a rate-and-state law, which the model lacks"
        elif term.name == "rate_state_slip" and not model.has("rate_state"):
            reason = "the slip law is the alternative to rate_state's aging law: name it to compare"
        elif term.name == "rig_stiffness" and load_point_driven(data) is None:
            reason = "the logs' velocity is the slip velocity (no load point to couple)"
        if reason is None and term.needs != "rate_state":
            reason = needs_met(term.needs, data)
        if reason is None:
            try:
                model.plus(term.name)
            except ValueError as exc:
                reason = str(exc)
        out.append((term.name, reason))
    return out
