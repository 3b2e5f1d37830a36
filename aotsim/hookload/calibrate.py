"""Friction factors from measured trips, and why pick-up and slack-off may disagree.

:func:`calibrate` fits one soft-string friction factor per direction to the
measured hook loads of a trip sheet (pick-up and slack-off points separately;
least squares on the relative errors), the way a field engineer calibrates a
torque-and-drag model.

:func:`diagnose_trips` is the string-scale twin of ``aotfit diagnose``. When
the two directions want different friction factors, something the soft-string
model leaves out acts on the string; a true friction factor is one number for
both directions. Each candidate effect (:data:`EFFECTS`) is refitted to both
directions *jointly*, with one shared μ and the effect's parameter
(:mod:`aotsim.hookload.trip`), and scored like a missing friction term:

* ΔBIC against one shared μ without an effect (BIC = n·ln(RSS/n) + k·ln n on
  the relative errors; below −10 is strong evidence);
* held-out depth blocks: the points are cut into :data:`BLOCKS` contiguous
  depth blocks; each is predicted from a fit to the others (the RMS held-out
  error), so an effect that only bends the fit to the noise does not pass.

Candidates: a string weight / buoyancy factor (wrong pipe weight, a partly
empty string: weight ∝ string length), a hook-load offset (block weight, a
load-cell zero: constant), surge/swab fluid drag (∝ the trip speed of each
point where the sheet gives one, along the whole string), tool-joint contact
(extra contact ∝ curvature, only in the build). Rotating points (no axial
friction) take part in the joint fits: they weigh the string. The verdict
names the best effect when it is strongly better than one μ (ΔBIC < −10) and
its held-out error is below one μ's, else says that the directions need their
own friction factors.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from aotsim.hookload.static import FIELD_NAME, error_stats
from aotsim.hookload.trip import elements, hook_load

__all__ = ["EFFECTS", "BLOCKS", "TripPoints", "calibrate", "diagnose_trips"]

#: candidate effect -> (parameter, unit, lower, upper, start)
EFFECTS: dict[str, tuple[str, str, float, float, float]] = {
    "weight factor": ("weight", "-", 0.5, 1.5, 1.0),
    "hook-load offset": ("offset", "N", -1.0e6, 1.0e6, 0.0),
    "surge/swab drag": ("drag", "N/m", -500.0, 500.0, 0.0),
    "tool-joint contact": ("joint", "N", 0.0, 2.0e6, 0.0),
}
#: contiguous depth blocks for the held-out check
BLOCKS = 4
_SIGNS = {"trip_out": 1.0, "trip_in": -1.0, "rotating": 0.0}
_MU_BOUNDS = (0.0, 1.5)


class TripPoints:
    """Measured points of the directions the calibration uses, with their elements.

    ``measured`` is the dict of :func:`aotsim.hookload.static.read_measured`; drilling
    points (the WOB is not known well enough) are left out.
    """

    def __init__(
        self,
        case: Any,
        measured: Mapping[str, Any],
        contact: str | None = None,
        block_weight: float = 0.0,
    ):
        keep = [k for k, m in enumerate(measured["mode"]) if m in _SIGNS]
        self.depth = np.asarray(measured["depth"], float)[keep]
        self.measured = np.asarray(measured["measured"], float)[keep]
        self.mode = [measured["mode"][k] for k in keep]
        self.sign = np.array([_SIGNS[m] for m in self.mode])
        sp = measured.get("speed")
        self.speed = None if sp is None else np.abs(np.asarray(sp, float)[keep])
        self.contact = contact or case.friction.contact
        self.block_weight = float(block_weight)
        self.dropped = len(measured["mode"]) - len(keep)
        cache: dict[float, Any] = {}
        self.el = []
        for d in self.depth:
            if float(d) not in cache:
                cache[float(d)] = elements(case, float(d))
            self.el.append(cache[float(d)])

    def __len__(self) -> int:
        return int(self.depth.size)

    def model(self, mu: float, select: np.ndarray | None = None, **effect: float) -> np.ndarray:
        """Model hook loads [N] of the (selected) points with μ and an effect."""
        idx = np.arange(len(self)) if select is None else np.flatnonzero(select)
        drag = effect.pop("drag", 0.0)
        out = np.empty(idx.size)
        for n, k in enumerate(idx):
            d = drag * (self.speed[k] if self.speed is not None else 1.0)
            out[n] = hook_load(
                self.el[k],
                self.sign[k],
                mu,
                contact=self.contact,
                drag=d,
                **effect,
            )
        return out + self.block_weight

    def residuals(self, mu: float, select: np.ndarray | None = None, **effect: float):
        """Relative errors (model − measured)/measured of the (selected) points."""
        meas = self.measured if select is None else self.measured[select]
        return (self.model(mu, select, **effect) - meas) / meas


def _fit_mu(pts: TripPoints, select: np.ndarray) -> float:
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda mu: float(np.sum(pts.residuals(mu, select) ** 2)),
        bounds=_MU_BOUNDS,
        method="bounded",
        options={"xatol": 1e-6},
    )
    return float(res.x)


def calibrate(pts: TripPoints) -> dict[str, dict[str, Any]]:
    """One friction factor per direction: ``{"pick-up": {"mu", "mean_error_pct", ...}}``."""
    out = {}
    for mode in ("trip_out", "trip_in"):
        sel = np.array([m == mode for m in pts.mode])
        if not sel.any():
            continue
        mu = _fit_mu(pts, sel)
        st = error_stats(pts.model(mu, sel), pts.measured[sel])
        out[FIELD_NAME[mode]] = {
            "mu": mu,
            "mean_error_pct": st["mean_error_pct"],
            "max_error_pct": st["max_error_pct"],
            "bias_pct": st["bias_pct"],
            "n": int(sel.sum()),
        }
    return out


def _fit(
    pts: TripPoints, effect: str | None, select: np.ndarray | None = None
) -> tuple[float, dict[str, float], float]:
    """Joint fit of one μ (and an effect's parameter): (μ, {param: value}, RSS)."""
    from scipy.optimize import least_squares

    sel = np.ones(len(pts), bool) if select is None else select
    if effect is None:
        mu = _fit_mu(pts, sel)
        return mu, {}, float(np.sum(pts.residuals(mu, sel) ** 2))
    name, _unit, lo, hi, x0 = EFFECTS[effect]
    mu0 = _fit_mu(pts, sel)
    scale = max(abs(hi), abs(lo))

    def fun(x):
        return pts.residuals(x[0], sel, **{name: x[1] * scale})

    res = least_squares(
        fun,
        [min(max(mu0, 1e-3), _MU_BOUNDS[1] - 1e-3), x0 / scale],
        bounds=([_MU_BOUNDS[0], lo / scale], [_MU_BOUNDS[1], hi / scale]),
        x_scale=[0.1, 0.1],
        xtol=1e-10,
        ftol=1e-12,
    )
    return float(res.x[0]), {name: float(res.x[1] * scale)}, float(np.sum(res.fun**2))


def _bic(rss: float, n: int, k: int) -> float:
    return n * math.log(max(rss, 1e-300) / n) + k * math.log(n)


def _blocks(depth: np.ndarray, n: int) -> list[np.ndarray]:
    order = np.argsort(depth, kind="stable")
    return [np.isin(np.arange(depth.size), part) for part in np.array_split(order, n) if part.size]


def _held_out(pts: TripPoints, effect: str | None) -> float:
    """RMS relative error [%] of each depth block predicted from a fit to the others."""
    errs = []
    for block in _blocks(pts.depth, BLOCKS):
        train = ~block
        # the fit needs both directions in the training blocks
        seen = {m for m, t in zip(pts.mode, train) if t}
        if not {"trip_out", "trip_in"} <= seen:
            continue
        mu, par, _ = _fit(pts, effect, train)
        errs.append(pts.residuals(mu, block, **par))
    if not errs:
        return math.nan
    return float(100.0 * np.sqrt(np.mean(np.concatenate(errs) ** 2)))


def diagnose_trips(
    pts: TripPoints, calibration: Mapping[str, Mapping[str, Any]] | None = None
) -> dict[str, Any]:
    """Test the candidate effects on both directions jointly (module docstring)."""
    n = len(pts)
    cal = calibration if calibration is not None else calibrate(pts)
    if not {"pick-up", "slack-off"} <= set(cal):
        return {
            "findings": [],
            "verdict": "needs pick-up and slack-off points to compare the two directions",
        }
    mu1, _, rss1 = _fit(pts, None)
    bic1 = _bic(rss1, n, 1)
    cv1 = _held_out(pts, None)
    # two friction factors: the per-direction calibration (rotating points with no friction)
    two = np.empty(n)
    for mode, word in (("trip_out", "pick-up"), ("trip_in", "slack-off"), ("rotating", None)):
        sel = np.array([m == mode for m in pts.mode])
        if sel.any():
            mu = cal[word]["mu"] if word else 0.0
            two[sel] = pts.residuals(mu, sel)
    bic2 = _bic(float(np.sum(two**2)), n, 2)
    findings = []
    for effect in EFFECTS:
        mu, par, rss = _fit(pts, effect)
        name, unit = EFFECTS[effect][:2]
        st = error_stats(pts.model(mu, None, **par), pts.measured)
        cv = _held_out(pts, effect)
        dbic = _bic(rss, n, 2) - bic1
        val = par[name]
        shown = f"{val:.4g} {unit}" if unit != "-" else f"{val:.4f}"
        if name == "offset":
            shown = f"{val / 1e3:.1f} kN"
        findings.append(
            {
                "effect": effect,
                "mu": mu,
                "param": name,
                "value": val,
                "unit": unit,
                "mean_error_pct": st["mean_error_pct"],
                "max_error_pct": st["max_error_pct"],
                "bias_pct": st["bias_pct"],
                "delta_bic": dbic,
                "held_out_error_pct": cv,
                "evidence": (
                    f"ΔBIC {dbic:.1f} against one shared μ = {mu1:.3f}; held-out depth-block "
                    f"error {cv:.2f} % (one μ: {cv1:.2f} %); {name} = {shown}, μ = {mu:.3f}"
                ),
            }
        )
    findings.sort(key=lambda f: f["delta_bic"])
    best = findings[0]
    disagree = bic2 - bic1 < -10.0
    pu, so = cal["pick-up"]["mu"], cal["slack-off"]["mu"]
    if best["delta_bic"] < -10.0 and best["held_out_error_pct"] < cv1:
        verdict = (
            f"{best['effect']} reconciles both directions with one friction factor "
            f"μ = {best['mu']:.3f} ({best['param']} = {best['value']:.4g}); mean error "
            f"{best['mean_error_pct']:.2f} % (pick-up alone wants μ = {pu:.3f}, slack-off "
            f"{so:.3f})"
        )
    elif disagree:
        verdict = (
            f"the directions disagree (pick-up μ = {pu:.3f}, slack-off μ = {so:.3f}) and no "
            "candidate effect reconciles them: keep a friction factor per direction"
        )
    else:
        verdict = f"the directions agree: one friction factor μ = {mu1:.3f} fits both"
    return {
        "one_mu": {"mu": mu1, "bic": bic1, "held_out_error_pct": cv1},
        "two_mu_delta_bic": bic2 - bic1,
        "directions_disagree": bool(disagree),
        "findings": findings,
        "verdict": verdict,
        "points": n,
        "dropped_drilling_points": pts.dropped,
    }
