"""What a fit returns: :class:`FitResult` (frozen, ``to_dict()`` for JSON) and its metrics."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np


@dataclass(frozen=True)
class ParamValue:
    """A fitted parameter: value and standard error in SI, with its unit.

    ``vary`` is False for a parameter derived from the others (the last
    replicate deviation, which makes the deviations sum to zero).
    """

    value: float
    stderr: float | None
    unit: str
    vary: bool = True

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "stderr": self.stderr, "unit": self.unit, "vary": self.vary}


@dataclass(frozen=True, eq=False)
class FitResult:
    """Outcome of :func:`aotfit.identify.fit` (immutable). ``to_dict()`` gives the JSON form.

    Attributes beyond the obvious ones
    ----------------------------------
    target : ``"force"``, ``"coefficient"`` or ``"force_level"`` (see :mod:`aotfit.data`).
    level_kind : ``"coefficient"`` (the friction levels are coefficients μ) or
        ``"force"`` (no normal force was known: the levels are forces in N and the
        fit cannot be carried to a wall by scaling with a contact force).
    restarts : number of local refinements the global search ran.
    agree : how many of them reached the best rmse within 0.1 %.
    sign : the sign convention of the logs' friction force: ``{"flipped",
        "positive_work_share", "logs": [...]}`` (see ``docs/log-format.md``).
    logs : one dict per log (:meth:`aotfit.logs.Log.describe`): path, sha256, the
        combination and the reader's ``provenance`` (rig profile, columns as mapped,
        sign decision, where the normal force came from) and ``warnings``, so that a
        stored fit says how its data were interpreted.
    at_bound : the parameters that ended at a hard bound
        (:func:`aotfit.identify.checks.at_bounds`: param, value, side, bound, unit, the
        ``--bound`` suggestion and the warning's text). ``options["bounds"]`` holds the
        user bounds the fit ran with.
    """

    model: str
    method: str
    seed: int
    success: bool
    message: str
    params: Mapping[str, ParamValue]
    covariance: np.ndarray | None
    correlation: np.ndarray | None
    metrics: Mapping[str, float]
    residuals: np.ndarray
    warnings: tuple[str, ...]
    nfev: int
    elapsed_s: float
    target: str
    mode: str
    logs: tuple[dict, ...]
    constants: Mapping[str, float] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)
    restarts: int = 1
    agree: int = 1
    sign: Mapping[str, Any] = field(default_factory=dict)
    at_bound: tuple[dict, ...] = ()

    @property
    def level_kind(self) -> str:
        return "force" if self.target == "force_level" else "coefficient"

    @property
    def values(self) -> dict[str, float]:
        """Every parameter value, the varied ones (the model's vector) first."""
        return {k: p.value for k, p in self.params.items() if p.vary}

    @property
    def varied(self) -> list[str]:
        return [k for k, p in self.params.items() if p.vary]

    def to_dict(self) -> dict[str, Any]:
        names = self.varied

        def mat(m):
            return None if m is None else {"names": names, "matrix": _clean(m.tolist())}

        return {
            "model": self.model,
            "method": self.method,
            "seed": self.seed,
            "success": self.success,
            "message": self.message,
            "params": {k: p.to_dict() for k, p in self.params.items()},
            "covariance": mat(self.covariance),
            "correlation": mat(self.correlation),
            "metrics": dict(self.metrics),
            "warnings": list(self.warnings),
            "target": self.target,
            "level_kind": self.level_kind,
            "mode": self.mode,
            "logs": [dict(d) for d in self.logs],
            "constants": dict(self.constants),
            "elapsed_s": self.elapsed_s,
            "nfev": self.nfev,
            "restarts": self.restarts,
            "agree": self.agree,
            "sign": dict(self.sign),
            "options": dict(self.options),
            "at_bound": [dict(h) for h in self.at_bound],
        }

    def _repr_html_(self) -> str:
        from aotfit.report.notebook import fit_html

        return fit_html(self)

    def __repr__(self) -> str:
        rmse = self.metrics.get("rmse", float("nan"))
        return (
            f"FitResult({self.model}: {len(self.params)} parameters, rmse {rmse:.4g}, "
            f"{len(self.logs)} log(s), {len(self.warnings)} warnings)"
        )

    def to_pandas(self):
        """One row per parameter: value, stderr, relative stderr, unit, bound flag."""
        from aotfit.report.notebook import fit_frame

        return fit_frame(self)


def _clean(obj):
    if isinstance(obj, list):
        return [_clean(o) for o in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def metrics(y: np.ndarray, pred: np.ndarray, k: int, w: np.ndarray | None = None) -> dict:
    """rmse, nrmse = rmse / range(y), r2, and AIC/BIC of the Gaussian likelihood.

    AIC = n·ln(SS/n) + 2k, BIC = n·ln(SS/n) + k·ln n, with SS the weighted sum of
    squared residuals (the unweighted one when all weights are 1).
    """
    r = pred - y
    n = len(y)
    rss = float(np.dot(r, r))
    wss = rss if w is None else float(np.dot(w * r, w * r))
    rmse = math.sqrt(rss / n) if n else float("nan")
    span = float(np.ptp(y)) if n else 0.0
    sst = float(np.sum((y - np.mean(y)) ** 2)) if n else 0.0
    ll = n * math.log(wss / n) if wss > 0 and n else -math.inf
    return {
        "rmse": rmse,
        "nrmse": rmse / span if span > 0 else float("nan"),
        "r2": 1.0 - rss / sst if sst > 0 else float("nan"),
        "aic": ll + 2 * k,
        "bic": ll + k * math.log(n) if n else float("nan"),
        "n": n,
    }
