"""What the diagnosis returns: frozen results with ``to_dict()`` (the words live in
:mod:`aotfit.cli_diagnose` and :mod:`aotfit.report`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

from aotfit.data import FitData
from aotfit.identify import FitResult
from aotfit.signatures import Region, Signature


def _params(res: FitResult) -> dict[str, dict]:
    return {k: p.to_dict() for k, p in res.params.items()}


class _Shown:
    """The notebook face of a comparison, diagnosis or explanation: an HTML table with the
    verdict, a one-line repr, a data frame and the report's panels
    (:mod:`aotfit.report.notebook`)."""

    def _repr_html_(self) -> str:
        from aotfit.report.notebook import result_html

        return result_html(self)

    def __repr__(self) -> str:
        from aotfit.report.notebook import short

        return short(self)

    def to_pandas(self):
        """One row per model (a comparison), per candidate effect (a diagnosis: the
        candidate table) or per step (an explanation); units in the column names."""
        from aotfit.report.notebook import result_frame

        return result_frame(self)

    def plot(self, ax=None, kind: str | None = None, against: str = "velocity"):
        """One panel of the report on ``ax``: ``kind`` in :data:`aotfit.report.notebook.KINDS`
        (default ``"measured"``; ``"steps"``, the error fall, for an explanation); the Axes."""
        from aotfit.report.notebook import plot

        return plot(self, ax, kind, against)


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


@dataclass(frozen=True, repr=False)
class Comparison(_Shown):
    """Several models fitted on the same logs. ``best`` has the lowest BIC."""

    #: what :mod:`aotfit.report` draws for it
    report_kind: ClassVar[str] = "comparison"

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
    nuisance: bool = False
    reason: str | None = None  # why it does not count (None when it counts)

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

    def row(self) -> dict[str, Any]:
        """This candidate's row of the candidate table (see :meth:`Diagnosis.candidates`)."""
        return {
            "effect": self.effect,
            "tested": True,
            "counted": self.counts,
            "nuisance": self.nuisance,
            "reason": self.reason,
            "delta_bic": self.delta_bic,
            "rmse_after": self.rmse_after,
            "cv_rmse_after": _finite(self.cv_rmse_after),
            "cv_gain": _finite(self.cv_gain),
            "evidence": self.evidence,
            "signature": self.signature.text if self.signature else None,
        }


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def skipped_row(effect: str, reason: str) -> dict[str, Any]:
    """The candidate table's row of a term that was not tested, with the reason."""
    return {
        "effect": effect,
        "tested": False,
        "counted": False,
        "nuisance": False,
        "reason": reason,
        "delta_bic": None,
        "rmse_after": None,
        "cv_rmse_after": None,
        "cv_gain": None,
        "evidence": None,
        "signature": None,
    }


@dataclass(frozen=True, repr=False)
class Diagnosis(_Shown):
    """Outcome of :func:`aotfit.diagnose.diagnose`.

    ``findings`` holds the counted physical effects, best first; ``nuisance`` the
    replicate scatter when it counts (tested first, and kept in the model while
    the others are tested); ``tested`` every candidate that was refitted;
    ``skipped`` the others with the reason; ``warnings`` what the base fit and
    the reader reported (sign flipped, no normal force, numerical trouble).
    """

    #: what :mod:`aotfit.report` draws for it
    report_kind: ClassVar[str] = "diagnosis"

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
    nuisance: tuple[Finding, ...] = ()
    warnings: tuple[str, ...] = ()
    at_bound: tuple[dict, ...] = ()  # the model's parameters at a bound (FitResult.at_bound)

    @property
    def adequate(self) -> bool:
        return self.verdict == "adequate"

    @property
    def top(self) -> Finding | None:
        return self.findings[0] if self.findings else None

    @property
    def suggested_model(self) -> str:
        return self.top.suggested_model if self.top else self.model

    def candidates(self) -> list[dict[str, Any]]:
        """The whole candidate table: every term tested (ranked as the text shows them),
        then every term not tested, with the reason.

        Keys: ``effect``, ``tested``, ``counted``, ``nuisance``, ``reason`` (why it did
        not count or was not tested; None when it counts), ``delta_bic``,
        ``rmse_after``, ``cv_rmse_after`` (None where CV did not run), ``cv_gain`` (its
        relative fall against the model's own CV rmse), ``evidence``
        and ``signature`` (the residual signature the text prints).
        """
        return [f.row() for f in self.tested] + [skipped_row(n, r) for n, r in self.skipped]

    def to_dict(self) -> dict[str, Any]:
        out = {
            "model": self.model,
            "metrics": dict(self.metrics),
            "where": [r.to_dict() for r in self.where],
            "findings": [f.to_dict() for f in self.findings],
            "candidates": self.candidates(),
            "nuisance": [f.to_dict() for f in self.nuisance],
            "verdict": self.verdict,
            "at_bound": [dict(h) for h in self.at_bound],
            "suggested_model": self.suggested_model,
            "warnings": list(self.warnings),
            "sign": dict(self.base.sign) if self.base is not None else {},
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
    #: the candidate table of this step's model (:meth:`Diagnosis.candidates`); empty for
    #: the replicate nuisance, which enters together with the next finding
    candidates: tuple[dict, ...] = field(default=(), compare=False)
    verdict: str | None = None  # the diagnosis of this step's model

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "k": self.k,
            "rmse": self.rmse,
            "cv_rmse": self.cv_rmse,
            "delta_bic": self.delta_bic,
            "added": self.added,
            "evidence": self.evidence,
            "verdict": self.verdict,
            "candidates": [dict(c) for c in self.candidates],
        }


@dataclass(frozen=True, repr=False)
class Explanation(_Shown):
    """The diagnose → add → refit loop of :func:`explain`."""

    #: what :mod:`aotfit.report` draws for it
    report_kind: ClassVar[str] = "explanation"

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
