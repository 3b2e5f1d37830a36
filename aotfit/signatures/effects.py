"""How each missing effect would show in the residual of a base fit: one statistic and one
sentence per candidate term (:data:`SIGNATURES`), and a generic one for user terms."""

from __future__ import annotations

from typing import Callable

import numpy as np

from aotfit.data import FitData
from aotfit.signatures.features import Features, Region, Signature, _q, _speed_text, _time_text


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    if a.size < 3 or np.std(a) == 0 or np.std(b) == 0:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def _bands(f: Features) -> list[np.ndarray]:
    """Speed groups: the stages of a tribometer, else five speed quantile bands."""
    if f.has_stages:
        order = sorted(f.stage_speed().items(), key=lambda kv: kv[1])
        return [f.stage == st for st, _ in order]
    edges = np.unique(np.quantile(f.speed, np.linspace(0, 1, 6)))
    idx = np.clip(np.searchsorted(edges, f.speed, side="right") - 1, 0, len(edges) - 2)
    return [idx == i for i in range(len(edges) - 1)]


def _steady_mask(f: Features) -> np.ndarray:
    """Samples away from reversals (the plateau of each stroke)."""
    if f.steady or f.one_direction or f.n_reversals <= 2:
        return np.ones_like(f.v, dtype=bool)
    m = f.tsr >= 0.2 * f.half_period
    return m if np.count_nonzero(m) > 10 else np.ones_like(f.v, dtype=bool)


def sig_speed_falling(f, e, pred, level):
    g = e * f.sgn
    m = _steady_mask(f)
    bands = [b & m for b in _bands(f) if np.count_nonzero(b & m) > 2]
    if len(bands) < 2:
        return 0.0, "too few speeds to see a speed dependence"
    sp = np.array([np.median(f.speed[b]) for b in bands])
    gm = np.array([np.mean(g[b]) for b in bands])
    # a band of samples at rest has median speed 0: floor at the velocity resolution
    r = _corr(np.log(np.maximum(sp, f.data.series.v_eps)), gm)
    lev = float(np.mean(np.abs(level))) or 1.0
    u = f.unit
    text = (
        f"the friction the model misses falls with speed: {_q(gm[0], u)} "
        f"({100 * gm[0] / lev:+.1f} % of the level) at {_speed_text(sp[0])}, "
        f"{_q(gm[-1], u)} at {_speed_text(sp[-1])} (correlation with log speed {r:+.2f})"
    )
    return max(0.0, -r), text


def sig_viscous(f, e, pred, level):
    g = e * f.sgn
    m = _steady_mask(f)
    bands = [b & m for b in _bands(f) if np.count_nonzero(b & m) > 2]
    sp = np.array([np.median(f.speed[b]) for b in bands])
    gm = np.array([np.mean(g[b]) for b in bands])
    if len(bands) < 2:
        return 0.0, "too few speeds to see a linear speed dependence"
    A = np.vstack([sp, np.ones_like(sp)]).T
    slope, icpt = np.linalg.lstsq(A, gm, rcond=None)[0]
    r = _corr(sp, gm)
    top = np.argmax(sp)
    # speed above which the residual is positive and rising
    nonpos = np.flatnonzero(gm[np.argsort(sp)] <= 0)
    first = int(nonpos[-1]) + 1 if nonpos.size else 0
    onset = (
        f" above {_speed_text(np.sort(sp)[first])}" if slope > 0 and 0 < first < len(sp) - 1 else ""
    )
    u = f.unit
    text = (
        f"the residual rises linearly with |v|{onset}: {slope * 1e-3:+.3g} {u} per mm/s "
        f"(linear correlation {r:+.2f}), reaching {_q(gm[top], u)} at {_speed_text(sp[top])}"
    )
    return max(0.0, r), text


def _even_part(f, e):
    fwd, bwd = f.v > 0, f.v < 0
    if not np.any(fwd) or not np.any(bwd):
        return None
    return float(np.mean(e[fwd])), float(np.mean(e[bwd]))


def sig_asymmetry(f, e, pred, level):
    eb = _even_part(f, e)
    if eb is None:
        return 0.0, "the data slide in one direction only"
    ef, ebk = eb
    lev = np.abs(level)
    same = ef * ebk > 0
    m = _steady_mask(f)
    r = _corr(lev[m], e[m] * np.sign(ef + ebk)) if same else 0.0
    mean_lev = float(np.mean(lev)) or 1.0
    u = f.unit
    shift = 0.5 * (ef + ebk)
    text = (
        f"the residual keeps its sign when the sliding direction reverses: {_q(ef, u)} "
        f"forward, {_q(ebk, u)} backward, a direction-dependent level of "
        f"{100 * shift / mean_lev:+.1f} % that scales with the level (r = {r:+.2f})"
    )
    strength = min(1.0, abs(shift) / (np.std(e) or 1.0)) if same else 0.0
    return strength, text


def sig_offset(f, e, pred, level):
    eb = _even_part(f, e)
    if eb is None:
        return 0.0, "the data slide in one direction only"
    ef, ebk = eb
    shift = 0.5 * (ef + ebk)
    spread = float(np.std([np.mean(e[b]) for b in _bands(f) if np.any(b)]))
    u = f.unit
    text = (
        f"a constant shift of the residual in both directions: {_q(ef, u)} forward, "
        f"{_q(ebk, u)} backward (spread over speeds {spread:.3g} {u})"
    ).replace(" )", ")")
    strength = min(1.0, abs(shift) / (np.std(e) or 1.0)) if ef * ebk > 0 else 0.0
    return strength, text


def sig_drift(f, e, pred, level):
    """Within-stage trend of g against time: drift and speed ascend together on a
    velocity-stepped test, so only the slope *inside* each stage separates them."""
    g = e * f.sgn
    m = _steady_mask(f)
    groups = []
    for li in np.unique(f.log_index):
        in_log = f.log_index == li
        if f.has_stages:
            groups += [in_log & (f.stage == st) for st in np.unique(f.stage[in_log])]
        else:
            tl = f.t[in_log]
            edges = np.linspace(tl.min(), tl.max(), 11)
            idx = np.clip(np.searchsorted(edges, f.t, side="right") - 1, 0, 9)
            groups += [in_log & (idx == i) for i in range(10)]
    dts, dgs, slopes = [], [], []
    for gr in groups:
        s = gr & m
        if np.count_nonzero(s) < 5:
            continue
        dt = f.t[s] - f.t[s].mean()
        dg = g[s] - g[s].mean()
        if np.dot(dt, dt) <= 0:
            continue
        dts.append(dt)
        dgs.append(dg)
        slopes.append(float(np.dot(dt, dg) / np.dot(dt, dt)))
    if not slopes:
        return 0.0, "no time structure to test"
    dt, dg = np.concatenate(dts), np.concatenate(dgs)
    pooled = float(np.dot(dt, dg) / np.dot(dt, dt))
    r = _corr(dt, dg)
    agree = int(np.sum(np.sign(slopes) == np.sign(pooled)))
    where_ = "velocity stage" if f.has_stages else "tenth of the test"
    u = f.unit
    text = (
        f"within each {where_} the residual {'rises' if pooled > 0 else 'falls'} with "
        f"test time by {abs(pooled) * 60:.3g} {u} per minute (same sign in {agree} of "
        f"{len(slopes)}; within-{where_.split()[-1]} correlation {r:+.2f})"
    ).replace(" per", " per")
    return abs(r) * agree / len(slopes), text


def _window_share(f, e, mask, what):
    r2 = e**2
    total = float(r2.sum()) or 1.0
    share = float(r2[mask].sum()) / total
    frac = float(np.count_nonzero(mask)) / len(e)
    lift = share / frac if frac > 0 else 0.0
    return (
        share,
        frac,
        lift,
        (
            f"{100 * share:.0f} % of the squared error is in {what} "
            f"({100 * frac:.0f} % of the samples)"
        ),
    )


def sig_presliding(f, e, pred, level):
    if f.steady or f.one_direction or f.n_reversals <= 2:
        return 0.0, "no reversals in the data"
    tau = 0.1 * f.half_period
    share, frac, lift, text = _window_share(
        f, e, f.tsr < tau, f"the first {_time_text(tau)} after each reversal"
    )
    return min(1.0, max(0.0, (lift - 1.0) / 4.0)), text


def sig_transients(f, e, pred, level):
    if f.steady:
        return 0.0, "steady data show no transients"
    if f.has_stages:
        t0 = np.zeros_like(f.t)
        for st in np.unique(f.stage):
            m = f.stage == st
            t0[m] = f.t[m] - f.t[m].min()
        dur = float(np.median([np.ptp(f.t[f.stage == st]) for st in np.unique(f.stage)]))
        tau = 0.1 * dur
        share, frac, lift, text = _window_share(
            f, e, t0 < tau, f"the first {_time_text(tau)} after each velocity step"
        )
    elif (f.one_direction or f.n_reversals <= 2) and f.n_steps > 0:  # steps, no reversal
        tau = 0.2 * float(np.ptp(f.t)) / (f.n_steps + 1)
        share, frac, lift, text = _window_share(
            f, e, f.tss < tau, f"the first {_time_text(tau)} after each velocity step"
        )
    elif f.one_direction or f.n_reversals <= 2:
        return 0.0, "no velocity step and no reversal in the data"
    else:
        tau = 0.2 * f.half_period
        share, frac, lift, text = _window_share(
            f, e, f.tsr < tau, f"the first {_time_text(tau)} after each reversal"
        )
    return min(1.0, max(0.0, (lift - 1.0) / 4.0)), text


def sig_load(f, e, pred, level):
    groups = f.load_groups()
    ug = np.unique(groups)
    if ug.size < 2:
        return 0.0, "the normal load does not vary"
    lev = np.abs(level)
    g = e * f.sgn
    loads, rel = [], []
    for q in ug:
        m = groups == q
        loads.append(float(np.median(f.normal[m])))
        rel.append(float(np.mean(g[m]) / max(np.mean(lev[m]), 1e-12)))
    loads, rel = np.array(loads), np.array(rel)
    o = np.argsort(loads)
    loads, rel = loads[o], rel[o]
    slope = (
        float(np.polyfit(np.log(loads), np.log1p(np.clip(rel, -0.9, None)), 1)[0])
        if loads.size >= 2
        else 0.0
    )
    r = _corr(np.log(loads), rel)
    text = (
        f"the friction coefficient the model misses changes with the normal load: "
        f"{100 * rel[0]:+.1f} % at {loads[0]:.3g} N, {100 * rel[-1]:+.1f} % at "
        f"{loads[-1]:.3g} N (as if mu ∝ N^{slope:+.2f}; correlation {r:+.2f})"
    )
    return abs(r), text


SIGNATURES: dict[str, Callable] = {
    "stribeck": sig_speed_falling,
    "viscous": sig_viscous,
    "asymmetry": sig_asymmetry,
    "offset": sig_offset,
    "drift": sig_drift,
    "dahl": sig_presliding,
    "lugre": sig_presliding,
    "rate_state": sig_transients,
    "rate_state_slip": sig_transients,
    "load_exponent": sig_load,
}


def signature(
    effect: str,
    data: FitData,
    residual: np.ndarray,
    prediction: np.ndarray,
    *,
    features: Features | None = None,
) -> Signature:
    """The residual signature of ``effect`` in the base fit's ``residual`` (pred − y).

    Terms without a built-in signature (user terms) get a generic one from the
    refit in :mod:`aotfit.diagnose` (:func:`contribution_signature`).
    """
    f = features or Features(data)
    fn = SIGNATURES.get(effect)
    if fn is None:
        return Signature(effect, 0.0, f"no built-in residual signature for the term {effect!r}")
    e = -np.asarray(residual, dtype=float)
    level = np.abs(np.asarray(prediction, dtype=float))
    strength, text = fn(f, e, prediction, level)
    return Signature(effect, float(np.clip(strength, 0.0, 1.0)), text)


def contribution_signature(
    effect: str, residual: np.ndarray, delta: np.ndarray, where_regions: list[Region] | None = None
) -> Signature:
    """Generic signature: how much of the base residual the term's contribution explains.

    ``delta`` is the change of the prediction when the term is added (refit
    minus base). The explained share is 1 − Σ(e − Δ)²/Σe² with e = y − pred.
    """
    e = -np.asarray(residual, dtype=float)
    d = np.asarray(delta, dtype=float)
    ss = float(np.dot(e, e)) or 1.0
    explained = 1.0 - float(np.dot(e - d, e - d)) / ss
    share = 100 * max(explained, 0.0)
    text = f"the term's contribution accounts for {share:.0f} % of the squared residual"
    return Signature(effect, float(np.clip(explained, 0.0, 1.0)), text)
