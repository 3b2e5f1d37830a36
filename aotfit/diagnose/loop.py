"""compare, diagnose and explain: the loop of fitting, seeing where a model fails,
testing the missing effects and adding the one that counts."""

from __future__ import annotations

import math
import warnings
from typing import Callable, Mapping, Sequence

import numpy as np

from aotfit.data import FitData, prepare
from aotfit.diagnose.candidates import candidates, needs_met, with_term
from aotfit.diagnose.crossval import cv_rmse
from aotfit.diagnose.refit import refit
from aotfit.diagnose.results import (
    Comparison,
    Diagnosis,
    Explanation,
    Finding,
    ModelScore,
    Step,
    _params,
)
from aotfit.identify import FitResult, fit
from aotfit.models import Model, parse_spec
from aotfit.signatures import Features, Signature, contribution_signature, signature, where

#: a finding needs ΔBIC below this, the CV rmse down by CV_MARGIN, and every parameter of
#: the added term identified by the refit (see :func:`_unidentified`)
DBIC_THRESHOLD = -10.0
CV_MARGIN = 0.02
METRIC_KEYS = ("rmse", "nrmse", "aic", "bic", "cv_rmse")

Progress = Callable[[str], None] | None
Bounds = Mapping[str, tuple[float, float]] | None


def _say(progress: Progress, msg: str) -> None:
    if progress is not None:
        progress(msg)


def _data(logs, stages: bool) -> FitData:
    return logs if isinstance(logs, FitData) else prepare(list(logs), stages=stages)


def _metrics(res: FitResult, cv: float | None) -> dict[str, float]:
    m = {k: float(res.metrics[k]) for k in METRIC_KEYS if k != "cv_rmse"}
    m["cv_rmse"] = float("nan") if cv is None else float(cv)
    return m


def _numerical(caught) -> list[str]:
    return sorted({f"numerical: {w.message}" for w in caught})


def compare(
    models: Sequence[str | Model],
    logs,
    *,
    stages: bool = False,
    seed: int = 0,
    progress: Progress = None,
    bounds: Bounds = None,
) -> Comparison:
    """Fit every model on the same data with the same settings; rank by BIC.

    ``bounds``: user bounds, name -> (lower, upper), for every model (``--bound``).
    """
    data = _data(logs, stages)
    specs: list[Model] = []
    for m in models:
        spec = parse_spec(m).with_bounds(bounds)
        if spec.spec not in [s.spec for s in specs]:
            specs.append(spec)
    scores = []
    for model in specs:
        spec = model.spec
        _say(progress, f"fitting {spec}")
        with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
            warnings.simplefilter("always")
            res = fit(model, data, seed=seed)
            cv = cv_rmse(model, data, res.values, seed=seed)
        warns = tuple(res.warnings) + tuple(_numerical(caught))
        scores.append(
            ModelScore(spec, len(res.values), _metrics(res, cv), _params(res), warns, res)
        )
    best = min(scores, key=lambda s: s.metrics["bic"]).model
    return Comparison(tuple(scores), best, data)


def _evidence(sig: Signature, f: Finding) -> str:
    cv = (
        f"CV rmse {f.cv_rmse_before:.4g} → {f.cv_rmse_after:.4g} ({-100 * f.cv_gain:+.1f} %)"
        if math.isfinite(f.cv_rmse_after)
        else "CV not run (ΔBIC too small)"
    )
    return (
        f"{sig.text}; adding {f.effect}: ΔBIC {f.delta_bic:.1f}, rmse {f.rmse_before:.4g} → "
        f"{f.rmse_after:.4g}, {cv}"
    )


def _scatter_text(res: FitResult) -> str:
    devs = [p.value for k, p in res.params.items() if k.startswith("rep_")]
    listed = ", ".join(f"{100 * d:+.1f} %" for d in devs)
    return (
        f"the logs' friction levels differ ({listed} about their mean, one per log); "
        "a nuisance: the shared terms are tested with it in place"
    )


def _unidentified(res: FitResult, work: FitResult) -> list[str]:
    """The added term's parameters that the refit did not identify, with the fit's reason.

    A parameter is unidentified when it sits at a bound, has no finite standard
    error, or has a standard error above its value (the fit's own warnings say so).
    """
    new = [k for k in res.varied if k not in work.params and not k.startswith("rep_")]
    out = []
    for k in new:
        why = next(
            (
                w
                for w in res.warnings
                if w.startswith(f"{k} = ")
                and " bound " in w
                or w.startswith(f"{k} is not identifiable")
                or w.startswith(f"{k} is poorly identified")
            ),
            None,
        )
        if why is not None:
            out.append(why)
    return out


def _test(name, bigger, data, work, work_cv, feats, seed, progress, nuisance=False) -> Finding:
    """Refit ``bigger`` (work's model + ``name``) and score it against ``work``."""
    _say(progress, f"testing {name}: refitting {bigger.spec}")
    res = refit(bigger, data, work, seed=seed)
    dbic = float(res.metrics["bic"] - work.metrics["bic"])
    cv_after = (
        cv_rmse(bigger, data, res.values, seed=seed) if dbic < DBIC_THRESHOLD else float("nan")
    )
    if nuisance:
        sig = Signature(name, 1.0, _scatter_text(res))
    else:
        pred = work.residuals + data.y
        sig = signature(name, data, work.residuals, pred, features=feats)
        if not sig.text or sig.text.startswith("no built-in"):
            sig = contribution_signature(name, work.residuals, res.residuals - work.residuals)
    f = Finding(
        name,
        bigger.spec,
        dbic,
        float(work.metrics["rmse"]),
        float(res.metrics["rmse"]),
        float(work_cv),
        float(cv_after),
        "",
        signature=sig,
        fit=res,
        nuisance=nuisance,
    )
    counts = bool(dbic < DBIC_THRESHOLD and f.cv_gain >= CV_MARGIN)
    evidence = _evidence(sig, f)
    lost = [] if nuisance else _unidentified(res, work)
    reason = None if counts else _not_counted(f)
    if counts and lost:
        counts = False
        reason = "the refit cannot identify the term (" + "; ".join(lost) + ")"
        evidence += "; not counted: " + reason
    return Finding(**{**f.__dict__, "evidence": evidence, "counts": counts, "reason": reason})


def _not_counted(f: Finding) -> str:
    """Why a refit with these scores is no finding (the decision rule's words)."""
    if not f.delta_bic < DBIC_THRESHOLD:
        return f"ΔBIC {f.delta_bic:.1f} is not below {DBIC_THRESHOLD:g}"
    gain = f.cv_gain
    if not math.isfinite(gain):
        return "the cross-validated rmse could not be computed"
    need = f"{100 * CV_MARGIN:g} %"
    if gain < 0:
        return f"the CV rmse rose {-100 * gain:.1f} % (a finding needs a fall of {need})"
    return f"the CV rmse fell {100 * gain:.1f} %, less than the {need} a finding needs"


def diagnose(
    model: str | Model,
    logs,
    *,
    stages: bool = False,
    seed: int = 0,
    apply: bool = False,
    base: FitResult | None = None,
    base_cv: float | None = None,
    progress: Progress = None,
    bounds: Bounds = None,
) -> Diagnosis:
    """Where ``model`` fails on ``logs``, which effect is missing, and what to fit next.

    With several logs, the replicate scatter is tested first (a level per log,
    cross-validated within the logs); when it counts, it stays in the model
    while the other candidates are tested, and it is reported as a nuisance.

    The verdict is ``missing: TERM`` for the top finding; with none, ``adequate``
    unless a parameter of the fitted model sits at a bound: then ``at a bound: …``,
    naming each such parameter, its bound and the ``--bound`` that widens it
    (``bounds``: user bounds, name -> (lower, upper), :mod:`aotfit.identify.bounds`).
    A model held by its bounds fits the data only as well as the bound lets it.
    """
    with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
        warnings.simplefilter("always")
        diag = _diagnose(model, logs, stages, seed, apply, base, base_cv, progress, bounds)
    extra = tuple(w for w in _numerical(caught) if w not in diag.warnings)
    return Diagnosis(**{**diag.__dict__, "warnings": diag.warnings + extra})


def _diagnose(model, logs, stages, seed, apply, base, base_cv, progress, bounds) -> Diagnosis:
    data = _data(logs, stages)
    model = parse_spec(model).bound(data.n_logs).with_bounds(bounds)
    if base is None or base.model != model.spec:
        _say(progress, f"fitting {model.spec}")
        base = fit(model, data, seed=seed)
    if base_cv is None:
        base_cv = cv_rmse(model, data, base.values, seed=seed)
    feats = Features(data)
    regions = tuple(where(data, base.residuals, features=feats))
    work, work_model, work_cv = base, model, base_cv
    nuisance: list[Finding] = []
    if not model.has("replicate") and needs_met("replicates", data) is None:
        rep_model = model.plus("replicate")
        inner_cv = cv_rmse(model, data, base.values, seed=seed, inner=True)
        f = _test("replicate", rep_model, data, base, inner_cv, feats, seed, progress, True)
        if f.counts:
            nuisance.append(f)
            work, work_model, work_cv = f.fit, rep_model, f.cv_rmse_after
    tested, skipped = [], []
    for name, reason in candidates(work_model, data):
        if reason is not None:
            if not (name == "replicate" and reason == "tested first, as a nuisance"):
                skipped.append((name, reason))
            continue
        tested.append(
            _test(
                name, with_term(work_model, name, data), data, work, work_cv, feats, seed, progress
            )
        )
    tested.sort(key=lambda f: f.delta_bic)
    findings = tuple(f for f in tested if f.counts)
    verdict = verdict_of(findings, base)
    applied = findings[0].fit if (apply and findings) else None
    return Diagnosis(
        model.spec,
        _metrics(base, base_cv),
        regions,
        findings,
        verdict,
        tuple(nuisance) + tuple(tested),
        tuple(skipped),
        base,
        data,
        applied,
        tuple(nuisance),
        tuple(base.warnings),
        tuple(base.at_bound),
    )


def verdict_of(findings: Sequence[Finding], base: FitResult) -> str:
    """``missing: TERM``, else ``at a bound: …`` (see :func:`diagnose`), else ``adequate``."""
    if findings:
        return f"missing: {findings[0].effect}"
    if base.at_bound:
        return "at a bound: " + "; ".join(
            f"{h['text']} (refit with {h['suggestion']})" for h in base.at_bound
        )
    return "adequate"


def explain(
    model: str | Model,
    logs,
    max_steps: int = 4,
    *,
    stages: bool = False,
    seed: int = 0,
    progress: Progress = None,
    on_step: Callable[[Step], None] | None = None,
    bounds: Bounds = None,
) -> Explanation:
    """Diagnose, add the top finding, refit; repeat until no candidate counts or
    ``max_steps`` terms were added. The verdict is the last diagnosis' (``adequate``,
    ``missing: …`` or ``at a bound: …``)."""
    data = _data(logs, stages)
    diag = diagnose(model, data, seed=seed, progress=progress, bounds=bounds)
    steps = [
        Step(
            diag.model,
            len(diag.base.values) if diag.base is not None else parse_spec(diag.model).k,
            diag.metrics["rmse"],
            diag.metrics["cv_rmse"],
            None,
            None,
            "starting model",
            tuple(diag.candidates()),
            diag.verdict,
        )
    ]
    if on_step:
        on_step(steps[-1])
    diags = [diag]
    while diag.findings and len(steps) <= max_steps:
        top = diag.top
        assert top is not None and top.fit is not None
        for nz in diag.nuisance:  # the scatter enters the model with the first finding
            steps.append(
                Step(
                    nz.suggested_model,
                    len(nz.fit.values),
                    nz.rmse_after,
                    nz.cv_rmse_after,
                    nz.delta_bic,
                    nz.effect,
                    nz.evidence,
                )
            )
            if on_step:
                on_step(steps[-1])
        diag = diagnose(
            top.suggested_model,
            data,
            seed=seed,
            base=top.fit,
            base_cv=top.cv_rmse_after,
            progress=progress,
            bounds=bounds,
        )
        diags.append(diag)
        steps.append(
            Step(
                top.suggested_model,
                len(top.fit.values),
                top.rmse_after,
                top.cv_rmse_after,
                top.delta_bic,
                top.effect,
                top.evidence,
                tuple(diag.candidates()),
                diag.verdict,
            )
        )
        if on_step:
            on_step(steps[-1])
    verdict = diag.verdict
    return Explanation(tuple(steps), diag.model, verdict, tuple(diags))
