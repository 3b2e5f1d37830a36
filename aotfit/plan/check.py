"""Test a plan by simulation: make the proposed log with a known truth, fit, compare.

:func:`simulate` writes the log a plan proposes with :func:`aotfit.synth.tribometer`
(the plan's stages, strokes and stage length, the rig the plan read from the logs:
rate, normal load, reversal ε), from a known truth, with

* the truth's sign smoothed at the logs' velocity resolution (the fit's v_eps), not at
  the coarser one the new log's fast stages would give it on its own;
* Gaussian noise of the plan's within-log σ_w in newtons (the logs' own noise, not a
  guess: ``noise`` = σ_w / RMS of the noise-free force);
* the new specimen's own friction level: μ_c and μ_s times (1 + s·z), z standard
  normal, s = ``level_scatter`` (default: the scatter of the logs' levels the plan
  measured, ``plan.noise["level_scatter"]``);

then fits it *together with* the logs the plan was made from (the assumption of the
plan), with the plan's model or another (``model``: e.g. the plan's model plus
``replicate``, which fits the new log's level as the plan's information does), and
reports the fitted value, the fit's standard error and the achieved relative error
|θ̂ − θ| / θ of the parameter.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from aotfit import synth
from aotfit.identify import fit
from aotfit.plan.result import Design, Plan


@dataclass(frozen=True)
class Trial:
    """One simulated test: truth, fitted value and errors of one parameter."""

    name: str
    model: str
    truth: float
    value: float
    stderr: float | None
    rel_error: float
    rel_stderr_fit: float | None
    rel_stderr_expected: float
    seed: int

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def planned_log(
    plan: Plan,
    design: Design,
    truth: Mapping[str, float],
    *,
    seed: int = 0,
    level_scatter: float | None = None,
    meta: Mapping[str, object] | None = None,
):
    """The log ``design`` proposes, from ``truth`` (SI), at the plan's noise (module docstring)."""
    rng = np.random.default_rng(seed)
    if level_scatter is None:
        level_scatter = float(plan.noise.get("level_scatter", 0.0))
    factor = 1.0 + level_scatter * rng.standard_normal()
    params = dict(truth)
    for name in ("mu_c", "mu_s"):
        if name in params:
            params[name] = params[name] * factor
    rig = plan.rig
    kwargs = dict(
        velocities_mm_s=[1e3 * v for v in design.speeds],
        stage_duration=design.stage_s,
        rate=rig["rate_hz"],
        stroke=list(design.strokes),
        normal_load=rig["normal_load_N"],
        reversal=rig["reversal"],
        include_position=False,
        meta=dict(meta or {"replicate": "planned"}),
        v_eps=plan.rig["v_eps_m_s"],
    )
    clean = synth.tribometer(plan.model, params, noise=0.0, normal_noise=0.0, seed=seed, **kwargs)
    rms = float(np.sqrt(np.mean(clean.friction**2)))
    noise = plan.noise["sigma_within"] / rms if rms > 0 else 0.0
    return synth.tribometer(plan.model, params, noise=noise, seed=seed + 1, **kwargs)


def simulate(
    plan: Plan,
    logs: Sequence,
    truth: Mapping[str, float],
    name: str,
    *,
    seeds: Sequence[int] = (0,),
    level_scatter: float | None = None,
    model: str | None = None,
) -> list[Trial]:
    """Fit ``logs`` + the planned log (one per seed) and report parameter ``name``.

    ``model`` defaults to the plan's; the fit uses the plan's seed."""
    entry = next(p for p in plan.params if p.name == name)
    if entry.plan is None:
        raise ValueError(f"{name}: the plan has no test for it ({entry.reason})")
    out = []
    for s in seeds:
        new = planned_log(plan, entry.plan, truth, seed=s, level_scatter=level_scatter)
        res = fit(model or plan.model, list(logs) + [new], seed=plan.fit["seed"])
        p = res.params[name]
        t = float(truth[name])
        out.append(
            Trial(
                name=name,
                model=model or plan.model,
                truth=t,
                value=p.value,
                stderr=p.stderr,
                rel_error=abs(p.value - t) / abs(t),
                rel_stderr_fit=None if p.stderr is None else p.stderr / abs(p.value),
                rel_stderr_expected=entry.plan.rel_stderr_expected,
                seed=int(s),
            )
        )
    return out
