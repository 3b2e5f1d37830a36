"""Parameter identification: particle-swarm global search, then bounded least squares.

``fit(model, logs, method="pso+lsq", seed=0)`` minimises the weighted sum of
squared residuals Σ w·(F_model - F_measured)² over the model's parameters.

Methods (chosen by name from :data:`METHODS`):

``pso``
    pyswarms' global-best PSO in the unit cube of the *search box* (the
    parameter bounds, log-scaled where a parameter spans decades; additive
    force terms get a box scaled to the data). The swarm is evaluated at once
    by a numba kernel parallel over particles. pyswarms draws from numpy's
    global generator: it is seeded with ``seed`` and restored afterwards. For
    static models on long logs the swarm sees every m-th sample (at most
    ``pso_max_samples``), which leaves a pointwise model's optimum unbiased;
    models with a state see 8 contiguous windows spread over the data (at most
    4·``pso_max_samples`` samples in all), since thinning would break the state.
``lsq``
    lmfit's bounded trust-region least squares (scipy ``least_squares``) on
    all samples, from the PSO best or from a data-based guess; log-scaled
    parameters are refined as log10 values. The covariance is (JᵀJ)⁻¹ scaled
    by the reduced chi-square, inflated by (1 + ρ)/(1 − ρ) when the residuals
    have a positive lag-1 autocorrelation ρ; standard errors and correlations
    come from it.
``pso+lsq``
    Both, in that order (the default).

Failing to converge is reported in :class:`FitResult` (``success``,
``message``), never raised.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from aotfit.data import FitData, prepare
from aotfit.errors import FitInputError
from aotfit.models import Model, parse_spec
from aotfit.models.dynamic import V_STAR

METHODS = ("pso+lsq", "pso", "lsq")
_LOG_CFG = Path(__file__).with_name("_pyswarms_logging.yml")


@dataclass(frozen=True)
class ParamValue:
    """A fitted parameter: value and standard error in SI, with its unit."""

    value: float
    stderr: float | None
    unit: str
    vary: bool = True

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "stderr": self.stderr, "unit": self.unit, "vary": self.vary}


@dataclass(frozen=True, eq=False)
class FitResult:
    """Outcome of :func:`fit` (immutable). ``to_dict()`` gives the JSON form."""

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

    @property
    def values(self) -> dict[str, float]:
        return {k: p.value for k, p in self.params.items()}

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
            "mode": self.mode,
            "logs": [dict(d) for d in self.logs],
            "constants": dict(self.constants),
            "elapsed_s": self.elapsed_s,
            "nfev": self.nfev,
            "options": dict(self.options),
        }


def _clean(obj):
    if isinstance(obj, list):
        return [_clean(o) for o in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# ---------------------------------------------------------------------------- search space
class _Space:
    """Map between the unit cube (PSO), internal lsq variables and parameter values."""

    def __init__(self, model: Model, data: FitData):
        self.model = model
        self.specs = model.param_specs
        self.log = np.array([p.log for p in self.specs])
        self.lower, self.upper = model.bounds()
        lo, hi = self.lower.copy(), self.upper.copy()
        scale = float(np.ptp(data.y)) or 1.0
        vmax = float(np.max(np.abs(data.series.v))) or 1.0
        for i, p in enumerate(self.specs):  # data-scaled boxes for additive force terms
            if p.name == "c_v" or p.name == "sigma1":
                hi[i] = min(hi[i], 2.0 * scale / vmax)
            elif p.name == "f0":
                lo[i], hi[i] = max(lo[i], -0.5 * scale), min(hi[i], 0.5 * scale)
        self.box_lo, self.box_hi = lo, hi

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        lo = np.where(self.log, self.box_lo, 1.0)
        hi = np.where(self.log, self.box_hi, 1.0)
        lg = np.exp(np.log(lo) + U * (np.log(hi) - np.log(lo)))
        return np.where(self.log, lg, self.box_lo + U * (self.box_hi - self.box_lo))


@contextmanager
def _seeded_global_rng(seed: int):
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


@contextmanager
def _quiet_pyswarms():
    """pyswarms' Reporter configures the root logger and writes ./report.log unless
    ``LOG_CFG`` names a logging config: point it at a do-nothing config meanwhile."""
    old = os.environ.get("LOG_CFG")
    os.environ["LOG_CFG"] = str(_LOG_CFG)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("LOG_CFG", None)
        else:
            os.environ["LOG_CFG"] = old


def _pso(model, data, space, seed, n_particles, iters, max_samples, progress):
    # the swarm explores on at most max_samples samples: every m-th one for pointwise
    # models, contiguous windows for models with a state; least squares then use all
    sub = data.decimate(max_samples) if _pointwise(model) else data.windows(4 * max_samples)
    counter = {"nfev": 0}
    bar = _progress_bar(iters, f"PSO {model.spec}") if progress else None

    def objective(U):
        P = space.from_unit(U)
        counter["nfev"] += len(P)
        if bar is not None:
            bar.update(1)
        return model.sse_batch(P, sub.series, sub.y, sub.w)

    with _quiet_pyswarms():
        from pyswarms.single import GlobalBestPSO

        with _seeded_global_rng(seed):
            opt = GlobalBestPSO(
                n_particles=n_particles,
                dimensions=model.k,
                options={"c1": 1.49, "c2": 1.49, "w": 0.72},
                bounds=(np.zeros(model.k), np.ones(model.k)),
                ftol=1e-6,
                ftol_iter=15,
            )
            cost, pos = opt.optimize(objective, iters=iters, verbose=False)
    if bar is not None:
        bar.close()
    return space.from_unit(np.clip(pos, 0, 1)), counter["nfev"], len(opt.cost_history)


def _pointwise(model: Model) -> bool:
    """Static and stateless: the prediction at a sample depends on that sample alone."""
    return model.is_static and not model.has("rate_state")


def _progress_bar(total, desc):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="it", leave=False)


def _guess(model: Model, data: FitData) -> np.ndarray:
    """Start for a least-squares-only fit: defaults, with mu levels from the data."""
    values = model.defaults()
    normal = np.abs(data.series.normal)
    ok = normal > 0
    mu = float(np.median(np.abs(data.y[ok]) / normal[ok])) if np.any(ok) else 0.3
    for name in ("mu_c",):
        if name in values:
            values[name] = float(np.clip(mu, 1e-3, 1.5))
    if "mu_s" in values:
        values["mu_s"] = float(np.clip(1.2 * mu, 1e-3, 2.0))
    return model.vector(values)


def _lsq(model, data, space, start, max_nfev, covariance=True):
    import lmfit

    params = lmfit.Parameters()
    for i, p in enumerate(space.specs):
        x0 = float(np.clip(start[i], p.lower, p.upper))
        if p.log:
            params.add(
                p.name, value=math.log10(x0), min=math.log10(p.lower), max=math.log10(p.upper)
            )
        else:
            params.add(p.name, value=x0, min=p.lower, max=p.upper)
    series, y, w = data.series, data.y, data.w
    logmask = space.log

    def to_values(pars):
        x = np.array([pars[p.name].value for p in space.specs])
        x[logmask] = 10.0 ** x[logmask]
        return x

    def residual(pars):
        with np.errstate(all="ignore"):
            r = w * (model.evaluate(to_values(pars), series) - y)
        return np.where(np.isfinite(r), r, 1e30)

    with warnings.catch_warnings():
        # lmfit's own stderr estimate warns on singular covariances; ours is computed below
        warnings.simplefilter("ignore", RuntimeWarning)
        out = lmfit.minimize(
            residual, params, method="least_squares", max_nfev=max_nfev, x_scale="jac"
        )
    x = to_values(out.params)
    if not covariance:
        return x, None, bool(out.success), str(out.message), int(out.nfev)
    internal = np.array([out.params[p.name].value for p in space.specs])
    r0 = residual(out.params)
    cov_internal, n_jac = _covariance(
        lambda z: residual(_with(out.params, space.specs, z)), internal, r0, space
    )
    jac = np.where(logmask, x * math.log(10.0), 1.0)  # d value / d internal
    cov = cov_internal * np.outer(jac, jac)
    return x, cov, bool(out.success), str(out.message), int(out.nfev) + n_jac


def _with(params, specs, z):
    pars = params.copy()
    for p, val in zip(specs, z):
        pars[p.name].value = float(val)
    return pars


def _covariance(fun, z, r0, space):
    """Covariance of the internal variables, s²·(JᵀJ)⁻¹, with a central-difference Jacobian.

    Directions the data do not constrain (singular values below 1e-9 of the
    largest) make the variance of every parameter taking part in them
    infinite, so that they are reported as not identifiable; the others come
    from the pseudo-inverse.
    """
    k, n = len(z), len(r0)
    lo = np.where(space.log, np.log10(np.where(space.log, space.lower, 1.0)), space.lower)
    hi = np.where(space.log, np.log10(np.where(space.log, space.upper, 1.0)), space.upper)
    J = np.empty((n, k))
    for i in range(k):
        h = 1e-6 * max(abs(z[i]), 1e-3 * (hi[i] - lo[i]), 1e-12)
        zp, zm = z.copy(), z.copy()
        zp[i] = min(z[i] + h, hi[i])
        zm[i] = max(z[i] - h, lo[i])
        J[:, i] = (fun(zp) - fun(zm)) / (zp[i] - zm[i])
    dof = max(n - k, 1)
    s2 = float(np.dot(r0, r0)) / dof
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > 1e-9 * (sv[0] if sv.size and sv[0] > 0 else 1.0)
    inv = (Vt[keep].T / sv[keep] ** 2) @ Vt[keep]
    cov = s2 * inv
    if not np.all(keep):
        null = np.any(np.abs(Vt[~keep]) > 1e-3, axis=0)
        cov[null, :] = np.nan
        cov[:, null] = np.nan
        cov[null, null] = np.inf
    return cov, 2 * k


def _lag1_autocorrelation(r: np.ndarray, starts: np.ndarray) -> float:
    """Lag-1 autocorrelation ρ of the residuals within segments (0 for fewer than 3 samples).

    Correlated residuals (model misfit, replicate scatter, slow sensor drift)
    carry less information than their count suggests; the covariance is
    inflated by the AR(1) factor (1 + ρ)/(1 − ρ) when ρ > 0, so standard
    errors stay honest. White noise gives ρ ≈ 0 and leaves them unchanged.
    """
    num = den = 0.0
    for i in range(len(starts) - 1):
        seg = r[int(starts[i]) : int(starts[i + 1])]
        if len(seg) < 3:
            continue
        seg = seg - seg.mean()
        num += float(np.dot(seg[1:], seg[:-1]))
        den += float(np.dot(seg, seg))
    if den <= 0:
        return 0.0
    return float(np.clip(num / den, 0.0, 0.99))


# ---------------------------------------------------------------------------- metrics/warnings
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


def _warnings(model, x, stderr, corr, target, space) -> list[str]:
    """At-bound, identifiability and correlation warnings.

    "At a bound" means within 0.1 % of the *search box* (the span the data make
    sense of: for c_v or f0 far narrower than the hard bounds) of a hard bound.
    """
    out = []
    for i, p in enumerate(model.param_specs):
        unit = p.unit_for(target)
        u = "" if unit == "-" else f" {unit}"
        if p.log:
            span = math.log10(space.box_hi[i]) - math.log10(space.box_lo[i])
            pos = math.log10(max(x[i], 1e-300))
            lo, hi = math.log10(p.lower), math.log10(p.upper)
        else:
            span, pos, lo, hi = space.box_hi[i] - space.box_lo[i], x[i], p.lower, p.upper
        if abs(pos - lo) <= 1e-3 * span and p.lower != 0.0:
            out.append(f"{p.name} = {x[i]:.4g}{u} is at its lower bound {p.lower:g}")
        elif abs(pos - lo) <= 1e-3 * span and x[i] > 0.0:
            out.append(f"{p.name} = {x[i]:.4g}{u} is at its lower bound 0")
        elif abs(pos - hi) <= 1e-3 * span:
            out.append(f"{p.name} = {x[i]:.4g}{u} is at its upper bound {p.upper:g}")
        se = stderr[i]
        if se is None or not math.isfinite(se):
            out.append(f"{p.name} is not identifiable from this data (no finite standard error)")
        elif se > max(abs(x[i]), 1e-300) and x[i] != 0.0:
            out.append(
                f"{p.name} is poorly identified: stderr {se:.3g} exceeds its value {x[i]:.3g}"
            )
    if corr is not None:
        names = model.names
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                if abs(corr[i, j]) > 0.95:
                    out.append(
                        f"{names[i]} and {names[j]} are strongly correlated (r = {corr[i, j]:+.3f})"
                    )
    return out


# ---------------------------------------------------------------------------- entry point
def fit(
    model: str | Model,
    logs,
    *,
    method: str = "pso+lsq",
    seed: int = 0,
    stages: bool = False,
    pso_particles: int | None = None,
    pso_iters: int = 100,
    pso_max_samples: int = 8000,
    lsq_max_nfev: int | None = None,
    start: Mapping[str, float] | None = None,
    progress: bool = False,
) -> FitResult:
    """Identify the parameters of ``model`` from ``logs``.

    Parameters
    ----------
    model : spec string or Model
    logs : list of :class:`aotfit.logs.Log`, or a prepared :class:`aotfit.data.FitData`
        Several logs are fitted jointly with shared parameters.
    method : "pso+lsq" | "pso" | "lsq"
    seed : seed of the PSO.
    stages : fit per-stage steady means of tribometer logs instead of the raw series.
    pso_particles : swarm size (default 10 + 5·k). pso_iters : iteration cap (the
        swarm also stops when the best cost improves by less than 1e-6 relative
        over 15 iterations).
    start : starting values for ``lsq`` (default: data-based guess).
    progress : show a progress bar (stderr).

    Returns
    -------
    FitResult
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise FitInputError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    model = parse_spec(model)
    data = logs if isinstance(logs, FitData) else prepare(list(logs), stages=stages)
    space = _Space(model, data)
    n_particles = pso_particles or 10 + 5 * model.k
    nfev = 0
    messages = []
    success = True
    if "pso" in method:
        x, n, iters_done = _pso(
            model, data, space, seed, n_particles, pso_iters, pso_max_samples, progress
        )
        nfev += n
        messages.append(f"PSO: {iters_done} iterations of {n_particles} particles")
    else:
        x = model.vector(dict(start)) if start else _guess(model, data)
    cov = None
    if "lsq" in method:
        max_nfev = lsq_max_nfev or 200 * (model.k + 1)
        if _pointwise(model) and data.n > 2 * pso_max_samples:
            # converge on the decimated samples first, then polish on all of them
            x, _, _, _, n = _lsq(
                model, data.decimate(pso_max_samples), space, x, max_nfev, covariance=False
            )
            nfev += n
        x, cov, ok, msg, n = _lsq(model, data, space, x, max_nfev)
        nfev += n
        success = ok
        messages.append(f"least squares: {msg}")
    pred = model.evaluate(x, data.series)
    if not np.all(np.isfinite(pred)):
        success = False
        messages.append("model prediction is not finite at the optimum")
    stderr = [None] * model.k
    corr = None
    rho = _lag1_autocorrelation(pred - data.y, data.series.starts)
    if cov is not None and rho > 0:
        cov = cov * (1 + rho) / (1 - rho)
    if cov is not None:
        with np.errstate(all="ignore"):
            d = np.sqrt(np.clip(np.diag(cov), 0, None))
            stderr = [float(s) if math.isfinite(s) else None for s in d]
            corr = cov / np.outer(d, d)
    unit_target = data.target
    params = {
        p.name: ParamValue(float(x[i]), stderr[i], p.unit_for(unit_target))
        for i, p in enumerate(model.param_specs)
    }
    warns = (
        _warnings(model, x, stderr, corr, unit_target, space)
        if "lsq" in method
        else _warnings(model, x, [0.0] * model.k, None, unit_target, space)
    )
    if not success:
        warns.insert(0, "the fit did not converge: " + "; ".join(messages))
    return FitResult(
        model=model.spec,
        method=method,
        seed=seed,
        success=success,
        message="; ".join(messages),
        params=params,
        covariance=cov,
        correlation=corr,
        metrics=metrics(data.y, pred, model.k, data.w),
        residuals=pred - data.y,
        warnings=tuple(warns),
        nfev=nfev,
        elapsed_s=time.perf_counter() - t0,
        target=data.target,
        mode=data.mode,
        logs=tuple(lg.describe() for lg in data.logs),
        constants={"v_eps": data.series.v_eps, "n_ref": data.series.n_ref, "v_star": V_STAR},
        options={
            "stages": stages,
            "pso_particles": n_particles,
            "pso_iters": pso_iters,
            "pso_max_samples": pso_max_samples,
            "residual_lag1_autocorrelation": rho,
        },
    )


def predict(result: FitResult | Mapping, data: FitData) -> np.ndarray:
    """Model prediction of a fit (a FitResult or its dict) on prepared data."""
    d = result.to_dict() if isinstance(result, FitResult) else result
    model = parse_spec(d["model"])
    return model.evaluate({k: v["value"] for k, v in d["params"].items()}, data.series)
