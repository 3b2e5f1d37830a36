"""Steady sliding levels of a fit's data: which samples slide, and their means per group.

A friction level read off a time series (the measured points of a Stribeck panel, and
the model's level at the same points) must come from samples that *slide*: not from
the pre-sliding transition after a reversal (the force is still crossing zero there),
not from a dwell at rest, not from the acceleration to the stage speed. The rule,
the same for every log kind and for data and model alike:

1. **Runs.** The samples of a log are cut into runs of one sliding direction within
   one stage (a new run at every reversal, at every stage change, at a log's start);
   samples slower than the velocity resolution ``v_eps`` belong to no run.
2. **Past the transient.** In each run, s is the slip since the run began (the sum of
   the steps' |Δx|) and S the run's whole slip; a sample slides when s ≥ S/2 and
   |v| ≥ max|v|_run / 2. The second half of a stroke's slip is past any pre-sliding
   distance the stroke can show (a pre-sliding distance longer than half a stroke
   leaves no steady sliding to read at all).
3. **At the plateau.** Per group (log, stage, direction) the plateau speed is the
   median |v| of those samples; samples within 5 % of it are the group's steady set.

The group's level is the mean of |y|/N over its steady set (N = 1 for coefficient
targets), with twice the standard error of that mean. A model's level is the same
mean of |prediction|/N over the *same* samples, so a panel compares like with like.

Steady data (curve logs, per-stage means) are steady already: every sample is its own
group.

Measured on the bundled reciprocating file (``datasets/real/frictionmodels_test_data_2.txt``,
forward and backward): the rule selects 0.24–0.25 mm/s sliding at |F|/N 0.46–0.47, the
force plateau of 2.3–2.5 N on 5 N; the rule it replaced (the median speed of all the
direction's samples, 0.21 mm/s, which the stroke passes through while the force is still
reversing) gave 0.18–0.21.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a sample slides past the first SLIP_FRACTION of its run's slip ...
SLIP_FRACTION = 0.5
#: ... at a speed of at least SPEED_FRACTION of the run's largest
SPEED_FRACTION = 0.5
#: the steady set of a group: speeds within this fraction of the group's plateau
PLATEAU_RTOL = 0.05


@dataclass(frozen=True, eq=False)
class SteadyGroup:
    """The steady samples of one log, stage and sliding direction."""

    log: int
    stage: float
    direction: int
    mask: np.ndarray  # bool per sample of the fit's data
    speed: float  # plateau speed [m/s]


def _runs(data) -> np.ndarray:
    """Run id per sample (−1 for samples slower than ``v_eps``); see the module docstring."""
    s = data.series
    sign = np.where(np.abs(s.v) > s.v_eps, np.sign(s.v), 0.0)
    new = np.ones(data.n, dtype=bool)
    new[1:] = (sign[1:] != sign[:-1]) | (data.stage[1:] != data.stage[:-1])
    new[s.starts[:-1]] = True
    run = np.cumsum(new) - 1
    return np.where(sign != 0, run, -1)


def sliding_mask(data) -> np.ndarray:
    """True for the samples that slide (steps 1–2 of the module docstring)."""
    if data.series.steady:
        return np.ones(data.n, dtype=bool)
    run = _runs(data)
    out = np.zeros(data.n, dtype=bool)
    step = np.abs(data.series.dx)
    speed = np.abs(data.series.v)
    ok = run >= 0
    for r in np.unique(run[ok]):
        idx = np.flatnonzero(run == r)
        slip = np.cumsum(step[idx])
        slides = (slip >= SLIP_FRACTION * slip[-1]) & (
            speed[idx] >= SPEED_FRACTION * speed[idx].max()
        )
        if slip[-1] > 0:
            out[idx[slides]] = True
    return out


def steady_groups(data) -> list[SteadyGroup]:
    """The groups (log, stage, direction) and their steady samples (the whole rule)."""
    v = data.series.v
    if data.series.steady:
        return [
            SteadyGroup(
                int(data.log_index[k]),
                float(data.stage[k]),
                int(np.sign(v[k])),
                np.arange(data.n) == k,
                float(abs(v[k])),
            )
            for k in range(data.n)
            if v[k] != 0
        ]
    sliding = sliding_mask(data)
    out = []
    for log in np.unique(data.log_index):
        for stage in np.unique(data.stage[data.log_index == log]):
            for direction in (1, -1):
                m = sliding & (data.log_index == log) & (data.stage == stage)
                m &= np.sign(v) == direction
                if np.count_nonzero(m) < 3:
                    continue
                plateau = float(np.median(np.abs(v[m])))
                m &= np.abs(np.abs(v) - plateau) <= PLATEAU_RTOL * plateau
                if np.count_nonzero(m) >= 3:
                    out.append(SteadyGroup(int(log), float(stage), direction, m, plateau))
    return out


def group_levels(data, groups: list[SteadyGroup], y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean |y|/N over each group's steady samples, and twice its standard error.

    ``y`` is the measured friction (``data.y``) or a model's prediction on the same
    samples; N is the series' normal force (1 for coefficient targets).
    """
    normal = np.abs(data.series.normal) if data.target == "force" else np.ones(data.n)
    means, errs = [], []
    for g in groups:
        ratio = np.abs(y[g.mask]) / np.where(normal[g.mask] > 0, normal[g.mask], 1.0)
        means.append(float(ratio.mean()))
        n = ratio.size
        errs.append(2.0 * float(ratio.std(ddof=1)) / np.sqrt(n) if n > 1 else 0.0)
    return np.asarray(means), np.asarray(errs)
