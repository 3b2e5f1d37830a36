"""The numpy reference of a composed model: the terms' references chained term by term.

The readable twin of the fused kernel :func:`aotfit.models.engine.forward` (the
pipeline is in that module's docstring); a contract test checks that both agree
to round-off for every term. User terms have only this form.
"""

from __future__ import annotations

import numpy as np

from aotfit.models.engine import BOUND_MARGIN, Series


class Context:
    """What the numpy references see: the series plus derived per-sample arrays."""

    def __init__(self, series: Series, dynamic: bool):
        self.series = series
        self.t = series.t
        self.dt = series.dt
        self.v = series.v
        self.dx = series.dx
        self.dx_after = series.dx_after
        self.normal = series.normal
        self.speed = np.abs(series.v)
        self.v_eps = series.v_eps
        self.n_ref = series.n_ref
        self.v_star = series.v_star
        self.stiffness = series.stiffness
        self.steady = series.steady
        self.group = series.group
        self.f_start = series.f_start
        self.additive = np.zeros_like(series.v)  # set by forward_reference before the dynamics
        self.bound = np.full_like(series.v, np.inf)  # the state bound, set likewise
        if dynamic or series.steady:
            self.direction = np.sign(series.v)
        else:
            self.direction = series.v / np.sqrt(series.v**2 + series.v_eps**2)

    def segments(self):
        return self.series.segments()

    def start_state(self, lo: int, level: float) -> float:
        """Initial dynamic force of the segment starting at ``lo`` (see the module docstring)."""
        fs = self.f_start[int(np.searchsorted(self.series.starts, lo))]
        if np.isnan(fs):
            return level * self.direction[lo]
        return float(np.clip(fs - self.additive[lo], -level, level))


def forward_reference(terms, values: dict, series: Series) -> np.ndarray:
    """Numpy reference of the pipeline in the module docstring, term by term."""
    level_t = next(tm for tm in terms if tm.role == "level")
    dyn_t = next((tm for tm in terms if tm.role == "dynamics"), None)
    ctx = Context(series, dynamic=dyn_t is not None)
    mods = [tm for tm in terms if tm.role == "modifier"]
    mu = level_t.reference(ctx.speed, values)
    at_rest = level_t.reference(np.zeros(1), values)[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        peak = np.where((mu > 0) & (at_rest > mu), at_rest / mu, 1.0)
    for tm in mods:
        if tm.stage == "mu":
            mu = tm.reference(mu, ctx, values)
    neff = np.abs(series.normal)
    for tm in mods:
        if tm.stage == "normal":
            neff = tm.reference(series.normal, ctx, values)
    if series.per_normal:  # a coefficient with the load known: F/N
        an = np.abs(series.normal)
        with np.errstate(divide="ignore", invalid="ignore"):
            neff = np.where(an > 0, neff / an, 1.0)
    level = mu * neff
    for tm in mods:
        if tm.stage == "level":
            level = tm.reference(level, ctx, values)
    for tm in terms:
        if tm.role == "additive":
            ctx.additive = ctx.additive + tm.reference(ctx, values)
    ctx.bound = BOUND_MARGIN * np.abs(level) * peak
    if dyn_t is None or series.steady:
        force = level * ctx.direction
    else:
        force = dyn_t.reference(level, ctx, values)
    return np.asarray(force + ctx.additive, dtype=float)
