"""Compare models, see where a model fails, find the missing effect, add it.

Three entry points, each returning a frozen result with ``to_dict()``:

- :func:`compare`: fit several models on the same logs with the same settings.
- :func:`diagnose`: where the model fails (:func:`aotfit.signatures.where`) and,
  for every candidate term it lacks, a residual signature plus a refit of
  model + term scored by ΔBIC and blocked cross-validation.
- :func:`explain`: diagnose, add the top finding, refit, repeat.

Decision rule
-------------
A candidate term *counts* (becomes a finding) only when both hold:

1. ΔBIC = BIC(model + term) − BIC(model) < :data:`DBIC_THRESHOLD` (−10: "very
   strong" evidence on the Kass–Raftery scale), and
2. the blocked cross-validated rmse falls by at least :data:`CV_MARGIN` (2 %)
   relative to the model's own.

Why 2 %: on a log of a few thousand samples, a term that fits only noise lowers
the in-sample rmse by ≈ 1/(2n) relative and its cross-validated rmse moves by a
few 0.1 % either way (measured on clean synthetic logs at 0.5 % noise: the
largest CV gain of any spurious term stayed well under 1 %), while a missing
effect of 3–10 % of the friction level that the model cannot absorb lowers the
CV rmse by tens of percent. 2 % sits between with margin on both sides, and it
stops ΔBIC alone (which over-rewards tiny systematic gains on long logs) from
declaring a physically irrelevant term.

Blocked cross-validation (:func:`cv_rmse`)
------------------------------------------
The blocks of :class:`aotfit.data.FitData` (whole velocity stages of a
tribometer log, whole vibration cycles of a shaker log, whole files when there
are ≥ 3 logs) are dealt into at most :data:`N_FOLDS` folds, interleaved in time
(block i goes to fold i mod K). Each fold is fitted on the others by least
squares warm-started from the full-data fit (for a stateless model on at most
:data:`CV_MAX_TRAIN` samples, every m-th, which leaves its optimum unbiased),
predicted on the *full* series (so
that dynamic states run through the held-out block undisturbed) and scored on
the held-out samples. The CV rmse pools all held-out squared errors.

Refits are warm-started: the base model's values plus the new term's neutral
values (the term switched off), plus the best few of a seeded random screen of
the new term's parameters; each start is refined by least squares and the best
is kept. A short PSO over the whole model runs only when no start beat the base.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from aotfit.data import FitData, prepare
from aotfit.identify import FitResult, fit
from aotfit.models import Model, all_terms, parse_spec
from aotfit.signatures import (
    Features,
    Region,
    Signature,
    contribution_signature,
    signature,
    where,
)

DBIC_THRESHOLD = -10.0
CV_MARGIN = 0.02
N_FOLDS = 5
CV_MAX_TRAIN = 4000
SCREEN = 48
METRIC_KEYS = ("rmse", "nrmse", "aic", "bic", "cv_rmse")

#: parameter values that switch a term off (the base model is nested in model + term)
NEUTRAL: dict[str, Callable[[dict], float]] = {
    "c_v": lambda v: 0.0,
    "f0": lambda v: 0.0,
    "k_asym": lambda v: 0.0,
    "d_mu": lambda v: 0.0,
    "beta": lambda v: 1.0,
    "a": lambda v: 0.0,
    "b": lambda v: 0.0,
    "mu_s": lambda v: v.get("mu_c", 0.3),
    "sigma1": lambda v: 0.0,
}

Progress = Callable[[str], None] | None


def _say(progress: Progress, msg: str) -> None:
    if progress is not None:
        progress(msg)


def _data(logs, stages: bool) -> FitData:
    return logs if isinstance(logs, FitData) else prepare(list(logs), stages=stages)


def _metrics(res: FitResult, cv: float | None) -> dict[str, float]:
    m = {k: float(res.metrics[k]) for k in METRIC_KEYS if k != "cv_rmse"}
    m["cv_rmse"] = float("nan") if cv is None else float(cv)
    return m


def _params(res: FitResult) -> dict[str, dict]:
    return {k: p.to_dict() for k, p in res.params.items()}


# ---------------------------------------------------------------------------- cross-validation
def folds(data: FitData, n_folds: int = N_FOLDS) -> list[np.ndarray]:
    """Held-out masks: whole blocks, dealt into at most ``n_folds`` interleaved folds.

    With a single block (one short log) the samples are cut into ``n_folds``
    contiguous stretches instead.
    """
    blocks = np.unique(data.block)
    if blocks.size >= 2:
        k = min(n_folds, blocks.size)
        fold_of = {b: i % k for i, b in enumerate(blocks)}
        ids = np.array([fold_of[b] for b in data.block])
    else:
        k = n_folds
        ids = np.minimum((np.arange(data.n) * k) // max(data.n, 1), k - 1)
    return [ids == i for i in range(k) if np.any(ids == i) and not np.all(ids == i)]


def cv_rmse(
    model: str | Model,
    data: FitData,
    values: dict[str, float] | None = None,
    *,
    n_folds: int = N_FOLDS,
    seed: int = 0,
) -> float:
    """Blocked cross-validated rmse of ``model`` on ``data`` (see the module docstring).

    ``values`` warm-start every fold (default: a full pso+lsq fit first).
    """
    model = parse_spec(model)
    if values is None:
        values = fit(model, data, seed=seed).values
    sq = 0.0
    cnt = 0
    for held in folds(data, n_folds):
        train = data.subset(~held)
        if _pointwise(model):
            train = train.decimate(CV_MAX_TRAIN)
        res = fit(
            model, train, method="lsq", start=values, seed=seed, lsq_max_nfev=60 * (model.k + 1)
        )
        fold_values = res.values
        with np.errstate(all="ignore"):  # never worse on the training set than the warm start
            start_sse = float(
                model.sse_batch(model.vector(values)[None, :], train.series, train.y, train.w)[0]
            )
            if not start_sse > float(np.dot(train.w * res.residuals, train.w * res.residuals)):
                fold_values = dict(values)
            pred = model.evaluate(fold_values, data.series)
        r = pred[held] - data.y[held]
        sq += float(np.dot(r, r))
        cnt += int(held.sum())
    out = math.sqrt(sq / cnt) if cnt else float("nan")
    return out if math.isfinite(out) else float("inf")


def _pointwise(model: Model) -> bool:
    """The prediction at a sample depends on that sample alone (no state)."""
    return model.is_static and not model.has("rate_state")


# ---------------------------------------------------------------------------- candidates
def _load_varies(data: FitData) -> bool:
    normal = np.abs(data.series.normal)
    if data.target != "force" or normal.size == 0:
        return False
    keys = data.log_index * 100000 + np.round(data.stage).astype(np.int64)
    meds = np.array([np.median(normal[keys == k]) for k in np.unique(keys)])
    ref = float(np.median(meds)) or 1.0
    spread_between = (meds.max() - meds.min()) / ref
    q05, q95 = np.quantile(normal, [0.05, 0.95])
    return bool(spread_between > 0.05 or (q95 - q05) / ref > 0.1)


def _needs_met(needs: str, data: FitData) -> str | None:
    """None when the data can identify a term with this ``needs``, else the reason not."""
    s = data.series
    if needs == "time" and (data.mode == "curve" or np.ptp(s.t) <= 0):
        return "the data carry no test time"
    if needs == "varying_load" and not _load_varies(data):
        return "the normal load does not vary across or within the logs"
    if needs == "transients" and s.steady:
        return "steady (per-stage) data show no transients"
    if needs == "presliding":
        if s.steady:
            return "steady (per-stage) data show no pre-sliding"
        per = _samples_per_reversal(s.v)
        if per is None:
            return "no reversals to show pre-sliding"
        if per < MIN_REVERSAL_SAMPLES:
            return (
                f"the sampling does not resolve the reversals (median {per:.0f} samples "
                f"below half speed per stroke; {MIN_REVERSAL_SAMPLES} needed)"
            )
    return None


#: a dynamic (pre-sliding) term is only tested when a stroke has at least this many samples
#: below half its peak speed: with fewer, the slip increment of the reversal step is
#: dominated by discretisation and a Dahl/LuGre state cannot be identified
MIN_REVERSAL_SAMPLES = 4


def _samples_per_reversal(v: np.ndarray) -> float | None:
    sg = np.sign(v)
    cuts = np.flatnonzero(np.diff(sg) != 0) + 1
    if cuts.size < 2:
        return None
    counts = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        sp = np.abs(v[lo:hi])
        if sp.size:
            counts.append(int(np.count_nonzero(sp < 0.5 * sp.max())))
    return float(np.median(counts)) if counts else None


def candidates(model: str | Model, data: FitData) -> list[tuple[str, str | None]]:
    """Every term the model lacks, with ``None`` when it is tested or the reason it is not.

    stribeck only replaces a coulomb level; dahl and lugre only extend a static
    model; other level or dynamics terms are user terms and always tested.
    """
    model = parse_spec(model)
    out: list[tuple[str, str | None]] = []
    for term in all_terms():
        if model.has(term.name):
            continue
        reason = None
        if term.builtin and term.role == "level":
            if term.name != "stribeck" or model.level.name != "coulomb":
                reason = (
                    "a richer level law is already in the model"
                    if term.name != "coulomb"
                    else "coulomb is the simplest level"
                )
        elif term.builtin and term.role == "dynamics" and not model.is_static:
            reason = "the model has dynamics already"
        if reason is None:
            reason = _needs_met(term.needs, data)
        if reason is None:
            try:
                model.plus(term.name)
            except ValueError as exc:
                reason = str(exc)
        out.append((term.name, reason))
    return out


# ---------------------------------------------------------------------------- refit
def _unit_to_value(p, u: np.ndarray, data: FitData) -> np.ndarray:
    lo, hi = p.lower, p.upper
    scale = float(np.ptp(data.y)) or 1.0
    vmax = float(np.max(np.abs(data.series.v))) or 1.0
    if p.name in ("c_v", "sigma1"):
        hi = min(hi, 2.0 * scale / vmax)
    elif p.name == "f0":
        lo, hi = max(lo, -0.5 * scale), min(hi, 0.5 * scale)
    if p.log:
        return np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo)))
    return lo + u * (hi - lo)


def refit(
    model: str | Model, data: FitData, base: FitResult, *, seed: int = 0, n_screen: int = SCREEN
) -> FitResult:
    """Fit ``model`` (the base model plus a term), warm-started from ``base``."""
    model = parse_spec(model)
    names = model.names
    warm = {k: v for k, v in base.values.items() if k in names}
    new = [p for p in model.param_specs if p.name not in warm]
    neutral = model.defaults()
    neutral.update(warm)
    for p in new:
        if p.name in NEUTRAL:
            neutral[p.name] = float(np.clip(NEUTRAL[p.name](neutral), p.lower, p.upper))
    starts = [neutral, {**model.defaults(), **warm}]
    if new:
        rng = np.random.default_rng(seed)
        U = rng.random((n_screen, len(new)))
        P = np.tile(model.vector(neutral), (n_screen, 1))
        for j, p in enumerate(new):
            P[:, names.index(p.name)] = _unit_to_value(p, U[:, j], data)
        P = np.vstack([np.vstack([model.vector(s) for s in starts]), P])
        sub = data.decimate(8000) if _pointwise(model) else data
        with np.errstate(all="ignore"):
            sse = model.sse_batch(P, sub.series, sub.y, sub.w)
        # the nested start always, plus the best two others of the screen
        order = [i for i in np.argsort(sse) if i != 0 and np.isfinite(sse[i])][:2]
        starts = [neutral] + [model.as_dict(P[i]) for i in order]
    best: FitResult | None = None
    for st in starts:
        res = fit(model, data, method="lsq", start=st, seed=seed)
        if best is None or _better(res, best):
            best = res
    assert best is not None
    if best.metrics["rmse"] > base.metrics["rmse"] * (1 + 1e-9):  # not even the base reached
        pso = fit(model, data, seed=seed, pso_iters=40)
        if _better(pso, best):
            best = pso
    return best


def _better(a: FitResult, b: FitResult) -> bool:
    ba, bb = a.metrics["bic"], b.metrics["bic"]
    return bool(np.isfinite(ba) and (not np.isfinite(bb) or ba < bb))


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True)
class ModelScore:
    """One model of a :class:`Comparison`."""

    model: str
    k: int
    metrics: dict[str, float]
    params: dict[str, dict]
    warnings: tuple[str, ...]
    fit: FitResult = field(repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "k": self.k,
            "metrics": dict(self.metrics),
            "params": self.params,
            "warnings": list(self.warnings),
        }


@dataclass(frozen=True)
class Comparison:
    """Several models fitted on the same logs. ``best`` has the lowest BIC."""

    models: tuple[ModelScore, ...]
    best: str
    data: FitData = field(repr=False, compare=False)

    def delta_bic(self, spec: str) -> float:
        best = next(m for m in self.models if m.model == self.best)
        return next(m for m in self.models if m.model == spec).metrics["bic"] - best.metrics["bic"]

    def to_dict(self) -> dict[str, Any]:
        return {"models": [m.to_dict() for m in self.models], "best": self.best}


@dataclass(frozen=True)
class Finding:
    """A candidate term tested against the base model."""

    effect: str
    suggested_model: str
    delta_bic: float
    rmse_before: float
    rmse_after: float
    cv_rmse_before: float
    cv_rmse_after: float
    evidence: str
    counts: bool = False
    signature: Signature | None = field(default=None, repr=False, compare=False)
    fit: FitResult | None = field(default=None, repr=False, compare=False)

    @property
    def cv_gain(self) -> float:
        """Relative fall of the cross-validated rmse (positive = better)."""
        if not (math.isfinite(self.cv_rmse_after) and self.cv_rmse_before > 0):
            return float("nan")
        return 1.0 - self.cv_rmse_after / self.cv_rmse_before

    def to_dict(self) -> dict[str, Any]:
        keys = (
            "effect",
            "suggested_model",
            "delta_bic",
            "rmse_before",
            "rmse_after",
            "cv_rmse_before",
            "cv_rmse_after",
            "evidence",
        )
        return {k: getattr(self, k) for k in keys}


@dataclass(frozen=True)
class Diagnosis:
    """Outcome of :func:`diagnose`. ``findings`` holds the counted ones, best first;
    ``tested`` every candidate that was refitted; ``skipped`` the others with the reason."""

    model: str
    metrics: dict[str, float]
    where: tuple[Region, ...]
    findings: tuple[Finding, ...]
    verdict: str
    tested: tuple[Finding, ...] = ()
    skipped: tuple[tuple[str, str], ...] = ()
    base: FitResult | None = field(default=None, repr=False, compare=False)
    data: FitData | None = field(default=None, repr=False, compare=False)
    applied: FitResult | None = field(default=None, repr=False, compare=False)

    @property
    def adequate(self) -> bool:
        return self.verdict == "adequate"

    @property
    def top(self) -> Finding | None:
        return self.findings[0] if self.findings else None

    @property
    def suggested_model(self) -> str:
        return self.top.suggested_model if self.top else self.model

    def to_dict(self) -> dict[str, Any]:
        out = {
            "model": self.model,
            "metrics": dict(self.metrics),
            "where": [r.to_dict() for r in self.where],
            "findings": [f.to_dict() for f in self.findings],
            "verdict": self.verdict,
        }
        if self.applied is not None:
            out["applied"] = {
                "model": self.applied.model,
                "metrics": {
                    k: float(self.applied.metrics[k]) for k in ("rmse", "nrmse", "aic", "bic")
                },
                "params": _params(self.applied),
            }
        return out


@dataclass(frozen=True)
class Step:
    """One step of :func:`explain`."""

    model: str
    k: int
    rmse: float
    cv_rmse: float
    delta_bic: float | None  # to the previous step
    added: str | None  # the term added to reach this model
    evidence: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "k": self.k,
            "rmse": self.rmse,
            "cv_rmse": self.cv_rmse,
            "delta_bic": self.delta_bic,
            "added": self.added,
            "evidence": self.evidence,
        }


@dataclass(frozen=True)
class Explanation:
    """The diagnose → add → refit loop of :func:`explain`."""

    steps: tuple[Step, ...]
    final_model: str
    verdict: str
    diagnoses: tuple[Diagnosis, ...] = field(default=(), repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {
            "steps": [s.to_dict() for s in self.steps],
            "final_model": self.final_model,
            "verdict": self.verdict,
        }


# ---------------------------------------------------------------------------- entry points
def compare(
    models: Sequence[str | Model],
    logs,
    *,
    stages: bool = False,
    seed: int = 0,
    progress: Progress = None,
) -> Comparison:
    """Fit every model on the same data with the same settings; rank by BIC."""
    data = _data(logs, stages)
    specs = []
    for m in models:
        spec = parse_spec(m).spec
        if spec not in specs:
            specs.append(spec)
    scores = []
    for spec in specs:
        _say(progress, f"fitting {spec}")
        res = fit(spec, data, seed=seed)
        cv = cv_rmse(spec, data, res.values, seed=seed)
        scores.append(
            ModelScore(
                spec, parse_spec(spec).k, _metrics(res, cv), _params(res), tuple(res.warnings), res
            )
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
) -> Diagnosis:
    """Where ``model`` fails on ``logs``, which effect is missing, and what to fit next."""
    model = parse_spec(model)
    data = _data(logs, stages)
    if base is None or base.model != model.spec:
        _say(progress, f"fitting {model.spec}")
        base = fit(model, data, seed=seed)
    if base_cv is None:
        base_cv = cv_rmse(model, data, base.values, seed=seed)
    feats = Features(data)
    pred = base.residuals + data.y
    regions = tuple(where(data, base.residuals, features=feats))
    tested, skipped = [], []
    for name, reason in candidates(model, data):
        if reason is not None:
            skipped.append((name, reason))
            continue
        bigger = model.plus(name)
        _say(progress, f"testing {name}: refitting {bigger.spec}")
        res = refit(bigger, data, base, seed=seed)
        dbic = float(res.metrics["bic"] - base.metrics["bic"])
        cv_after = (
            cv_rmse(bigger, data, res.values, seed=seed) if dbic < DBIC_THRESHOLD else float("nan")
        )
        sig = signature(name, data, base.residuals, pred, features=feats)
        if not sig.text or sig.text.startswith("no built-in"):
            sig = contribution_signature(name, base.residuals, res.residuals - base.residuals)
        f = Finding(
            name,
            bigger.spec,
            dbic,
            float(base.metrics["rmse"]),
            float(res.metrics["rmse"]),
            float(base_cv),
            float(cv_after),
            "",
            signature=sig,
            fit=res,
        )
        counts = bool(dbic < DBIC_THRESHOLD and f.cv_gain >= CV_MARGIN)
        f = Finding(**{**f.__dict__, "evidence": _evidence(sig, f), "counts": counts})
        tested.append(f)
    tested.sort(key=lambda f: f.delta_bic)
    findings = tuple(f for f in tested if f.counts)
    verdict = f"missing: {findings[0].effect}" if findings else "adequate"
    applied = findings[0].fit if (apply and findings) else None
    return Diagnosis(
        model.spec,
        _metrics(base, base_cv),
        regions,
        findings,
        verdict,
        tuple(tested),
        tuple(skipped),
        base,
        data,
        applied,
    )


def explain(
    model: str | Model,
    logs,
    max_steps: int = 4,
    *,
    stages: bool = False,
    seed: int = 0,
    progress: Progress = None,
    on_step: Callable[[Step], None] | None = None,
) -> Explanation:
    """Diagnose, add the top finding, refit; repeat until adequate or ``max_steps`` terms added."""
    data = _data(logs, stages)
    diag = diagnose(model, data, seed=seed, progress=progress)
    steps = [
        Step(
            diag.model,
            parse_spec(diag.model).k,
            diag.metrics["rmse"],
            diag.metrics["cv_rmse"],
            None,
            None,
            "starting model",
        )
    ]
    if on_step:
        on_step(steps[-1])
    diags = [diag]
    while not diag.adequate and len(steps) <= max_steps:
        top = diag.top
        assert top is not None and top.fit is not None
        diag = diagnose(
            top.suggested_model,
            data,
            seed=seed,
            base=top.fit,
            base_cv=top.cv_rmse_after,
            progress=progress,
        )
        diags.append(diag)
        steps.append(
            Step(
                top.suggested_model,
                parse_spec(top.suggested_model).k,
                top.rmse_after,
                top.cv_rmse_after,
                top.delta_bic,
                top.effect,
                top.evidence,
            )
        )
        if on_step:
            on_step(steps[-1])
    verdict = diag.verdict
    return Explanation(tuple(steps), diag.model, verdict, tuple(diags))
