"""What a lab fit cannot vouch for at the wall: extrapolated terms, unidentified parameters.

A friction law is fitted over a range of sliding speeds (a tribometer's
stages, a shaker's amplitude); the wall slides at what the oscillator makes
of it. Two checks, both on a parameter set and the speeds of a run:

* :func:`extrapolated` – a speed-dependent term whose fitted range does not
  cover the wall's speeds and whose contribution changes beyond it: the
  viscous term ``c_v`` (linear in the speed, so always growing) when its share
  of the friction at the wall's top speed is above 1 %, and the Stribeck decay
  (``v_s``) when the level still falls by more than 1 % between the top of the
  fitted range and the wall's top speed. Entry:
  ``{"param", "term", "fitted_up_to", "used_up_to", "unit", "share"}``.
* :func:`unidentified` – a parameter the fit did not identify: at a bound, no
  finite standard error, or a standard error above its value (a value given
  without a ``stderr`` field is checked against its bounds only); listed only
  where it matters at the wall's conditions (moving it by its standard error,
  or 10 % of its value when that is unknown, changes the wall's friction per
  newton by more than 1 % somewhere between rest and the wall's top speed;
  pre-sliding parameters always matter). Entry:
  ``{"param", "value", "stderr", "unit", "reason"}``.

The fitted speed range (:func:`fitted_range`) is read from the set:
``constants.v_max`` / ``v_min`` [m/s] (the largest and smallest sliding speed
of the fitted data; the contract for aotfit to write), else the rig metadata
of the fitted logs where it declares the motion (a shaker's
2π·frequency·amplitude + |drive_velocity|, or a log's own ``v_max``). Without
either the range is unknown, the speed checks are skipped and a note says so.
The normal-load range is not checked: the wall's force-like parameters scale
with the contact force by assumption (:mod:`aotsim.case.friction`), and a node's
contact force depends on the grid spacing, so no load comparison is meaningful.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

__all__ = [
    "FittedRange",
    "fitted_range",
    "wall_speed",
    "extrapolated",
    "unidentified",
    "level_at",
    "SHARE_TOL",
]

#: a change of the wall friction per newton below this (relative) does not matter
SHARE_TOL = 0.01
_PRESLIDING = ("sigma0", "sigma1", "alpha")
_LEVEL = ("mu_c", "mu_s", "v_s", "delta", "c_v")


@dataclass(frozen=True)
class FittedRange:
    """Sliding speeds the fitted data covered [m/s] and where that was read."""

    v_min: float | None
    v_max: float | None
    source: str

    def to_dict(self) -> dict[str, Any]:
        return {"v_min_m_s": self.v_min, "v_max_m_s": self.v_max, "source": self.source}


def _constants(pset: Mapping[str, Any]) -> dict[str, Any]:
    prov = pset.get("provenance") or {}
    out: dict[str, Any] = {}
    for c in (
        ((prov.get("extra") or {}).get("constants")),
        prov.get("constants"),
        pset.get("constants"),
    ):
        if isinstance(c, Mapping):
            out.update(c)
    return out


def _num(x: Any) -> float | None:
    if isinstance(x, Mapping):
        x = x.get("value")
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        return None
    return float(x)


def fitted_range(pset: Mapping[str, Any] | None) -> FittedRange:
    """The fitted speed range of a parameter set (see the module docstring)."""
    if not pset:
        return FittedRange(None, None, "unknown")
    const = _constants(pset)
    v_max = _num(const.get("v_max"))
    if v_max is not None:
        return FittedRange(_num(const.get("v_min")), v_max, "constants.v_max")
    logs = (pset.get("provenance") or {}).get("logs") or pset.get("logs") or []
    tops = []
    for lg in logs:
        meta = (lg or {}).get("meta") or {}
        top = _num(meta.get("v_max"))
        if top is None and (lg.get("kind") == "shaker" or meta.get("kind") == "shaker"):
            f, a = _num(meta.get("frequency")), _num(meta.get("amplitude"))
            if f is not None and a is not None:
                top = 2.0 * math.pi * f * abs(a) + abs(_num(meta.get("drive_velocity")) or 0.0)
        if top is None:
            return FittedRange(None, None, "unknown")  # one log of unknown range: unknown
        tops.append(top)
    if not tops:
        return FittedRange(None, None, "unknown")
    return FittedRange(None, max(tops), "rig metadata of the fitted logs")


def wall_speed(result: Any) -> float:
    """Largest sliding speed [m/s] over the averaging window at nodes with wall friction."""
    return float(result.wall_speed)


def level_at(wf: Any, speed: Any) -> np.ndarray:
    """Wall friction coefficient per newton of contact force at a sliding speed (no sign)."""
    v = np.abs(np.asarray(speed, dtype=float))
    if wf.level_id == 1:
        mu = wf.mu_c + (wf.mu_s - wf.mu_c) * np.exp(-((v / wf.v_s) ** wf.delta))
    else:
        mu = np.full_like(v, wf.mu_c)
    return mu


def extrapolated(wf: Any, fitted: FittedRange, used_up_to: float) -> list[dict[str, Any]]:
    """Terms whose fitted speed range does not cover the wall's (module docstring)."""
    top = fitted.v_max
    if top is None or not used_up_to > top:
        return []
    out = []
    terms = wf.model.split("+")
    if "viscous" in terms and wf.c_v_per_n > 0:
        visc = wf.c_v_per_n * used_up_to
        share = visc / (float(level_at(wf, used_up_to)) + visc)
        if share > SHARE_TOL:
            out.append(
                {
                    "param": "c_v",
                    "term": "viscous",
                    "fitted_up_to": top,
                    "used_up_to": used_up_to,
                    "unit": "m/s",
                    "share": share,
                }
            )
    if wf.level_id == 1:
        at_top, at_used = float(level_at(wf, top)), float(level_at(wf, used_up_to))
        drop = (at_top - at_used) / at_top if at_top > 0 else 0.0
        if abs(drop) > SHARE_TOL:
            out.append(
                {
                    "param": "v_s",
                    "term": "stribeck",
                    "fitted_up_to": top,
                    "used_up_to": used_up_to,
                    "unit": "m/s",
                    "share": drop,
                }
            )
    return out


def _at(value: float, bound: float) -> bool:
    return abs(value - bound) <= 1e-3 * max(abs(value), abs(bound)) + 1e-12


def _reason(value: float, stderr: float | None, lo: float, hi: float, reported: bool) -> str | None:
    """Why a parameter is unidentified, or None. ``reported``: the set gives a stderr field."""
    if math.isfinite(lo) and _at(value, lo):
        return f"at its lower bound {lo:g}"
    if math.isfinite(hi) and _at(value, hi):
        return f"at its upper bound {hi:g}"
    if not reported:
        return None  # the set reports no standard errors: only the bounds can be checked
    if stderr is None or not math.isfinite(stderr):
        return "no finite standard error"
    if stderr > abs(value):
        return f"standard error {stderr:.3g} exceeds its value {value:.3g}"
    return None


def unidentified(
    pset: Mapping[str, Any] | None, wf: Any, used_up_to: float
) -> list[dict[str, Any]]:
    """Parameters of the set the fit did not identify and that matter at the wall."""
    from dataclasses import replace

    if not pset or "params" not in pset:
        return []
    from aotfit.models import parse_spec

    spec = "+".join(t.strip() for t in str(pset["model"]).split("+") if t.strip() != "replicate")
    try:
        specs = {p.name: p for p in parse_spec(spec).param_specs}
    except Exception:  # an unknown term was refused by aotsim.case.friction already
        return []
    scale = (
        wf.c_v_per_n / _num(pset["params"].get("c_v")) if _num(pset["params"].get("c_v")) else None
    )
    grid = np.concatenate([[0.0], np.geomspace(1e-6, max(used_up_to, 1e-5), 200)])
    base = level_at(wf, grid) + wf.c_v_per_n * grid
    out = []
    for name, raw in pset["params"].items():
        if name not in specs or (isinstance(raw, Mapping) and raw.get("vary") is False):
            continue
        value = _num(raw)
        if value is None:
            continue
        reported = isinstance(raw, Mapping) and "stderr" in raw
        stderr = _num(raw.get("stderr")) if reported else None
        sp = specs[name]
        why = _reason(value, stderr, sp.lower, sp.upper, reported)
        if why is None:
            continue
        if name in _LEVEL:
            step = stderr if stderr is not None and stderr > 0 else 0.1 * abs(value)
            changes = []
            for x in (value - step, value + step):
                x = min(max(x, sp.lower), sp.upper)
                if name == "c_v":
                    if scale is None:
                        continue
                    alt = replace(wf, c_v_per_n=x * scale)
                elif name == "mu_c" and wf.level_id == 0:
                    alt = replace(wf, mu_c=x, mu_s=x)
                elif name == "v_s" and x <= 0:
                    continue
                else:
                    alt = replace(wf, **{name: x})
                other = level_at(alt, grid) + alt.c_v_per_n * grid
                changes.append(float(np.max(np.abs(other - base)) / max(np.max(base), 1e-12)))
            if not changes or max(changes) <= SHARE_TOL:
                continue
        elif name not in _PRESLIDING:
            continue
        out.append(
            {
                "param": name,
                "value": value,
                "stderr": stderr,
                "unit": getattr(sp, "unit", ""),
                "reason": why,
            }
        )
    return out
