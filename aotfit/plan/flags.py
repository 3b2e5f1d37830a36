"""Which parameters a plan is for: unidentified, or extrapolated at the field speed.

**Unidentified**: the relative standard error σ_θ/|θ| of the fit is above the target,
or not finite, or the value sits at a bound (within 0.1 % of the search box's span of
a hard bound, the rule of :func:`aotfit.identify.checks.parameter_warnings`).

**Extrapolated at the field speed** V_f: the logs' fitted speed range stops below it
(V_f > v_max, the 99.5th percentile of |v| the fit saw,
:func:`aotfit.identify.fitting.fitted_speed_range`) *and* the term matters between
v_max and V_f, by the rules :mod:`aotsim.field.flags` applies to a run's wall speed
(so that what aotsim flags, a plan is made for):

* the viscous coefficient ``c_v``: its share c_v·V_f / F(V_f) of the steady friction
  force at V_f (at the logs' median normal load) is above SHARE_TOL = 1 %;
* the Stribeck velocity ``v_s``: the level still falls by more than 1 % between v_max
  and V_f, |L(v_max) − L(V_f)| / L(v_max) > SHARE_TOL.

A term linear in v (viscous) always grows beyond the range it was fitted on, so only
a test that reaches V_f measures it where the field uses it; a plan for an
extrapolated parameter therefore reaches min(V_f, max_speed).
"""

from __future__ import annotations


import numpy as np

from aotfit.identify.space import SearchSpace
from aotfit.models import Model, Series

#: a contribution below this share of the friction does not matter (as aotsim.field.flags)
SHARE_TOL = 0.01
#: at a bound: within this fraction of the search box's span (as aotfit.identify.checks)
BOUND_TOL = 1e-3


def at_bound(space: SearchSpace, x: np.ndarray, i: int) -> str | None:
    """``"lower"``/``"upper"`` when parameter ``i`` sits at a hard bound, else None."""
    from aotfit.identify.checks import bound_position

    span, pos, lo, hi = bound_position(space, x, i)
    if abs(pos - lo) <= BOUND_TOL * span:
        return "lower"
    if abs(pos - hi) <= BOUND_TOL * span:
        return "upper"
    return None


def steady_force(model: Model, x: np.ndarray, speeds, normal: float, v_eps: float, n_ref: float):
    """Steady friction force [N] (or coefficient) at ``speeds`` [m/s], sliding forward."""
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    series = Series.from_segments(
        [(np.arange(len(v), dtype=float), v, np.full(len(v), normal))],
        v_eps=v_eps,
        n_ref=n_ref,
        steady=True,
    )
    return model.evaluate(x, series)


def extrapolation(
    model: Model,
    x: np.ndarray,
    field_speed: float,
    v_max: float | None,
    normal: float,
    v_eps: float,
    n_ref: float,
) -> dict[str, float]:
    """Parameter name -> the share by which its term matters beyond v_max (module docstring)."""
    if v_max is None or not field_speed > v_max:
        return {}
    names = list(model.names)
    out: dict[str, float] = {}
    if "c_v" in names:
        i = names.index("c_v")
        total = float(steady_force(model, x, field_speed, normal, v_eps, n_ref)[0])
        share = x[i] * field_speed / total if total > 0 else 0.0
        if abs(share) > SHARE_TOL:
            out["c_v"] = float(share)
    if "v_s" in names:
        x0 = x.copy()
        for nm in ("c_v", "f0"):
            if nm in names:
                x0[names.index(nm)] = 0.0
        top, far = steady_force(model, x0, [v_max, field_speed], normal, v_eps, n_ref)
        drop = (top - far) / top if top > 0 else 0.0
        if abs(drop) > SHARE_TOL:
            out["v_s"] = float(drop)
    return out
