"""Warnings about a fitted parameter vector: at a bound, not identified, strongly correlated,
and what the logs' provenance says (sign flipped, no normal force)."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from aotfit.identify.space import SearchSpace


def bound_position(space, x: np.ndarray, i: int) -> tuple[float, float, float, float]:
    """``(span, pos, lo, hi)`` of parameter ``i``: the search box's width, the value and the
    hard bounds, on the scale the search uses (log10 for a log-scaled parameter)."""
    p = space.specs[i]
    lower, upper = float(space.lower[i]), float(space.upper[i])
    if p.log:
        span = math.log10(space.box_hi[i]) - math.log10(space.box_lo[i])
        return span, math.log10(max(x[i], 1e-300)), math.log10(lower), math.log10(upper)
    return space.box_hi[i] - space.box_lo[i], x[i], lower, upper


def at_bounds(space: SearchSpace, x: np.ndarray, target: str) -> list[dict[str, Any]]:
    """The parameters that ended at a hard bound, with the ``--bound`` that widens it.

    "At a bound" means within 0.1 % of the *search box* (the span the data make
    sense of: for c_v or f0 far narrower than the hard bounds) of a hard bound. A
    parameter exactly at a lower bound of 0 is a term switched off (c_v = 0), not a
    parameter held by its bound, and is not listed. Each entry: ``param``, ``value``,
    ``side`` ("lower" | "upper"), ``bound``, ``unit``, ``suggestion``
    (:func:`aotfit.identify.bounds.suggest`) and ``text`` (the warning's sentence).
    """
    from aotfit.identify.bounds import suggest

    out = []
    for i, p in enumerate(space.specs):
        unit = p.unit_for(target)
        u = "" if unit == "-" else f" {unit}"
        lower, upper = float(space.lower[i]), float(space.upper[i])
        span, pos, lo, hi = bound_position(space, x, i)
        side = None
        if abs(pos - lo) <= 1e-3 * span and (lower != 0.0 or x[i] > 0.0):
            side, bound = "lower", lower
        elif abs(pos - hi) <= 1e-3 * span:
            side, bound = "upper", upper
        if side is None:
            continue
        out.append(
            {
                "param": p.name,
                "value": float(x[i]),
                "side": side,
                "bound": bound,
                "unit": unit,
                "suggestion": suggest(p.name, lower, upper, side, p.log),
                "text": f"{p.name} = {x[i]:.4g}{u} is at its {side} bound {bound:g}",
            }
        )
    return out


def parameter_warnings(
    space: SearchSpace,
    x: np.ndarray,
    stderr: Sequence[float | None],
    corr: np.ndarray | None,
    target: str,
) -> list[str]:
    """At-bound (:func:`at_bounds`), identifiability and correlation warnings."""
    out = []
    hits = {h["param"]: h["text"] for h in at_bounds(space, x, target)}
    for i, p in enumerate(space.specs):
        if p.name in hits:
            out.append(hits[p.name])
        se = stderr[i]
        if se is None or not math.isfinite(se):
            out.append(f"{p.name} is not identifiable from this data (no finite standard error)")
        elif se > max(abs(x[i]), 1e-300) and x[i] != 0.0:
            out.append(
                f"{p.name} is poorly identified: stderr {se:.3g} exceeds its value {x[i]:.3g}"
            )
    if corr is not None:
        names = space.names
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                if abs(corr[i, j]) > 0.95:
                    out.append(
                        f"{names[i]} and {names[j]} are strongly correlated (r = {corr[i, j]:+.3f})"
                    )
    return out


def sign_summary(logs) -> dict[str, Any]:
    """The logs' sign decisions (``Log.provenance["sign"]``) in one JSON-ready dict."""
    per_log = []
    for lg in logs:
        sign = dict((getattr(lg, "provenance", None) or {}).get("sign") or {})
        per_log.append({"path": lg.path, **sign})
    shares = [d["positive_work_share"] for d in per_log if d.get("positive_work_share") is not None]
    return {
        "flipped": any(bool(d.get("flipped")) for d in per_log),
        "positive_work_share": max(shares) if shares else None,
        "logs": per_log,
    }


def provenance_warnings(logs, target: str) -> list[str]:
    """Sentences about what the reader did to the logs that the user must know.

    The reader's own warnings (``Log.warnings``) come first; the sign sentences
    below are only written for a log whose reader said nothing about its sign.
    """
    out: list[str] = []
    for lg in logs:
        prov = getattr(lg, "provenance", None) or {}
        own = [str(w) for w in (getattr(lg, "warnings", None) or ())]
        out += [w if w.startswith(lg.path) else f"{lg.path}: {w}" for w in own]
        if any("sign" in w for w in own):
            continue
        sign = prov.get("sign") or {}
        share = sign.get("positive_work_share")
        pct = f"{100 * share:.0f} %" if share is not None else "most"
        if sign.get("flipped") and sign.get("mode") == "auto":
            out.append(
                f"{lg.path}: friction force flipped to aotkit's sign convention (read as "
                f"recorded, friction would do positive work on the specimen in {pct} of the "
                "sliding power); pass --force-sign as-is to keep it"
            )
        elif sign.get("flipped"):
            out.append(f"{lg.path}: friction force flipped (--force-sign flip)")
        if sign.get("ambiguous"):
            out.append(
                f"{lg.path}: the sign convention of the friction force is ambiguous "
                f"(positive-work share {pct}); check it and pass --force-sign as-is or flip"
            )
    if target == "force_level":
        out.append(
            "no normal force is known (no normal_force column, no normal_load metadata, no "
            "--normal-load): mu_c, mu_s and the other friction coefficients are force levels "
            "in N; give --normal-load VALUE to fit coefficients"
        )
    return out
