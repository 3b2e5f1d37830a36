"""``fit(model, logs)``: particle-swarm global search, local refinements, one polished optimum.

Method ``pso+lsq`` (the default), in rounds:

1. the swarm (:mod:`aotfit.identify.swarm`) searches the unit cube of the search
   box on a *coarse* view of the data: every m-th sample of a pointwise model,
   8 contiguous windows for a model with a state (thinning would break it), at
   most ``pso_max_samples`` (4× that for windows) samples in all;
2. least squares refine, on the swarm's view, from up to ``n_local``
   *distinct* personal bests of the particles (at least 0.15 apart in the unit
   cube), and in the first round also from a data-based guess and from the
   caller's ``start`` (a parent model's optimum, say); ``n_local=1`` refines the
   swarm's best alone (and ``start``), without restarts;
3. the round is accepted when at least two refinements **agree**: they reach
   the best rmse within 0.1 %. Otherwise another round runs with a fresh swarm
   (seed + 7919·round), up to ``max_rounds``; the refinements of every round
   count together.

The best refinement is refined once more on a finer view made the same way
(at most ``lsq_max_samples`` samples, 4× for windows), then polished on all
samples, and the covariance comes from that optimum. ``FitResult.restarts``
is the number of refinements run and ``FitResult.agree`` how many reached the
best rmse; a fit whose optimum no second refinement confirmed carries a warning.
``pso`` alone returns the swarm's best; ``lsq`` alone refines from ``start``
(or the guess). Failing to converge is reported in the result, never raised.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Mapping

import numpy as np

from aotfit.data import FitData, prepare
from aotfit.errors import FitInputError
from aotfit.identify.checks import (
    at_bounds,
    parameter_warnings,
    provenance_warnings,
    sign_summary,
)
from aotfit.identify.refine import Refined, lag1_autocorrelation, refine
from aotfit.identify.result import FitResult, ParamValue, metrics
from aotfit.identify.space import SearchSpace
from aotfit.identify.swarm import distinct_bests, run_swarm
from aotfit.models import Model, parse_spec
from aotfit.models.ratestate import LAWS

METHODS = ("pso+lsq", "pso", "lsq")
#: two refinements agree when their rmse are within this relative tolerance
AGREE_RTOL = 1e-3
#: seed step between the swarms of successive rounds
ROUND_SEED_STEP = 7919


def pointwise(model: Model) -> bool:
    """Static and stateless: the prediction at a sample depends on that sample alone."""
    return model.is_static and not any(model.has(n) for n in LAWS)


def fitted_speed_range(data: FitData) -> dict[str, float]:
    """The sliding speeds the fit saw [m/s]: ``v_min`` and ``v_max``.

    ``v_max`` is the 99.5th percentile of |v| (a noise spike is no speed the data
    vouch for), ``v_min`` the 5th percentile of |v| over the samples faster than the
    velocity resolution ``v_eps`` (a reversal passes through zero; the slowest stage
    or the slow part of a stroke is what was measured). ``aotsim`` compares them with
    the wall's sliding speeds to flag extrapolated terms (:mod:`aotsim.field.flags`).
    """
    speed = np.abs(data.series.v)
    if speed.size == 0:
        return {}
    moving = speed[speed > data.series.v_eps]
    v_min = float(np.quantile(moving, 0.05)) if moving.size else 0.0
    return {"v_min": v_min, "v_max": float(np.quantile(speed, 0.995))}


def coarse_view(model: Model, data: FitData, max_samples: int) -> FitData:
    """At most ``max_samples`` samples (4× for a model with a state) that keep the
    model's evaluation honest: every m-th sample of a pointwise model, 8
    contiguous windows otherwise (see the module docstring)."""
    return data.decimate(max_samples) if pointwise(model) else data.windows(4 * max_samples)


def guess(space: SearchSpace, data: FitData) -> np.ndarray:
    """A data-based start: the defaults, with the friction level from the data."""
    values = space.defaults()
    normal = np.abs(data.series.normal)
    if data.series.per_normal:  # coefficients already
        normal = np.ones_like(normal)
    ok = normal > 0
    mu = float(np.median(np.abs(data.y[ok]) / normal[ok])) if np.any(ok) else 0.3
    x = space.vector(values)
    for name, factor in (("mu_c", 1.0), ("mu_s", 1.2)):
        if name in space.names:
            i = space.names.index(name)
            x[i] = float(np.clip(factor * mu, space.lower[i], space.upper[i]))
    return x


def _progress_bar(total, desc):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="it", leave=False)


def _agreeing(results: list[Refined]) -> tuple[Refined, int]:
    finite = [r for r in results if math.isfinite(r.sse)]
    if not finite:
        return results[0], 0
    best = min(finite, key=lambda r: r.sse)
    tol = (1.0 + AGREE_RTOL) ** 2
    return best, sum(1 for r in finite if r.sse <= best.sse * tol + 1e-300)


def _global_search(model, data, space, seed, opts, start, progress):
    """Rounds of swarm + distinct local refinements; the best start for the polish."""
    swarm_data = coarse_view(model, data, opts["pso_max_samples"])
    coarse = coarse_view(model, data, opts["lsq_max_samples"])
    n_particles = opts["pso_particles"]

    def cost(U):
        return model.sse_batch(space.from_unit(U), swarm_data.series, swarm_data.y, swarm_data.w)

    results: list[Refined] = []
    nfev = 0
    iters_done = []
    best, agree = None, 0
    for rnd in range(opts["max_rounds"]):
        bar = _progress_bar(opts["pso_iters"], f"PSO {model.spec}") if progress else None
        init = None if start is None or rnd else space.to_unit(start)[None, :]
        sw = run_swarm(
            cost,
            space.k,
            seed=seed + ROUND_SEED_STEP * rnd,
            n_particles=n_particles,
            iters=opts["pso_iters"],
            init=init,
            on_iteration=bar.update if bar is not None else None,
        )
        if bar is not None:
            bar.close()
        nfev += sw.nfev
        iters_done.append(sw.iterations)
        if opts["method"] == "pso":
            x = space.from_unit(sw.best)
            return x, nfev, iters_done, 0, 0, None
        starts = [
            space.from_unit(sw.pbest[i])
            for i in distinct_bests(sw.pbest, sw.pbest_cost, opts["n_local"])
        ]
        if rnd == 0:
            if opts["n_local"] > 1:
                starts.append(guess(space, data))
            if start is not None:
                starts.append(space.clip(start))
        for x0 in starts:
            r = refine(model, swarm_data, space, x0, opts["coarse_nfev"], covariance=False)
            nfev += r.nfev
            results.append(r)
        best, agree = _agreeing(results)
        if agree >= 2:
            break
    # the agreed optimum, refined once on the finer view before the polish on all samples
    fine = refine(model, coarse, space, best.x, opts["coarse_nfev"], covariance=False)
    nfev += fine.nfev
    return fine.x, nfev, iters_done, len(results), agree, coarse


def _replicate_params(model, x, cov, stderr, target) -> dict[str, ParamValue]:
    """The derived last deviation rep_G = −Σ rep_g, with its standard error."""
    idx = [i for i, n in enumerate(model.names) if n.startswith("rep_")]
    if not idx:
        return {}
    value = -float(np.sum(x[idx]))
    se = None
    if cov is not None:
        with np.errstate(invalid="ignore"):
            var = float(np.sum(cov[np.ix_(idx, idx)]))
        se = math.sqrt(var) if math.isfinite(var) and var >= 0 else None
    return {f"rep_{model.n_groups}": ParamValue(value, se, "-", vary=False)}


def unused_warnings(data: FitData) -> list[str]:
    """One sentence per log that carries columns this fit does not use (none dropped
    without a word; :func:`aotfit.data.unused_columns`)."""
    out = []
    for lg, unused in zip(data.logs, data.unused):
        if unused:
            listed = "; ".join(f"{name} ({why})" for name, why in unused.items())
            out.append(f"{lg.path}: column{'s' * (len(unused) > 1)} read but not used: {listed}")
    return out


def fit(
    model: str | Model,
    logs,
    *,
    method: str = "pso+lsq",
    seed: int = 0,
    stages: bool = False,
    pso_particles: int | None = None,
    pso_iters: int = 100,
    pso_max_samples: int = 2000,
    lsq_max_samples: int = 8000,
    lsq_max_nfev: int | None = None,
    start: Mapping[str, float] | None = None,
    max_rounds: int = 3,
    n_local: int = 3,
    progress: bool = False,
    bounds: Mapping[str, tuple[float, float]] | None = None,
) -> FitResult:
    """Identify the parameters of ``model`` from ``logs``.

    Parameters
    ----------
    model : spec string or Model
    logs : list of :class:`aotfit.logs.Log`, or a prepared :class:`aotfit.data.FitData`
        Several logs are fitted jointly with shared parameters (and one level
        deviation each with the ``replicate`` term).
    method : "pso+lsq" | "pso" | "lsq"
    seed : seed of the first swarm (later rounds use seed + 7919·round).
    stages : fit per-stage steady means of tribometer logs instead of the raw series.
    pso_particles : swarm size (default 10 + 5·k). pso_iters : iteration cap (the
        swarm also stops when the best cost improves by less than 1e-6 relative
        over 15 iterations).
    start : a known good point (a parent model's optimum): the first swarm's first
        particle and a refinement start; for ``lsq`` the only start.
    pso_max_samples, lsq_max_samples : sample budgets of the swarm and of the
        refinements before the polish on all samples (see the module docstring).
    max_rounds, n_local : the restart budget (see the module docstring).
    progress : show a progress bar (stderr).
    bounds : user bounds, name -> (lower, upper) in the fit's units, replacing the
        terms' own (:mod:`aotfit.identify.bounds`); a Model may carry them already
        (:meth:`aotfit.models.Model.with_bounds`).

    Returns
    -------
    FitResult
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise FitInputError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    data = logs if isinstance(logs, FitData) else prepare(list(logs), stages=stages)
    model = parse_spec(model).bound(data.n_logs).with_bounds(bounds)
    space = SearchSpace(model, data)
    n_particles = pso_particles or 10 + 5 * model.k
    max_nfev = lsq_max_nfev or 200 * (model.k + 1)
    start_x = space.vector(dict(start)) if start else None
    nfev, restarts, agree, rounds = 0, 1, 1, 0
    messages = []
    success = True
    with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
        warnings.simplefilter("always")
        if "pso" in method:
            opts = dict(
                method=method,
                pso_particles=n_particles,
                pso_iters=pso_iters,
                pso_max_samples=pso_max_samples,
                lsq_max_samples=lsq_max_samples,
                max_rounds=max(1, max_rounds),
                n_local=max(1, n_local),
                coarse_nfev=max_nfev,
            )
            x, n, iters_done, restarts, agree, coarse = _global_search(
                model, data, space, seed, opts, start_x, progress
            )
            nfev += n
            rounds = len(iters_done)
            messages.append(
                f"PSO: {rounds} round{'s' * (rounds > 1)} of {n_particles} particles "
                f"({'+'.join(map(str, iters_done))} iterations)"
            )
            if restarts:
                messages.append(f"{agree} of {restarts} local refinements agree")
        else:
            x = start_x if start_x is not None else guess(space, data)
        cov = None
        if "lsq" in method:
            r = refine(model, data, space, x, max_nfev)
            x, cov = r.x, r.covariance
            nfev += r.nfev
            success = r.success
            messages.append(f"least squares: {r.message}")
        pred = model.evaluate(x, data.series)
    numerical = sorted({f"numerical: {w.message}" for w in caught})
    if not np.all(np.isfinite(pred)):
        success = False
        messages.append("model prediction is not finite at the optimum")
    stderr: list[float | None] = [None] * model.k
    corr = None
    rho = lag1_autocorrelation(pred - data.y, data.series.starts)
    if cov is not None and rho > 0:
        cov = cov * (1 + rho) / (1 - rho)
    if cov is not None:
        with np.errstate(all="ignore"):
            d = np.sqrt(np.clip(np.diag(cov), 0, None))
            stderr = [float(s) if math.isfinite(s) else None for s in d]
            corr = cov / np.outer(d, d)
    target = data.target
    params = {
        p.name: ParamValue(float(x[i]), stderr[i], p.unit_for(target))
        for i, p in enumerate(model.param_specs)
    }
    params.update(_replicate_params(model, x, cov, stderr, target))
    checked = stderr if "lsq" in method else [0.0] * model.k
    warns = provenance_warnings(data.logs, target) + unused_warnings(data)
    warns += parameter_warnings(space, x, checked, corr if "lsq" in method else None, target)
    if method == "pso+lsq" and agree < 2:
        warns.append(
            f"the global search did not confirm its optimum: {agree} of {restarts} local "
            "refinements reached the best rmse after the last round; it may be a local "
            "optimum (try other --seed values)"
        )
    warns += numerical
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
        target=target,
        mode=data.mode,
        logs=tuple(
            {**lg.describe(), "unused_columns": dict(unused)}
            for lg, unused in zip(data.logs, data.unused or ({},) * data.n_logs)
        ),
        constants={
            "v_eps": data.series.v_eps,
            "n_ref": data.series.n_ref,
            "v_star": data.series.v_star,
            "stiffness": data.series.stiffness,
            **fitted_speed_range(data),
        },
        options={
            "stages": stages,
            "pso_particles": n_particles,
            "pso_iters": pso_iters,
            "pso_max_samples": pso_max_samples,
            "lsq_max_samples": lsq_max_samples,
            "max_rounds": max_rounds,
            "n_local": n_local,
            "rounds": rounds,
            "residual_lag1_autocorrelation": rho,
            "bounds": {k: list(v) for k, v in model.user_bounds.items()},
        },
        restarts=restarts,
        agree=agree,
        sign=sign_summary(data.logs),
        at_bound=tuple(at_bounds(space, x, target)),
    )


def predict(result: FitResult | Mapping, data: FitData) -> np.ndarray:
    """Model prediction of a fit (a FitResult or its dict) on prepared data."""
    d = result.to_dict() if isinstance(result, FitResult) else result
    model = parse_spec(d["model"]).bound(data.n_logs)
    values = {k: v["value"] for k, v in d["params"].items() if v.get("vary", True)}
    return model.evaluate(values, data.series)
