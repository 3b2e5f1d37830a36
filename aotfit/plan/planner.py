"""``plan(model, logs, field_speed)``: which new tribometer test would pin what the logs cannot.

1. Fit ``model`` to ``logs`` exactly as ``aotfit fit`` does (:func:`aotfit.identify.fit`,
   raw samples, the same seed), or take a given fit of them.
2. Flag every parameter that is unidentified or extrapolated at the field speed
   (:mod:`aotfit.plan.flags`).
3. Compute the Fisher information of the fitted model on the logs (I_now), the noise of
   a new test from the residuals (σ_w, ρ_w) and the information blocks of every stage
   the rig can run (:mod:`aotfit.plan.information`, :mod:`aotfit.plan.rig`).
4. For each flagged parameter, search the cheapest design that brings its expected
   relative standard error to the target (:mod:`aotfit.plan.search`).

The plan assumes the new log is fitted *together with* the logs it was planned on,
with the same model and shared parameters (its own friction level a nuisance).
``docs/plan.md`` has the formulas, the assumptions and a worked example.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from aotfit.data import FitData, prepare
from aotfit.errors import FitInputError
from aotfit.identify import FitResult, fit
from aotfit.identify.space import SearchSpace
from aotfit.models import parse_spec
from aotfit.plan import information as fi
from aotfit.plan.flags import at_bound, extrapolation
from aotfit.plan.result import Design, ParamPlan, Plan
from aotfit.plan.rig import MIN_SAMPLES_PER_STROKE, Rig, rig_of, speed_grid, stage_lengths
from aotfit.plan.search import Choice, choose, evaluate

#: the defaults of the search
TARGET = 0.2
MAX_STAGES = 4
MAX_STAGE_S = 600.0


def _check(name: str, value: float, low: float = 0.0) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= low:
        raise FitInputError(f"{name}: expected a finite number above {low:g}, got {value!r}")
    return value


def _blocks(model, x, rig: Rig, speeds, lengths, lower, upper, h, level_mask, rep_mask):
    """Stage blocks (per unit noise) of every (speed, length) pair, from the stage's steady
    means per direction; rep_* columns are zero."""
    x_new = np.where(rep_mask, 0.0, x)
    out = {}
    for i, v in enumerate(speeds):
        for j, T in enumerate(lengths):
            series = rig.stage_series(v, T)
            if series is None:  # no sample on the plateau: no information
                out[(i, j)] = fi.StageBlocks(np.zeros((len(x), len(x))), np.zeros(len(x)), 0.0)
                continue
            J = fi.jacobian(model, x_new, series, h, lower, upper)
            J[:, rep_mask] = 0.0
            g = J[:, level_mask] @ x_new[level_mask]
            out[(i, j)] = fi.stage_mean_blocks(J, g, np.sign(series.v))
    return out


def level_bias(cand, choice: Choice, blocks, gram_now, scatter, x, j) -> float:
    """Relative bias of θ_j from a new-specimen level shift of one ``scatter`` when the fit
    does *not* give the new log its own level (a model without ``replicate``).

    Linear least squares with the fit's own weights (every sample alike): a shift s·g
    the model lacks moves θ̂ by (J_oldᵀW²J_old + A)⁻¹ · b·s, with ``gram_now`` =
    J_oldᵀW²J_old and A, b the design's summed stage blocks.
    """
    i_speed = [cand.speeds.index(v) for v in choice.speeds]
    i_len = cand.lengths.index(choice.stage_s)
    A = sum(blocks[(i, i_len)].A for i in i_speed)
    b = sum(blocks[(i, i_len)].b for i in i_speed)
    scale = np.where(x != 0, np.abs(x), 1.0)
    M = (gram_now + A) * scale[:, None] * scale[None, :]
    try:
        shift = np.linalg.solve(M, scale * b * scatter) * scale
    except np.linalg.LinAlgError:
        return float("inf")
    return float(abs(shift[j]) / abs(x[j]))


def _design(
    choice: Choice,
    x_j: float,
    field_speed: float,
    rig: Rig,
    bias: float,
    target: float,
    spec: str,
) -> Design:
    notes = []
    long = [v for v in choice.speeds if rig.stroke_at(v) > rig.stroke * (1 + 1e-9)]
    if long:
        notes.append(
            "stroke lengthened to "
            + ", ".join(f"{1e3 * rig.stroke_at(v):.3g} mm at {1e3 * v:g} mm/s" for v in long)
            + f" so that a stroke lasts {MIN_SAMPLES_PER_STROKE:g} samples at {rig.rate:.3g} Hz"
            " (or keep the stroke and sample that much faster)"
        )
    top = max(choice.speeds)
    if top < field_speed * (1 - 1e-9):
        notes.append(
            f"the test stops at {1e3 * top:g} mm/s: the field speed {1e3 * field_speed:g} mm/s "
            "is still an extrapolation of the fitted law"
        )
    if bias > choice.rel_expected and bias > 0.5 * target:
        notes.append(
            f"fit the new log with these logs and the replicate term ({spec}+replicate): "
            f"sharing one level, the new specimen's level scatter alone moves it by {bias:.2g} "
            f"relative, against the target {target:g}"
        )
    return Design(
        speeds=choice.speeds,
        strokes=tuple(rig.stroke_at(v) for v in choice.speeds),
        stage_s=choice.stage_s,
        rel_stderr_expected=choice.rel_expected,
        stderr_expected=choice.rel_expected * abs(x_j),
        covers_field_speed=top >= field_speed * (1 - 1e-9),
        rel_bias_unfitted_level=bias,
        notes=tuple(notes),
    )


@dataclass(frozen=True)
class _Context:
    """What every parameter's plan is made from (one fit, one rig, one design table)."""

    model: Any
    x: np.ndarray
    space: SearchSpace
    cand: Any
    blocks: dict
    info_now: np.ndarray
    noise: fi.Noise
    rig: Rig
    field_speed: float
    max_speed: float


def _why(ctx: _Context, i: int, pv, shares, v_max, target) -> tuple[list[str], bool]:
    """Why parameter ``i`` is flagged (empty: it is not) and whether it is unidentified."""
    x, space = ctx.x, ctx.space
    se = pv.stderr
    rel = se / abs(x[i]) if se is not None and x[i] != 0 else None
    why = []
    if rel is None or not math.isfinite(rel):
        why.append("no finite relative standard error" + (" (value 0)" if x[i] == 0 else ""))
    elif rel > target:
        why.append(f"relative standard error {rel:.3g} is above the target {target:g}")
    bound = at_bound(space, x, i)
    if bound:
        b = space.lower[i] if bound == "lower" else space.upper[i]
        why.append(f"at its {bound} bound {b:g} {pv.unit}".rstrip())
    unidentified = bool(why)
    name = ctx.model.names[i]
    if name in shares:
        why.append(
            f"extrapolated: its term is {100 * abs(shares[name]):.3g} % of the friction at "
            f"{1e3 * ctx.field_speed:g} mm/s, the logs stop at {1e3 * v_max:.3g} mm/s"
        )
    return why, unidentified


def _param_plan(ctx: _Context, i, pv, shares, v_max, target, max_stages, max_stage_s):
    """The :class:`ParamPlan` of parameter ``i``, or None when it is not flagged."""
    x, name = ctx.x, ctx.model.names[i]
    why, unidentified = _why(ctx, i, pv, shares, v_max, target)
    if not why:
        return None
    extrap = name in shares
    reach = min(ctx.field_speed, ctx.max_speed)
    plan_i, reason = None, None
    if ctx.space.lower[i] == 0 and at_bound(ctx.space, x, i) == "lower" and x[i] != 0:
        why.append(
            f"the logs cannot tell {name} from 0: the test is sized to the fitted "
            f"{x[i]:.4g} {pv.unit}; a smaller true value needs a longer one"
        )
    if x[i] == 0:
        reason = (
            f"{name} was fitted at 0: a relative standard error is not defined, and a test "
            "cannot be sized to a relative target"
        )
    else:
        choice = choose(ctx.cand, i, target, reach if extrap else None)
        if choice.speeds is None:
            reach_txt = f", reaching {1e3 * reach:g} mm/s," if extrap else ""
            reason = (
                f"no test of at most {max_stages} stages of at most {max_stage_s:g} s at "
                f"speeds up to {1e3 * ctx.max_speed:g} mm/s{reach_txt} brings it to "
                f"{target:g}: the best reaches {choice.best_rel:.3g}"
            )
        else:
            nz = ctx.noise
            gram_now = ctx.info_now * (nz.sigma**2 * (1 + nz.lag1) / (1 - nz.lag1))
            bias = level_bias(ctx.cand, choice, ctx.blocks, gram_now, nz.level_scatter, x, i)
            plan_i = _design(choice, x[i], ctx.field_speed, ctx.rig, bias, target, ctx.model.spec)
    se = pv.stderr
    return ParamPlan(
        name=name,
        unit=pv.unit,
        value=float(x[i]),
        stderr_now=se,
        rel_stderr_now=se / abs(x[i]) if se is not None and x[i] != 0 else None,
        unidentified=unidentified,
        extrapolated=extrap,
        why=tuple(why),
        plan=plan_i,
        reason=reason,
        share_at_field=shares.get(name),
    )


def plan(
    model: str,
    logs,
    field_speed: float,
    *,
    target: float = TARGET,
    max_speed: float | None = None,
    max_stages: int = MAX_STAGES,
    max_stage_s: float = MAX_STAGE_S,
    seed: int = 0,
    result: FitResult | None = None,
    fit_options: Mapping | None = None,
) -> Plan:
    """Plan the tribometer test that would pin the parameters these logs cannot.

    Parameters
    ----------
    model : model spec, e.g. ``"stribeck+viscous"``.
    logs : list of :class:`aotfit.logs.Log` (raw samples; tribometer or shaker logs).
    field_speed : the wall's sliding speed the answer is wanted at [m/s].
    target : relative standard error σ_θ/|θ| a parameter must reach [-].
    max_speed : the rig's top sliding speed [m/s] (default: ``field_speed``).
    max_stages : most stages of the new test. max_stage_s : longest stage [s].
    seed : seed of the fit (as ``aotfit fit --seed``).
    result : a fit of ``model`` to ``logs`` already made (skips the fit).
    fit_options : further keyword arguments of :func:`aotfit.identify.fit`.

    Returns
    -------
    Plan
        One :class:`ParamPlan` per flagged parameter: its relative standard error now,
        the cheapest design (speeds [m/s], stage length [s]) that brings it to
        ``target`` and the expected relative standard error, or None with a reason.

    Notes
    -----
    Expected covariance after a design d: (I_now + I_new(d))⁻¹, I_now = JᵀW²J/(s²·f)
    the information of the logs at the fit's noise s and AR(1) factor f = (1+ρ)/(1−ρ),
    I_new(d) the information of d's samples at the within-log noise σ_w, ρ_w with the
    new log's friction level profiled out (:mod:`aotfit.plan.information`).
    """
    t0 = time.perf_counter()
    field_speed = _check("field speed", field_speed)
    target = _check("target", target)
    max_speed = field_speed if max_speed is None else _check("max speed", max_speed)
    max_stage_s = _check("max stage length", max_stage_s)
    if int(max_stages) != max_stages or not 1 <= int(max_stages) <= 6:
        raise FitInputError(f"max stages: expected a whole number from 1 to 6, got {max_stages!r}")
    data = logs if isinstance(logs, FitData) else prepare(list(logs))
    if data.mode != "raw":
        raise FitInputError("aotfit plan needs raw tribometer or shaker logs (no curve logs)")
    if result is None:
        result = fit(model, data, seed=seed, **dict(fit_options or {}))
    m = parse_spec(result.model).bound(data.n_logs)
    if parse_spec(model).spec != parse_spec(result.model).spec:
        raise FitInputError(f"the given fit is of {result.model}, not of {model}")
    space = SearchSpace(m, data)
    x = m.vector(result.values)
    k = m.k
    span = space.box_hi - space.box_lo
    h = fi.steps(x, space.lower, space.upper, span)
    J = fi.jacobian(m, x, data.series, h, space.lower, space.upper)
    r = np.asarray(result.residuals, dtype=float)
    lag1 = float(result.options.get("residual_lag1_autocorrelation", 0.0))
    info_now, sigma = fi.current_information(J, r, data.w, k, lag1)
    level_mask = fi.level_columns(m)
    rep_mask = np.array([n.startswith("rep_") for n in m.names], dtype=bool)
    g = J[:, level_mask] @ x[level_mask]
    sigma_w, lag1_w, scatter = fi.within_noise(
        J, g, r, data.w, data.series.group, data.series.starts
    )
    n = len(r)
    noise = fi.Noise(sigma, lag1, sigma_w, lag1_w, n, n * (1 - lag1) / (1 + lag1), scatter)

    rig = rig_of(data)
    const = result.constants
    v_min, v_max = const.get("v_min"), const.get("v_max")
    speeds = speed_grid(v_min or 1e-4, max_speed)
    lengths = stage_lengths(rig, max_stage_s)
    if not lengths:
        raise FitInputError(
            f"max stage length {max_stage_s:g} s is shorter than the logs' stages "
            f"({rig.stage_s:g} s)"
        )
    blocks = _blocks(m, x, rig, speeds, lengths, space.lower, space.upper, h, level_mask, rep_mask)
    scale = np.where(x != 0, np.abs(x), np.where(span > 0, span, 1.0))
    noise_var = sigma_w**2 * noise.factor_within
    cand = evaluate(blocks, speeds, lengths, info_now, noise_var, x, scale, int(max_stages))
    shares = extrapolation(m, x, field_speed, v_max, rig.normal, rig.v_eps, rig.n_ref)
    ctx = _Context(m, x, space, cand, blocks, info_now, noise, rig, field_speed, max_speed)
    out = []
    for i, name in enumerate(m.names):
        if not rep_mask[i]:
            entry = _param_plan(
                ctx, i, result.params[name], shares, v_max, target, max_stages, max_stage_s
            )
            if entry is not None:
                out.append(entry)
    notes = []
    if not result.success:
        notes.append("the fit did not converge: " + result.message)
    if not level_mask.any():
        notes.append(
            f"{m.level.name} has no level coefficient: the new log's level is not a nuisance"
        )
    return Plan(
        model=m.spec,
        field_speed=field_speed,
        target=target,
        max_speed=max_speed,
        params=tuple(out),
        noise=noise.to_dict() | {"unit": "-" if data.target == "coefficient" else "N"},
        rig=rig.to_dict(),
        search={
            "speeds_mm_s": [float(f"{1e3 * v:.6g}") for v in speeds],
            "stage_s": list(lengths),
            "max_stages": int(max_stages),
            "designs": cand.n_designs,
            "fitted_with": "these logs and the new log together, shared parameters, the new "
            "log's friction level its own (the model + replicate)",
        },
        fitted_range=(v_min, v_max),
        fit={
            "seed": result.seed,
            "method": result.method,
            "success": result.success,
            "rmse": result.metrics.get("rmse"),
            "n": result.metrics.get("n"),
            "elapsed_s": result.elapsed_s,
            "warnings": list(result.warnings),
        },
        logs=tuple(lg.path for lg in data.logs),
        elapsed_s=time.perf_counter() - t0,
        notes=tuple(notes),
    )
