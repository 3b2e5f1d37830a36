"""The rig a proposed test runs on, read from the fitted logs, and the stages it can run.

A plan proposes a new test on the rig that made the logs: the same sampling rate,
the same stroke, the same normal load, the reversal profile of
:func:`aotfit.synth.stage_velocity` (ε = 0.1, the synthetic tribometer's). What a
plan may change is the velocity stages: their speeds (up to the rig's top speed,
``max_speed``), their number and their length (at least the logs' own stage length).
Only a stage's plateau samples (speed within 5 % of the stage's) count as its
information (:meth:`Rig.stage_series`).

The stroke of a fast stage is lengthened so that one stroke lasts at least 10 samples
(:meth:`Rig.stroke_at`): at 20 Hz and a 3 mm stroke a stage above 6 mm/s would reverse
faster than it is sampled, the velocity channel would look like noise to
:func:`aotfit.models.velocity_resolution`, and its v_eps would blur the sign of every
slow sample of a joint fit. A plan states the stroke of each stage; a rig that cannot
run it must sample faster instead (rate × stroke / V ≥ 10 is what counts).

Read from the logs (SI):

* ``rate`` [Hz] = 1 / median sample step;
* ``stroke`` [m] = median over the logs' stages of the sliding distance ∫|v| dt
  divided by the number of reversals in the stage (tribometer logs); 5 mm (the
  synthetic default) when no stage reverses;
* ``stage_s`` [s] = median stage duration (the logs' ``stage`` column), else the
  log's duration;
* ``normal`` [N] = median normal force of the fitted samples (1 for coefficient
  or force-level targets, as the fit sees them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aotfit.data import FitData
from aotfit.models import Series
from aotfit.synth import stage_velocity

#: reversal smoothing ε of a proposed stage (aotfit.synth's default)
REVERSAL = 0.1
#: a sample is on a stage's plateau when its speed is within this fraction of the stage's
STEADY_TOL = 0.05
#: a stroke lasts at least this many samples (the bundled logs' fastest stage: 10)
MIN_SAMPLES_PER_STROKE = 10.0
#: stroke assumed when the logs do not reverse [m]
DEFAULT_STROKE = 5e-3
#: stage lengths a plan may choose beside the logs' own [s]
STAGE_LADDER_S = (30.0, 60.0, 120.0, 180.0, 300.0, 600.0)


@dataclass(frozen=True)
class Rig:
    """What a new test shares with the fitted logs (module docstring), SI."""

    rate: float
    stroke: float
    stage_s: float
    normal: float
    v_eps: float
    n_ref: float
    reversal: float = REVERSAL

    def to_dict(self) -> dict[str, float]:
        return {
            "rate_hz": float(f"{self.rate:.6g}"),
            "stroke_mm": 1e3 * self.stroke,
            "stage_s": self.stage_s,
            "normal_load_N": self.normal,
            "reversal": self.reversal,
            "v_eps_m_s": self.v_eps,
        }

    def stroke_at(self, speed: float) -> float:
        """Stroke of a stage at ``speed`` [m/s]: the logs' stroke, lengthened where a stroke
        would last fewer than MIN_SAMPLES_PER_STROKE samples [m]."""
        return max(self.stroke, MIN_SAMPLES_PER_STROKE * speed / self.rate)

    def stage_series(
        self, speed: float, duration: float, steady_only: bool = True
    ) -> Series | None:
        """The samples of one stage at ``speed`` [m/s] lasting ``duration`` [s], a segment of
        its own (a dynamic state starts at steady sliding).

        ``steady_only`` keeps the samples on the plateau alone, ||v| − V| ≤ STEADY_TOL·V:
        a plan does not count on the reversals, where a static law is least sure and a
        real rig's velocity channel least exact. None when no sample reaches the plateau
        (a stage shorter than its stroke's rise).
        """
        n = max(int(round(duration * self.rate)), 2)
        tau = np.arange(n) / self.rate
        v = stage_velocity(speed, tau, self.stroke_at(speed), self.reversal)
        series = Series.from_segments(
            [(tau, v, np.full(n, self.normal))], v_eps=self.v_eps, n_ref=self.n_ref
        )
        if steady_only:
            plateau = np.abs(np.abs(v) - speed) <= STEADY_TOL * speed
            if not plateau.any():
                return None
            series = series.subset(plateau)
        return series


def _stroke(data: FitData) -> float:
    strokes = []
    for lg in data.logs:
        if lg.kind != "tribometer" or lg.v is None or lg.t is None:
            continue
        stage = lg.stage if lg.stage is not None else np.zeros(lg.n_rows)
        for st in np.unique(stage):
            sel = stage == st
            v, t = lg.v[sel], lg.t[sel]
            s = np.sign(v)
            s = s[s != 0]
            n_rev = int(np.count_nonzero(np.diff(s)))
            if n_rev < 2 or len(t) < 3:
                continue
            dist = float(np.sum(0.5 * (np.abs(v[1:]) + np.abs(v[:-1])) * np.diff(t)))
            strokes.append(dist / n_rev)
    return float(np.median(strokes)) if strokes else DEFAULT_STROKE


def _stage_s(data: FitData) -> float:
    lengths = []
    for lg in data.logs:
        if lg.t is None or len(lg.t) < 2:
            continue
        if lg.stage is None:
            lengths.append(float(np.ptp(lg.t)))
            continue
        step = float(np.median(np.diff(lg.t)))
        for st in np.unique(lg.stage):
            tt = lg.t[lg.stage == st]
            lengths.append(float(np.ptp(tt)) + step)
    return float(np.median(lengths)) if lengths else 60.0


def rig_of(data: FitData) -> Rig:
    """The rig of the fitted logs (module docstring)."""
    dt = data.series.dt[data.series.dt > 0]
    rate = 1.0 / float(np.median(dt)) if dt.size else 20.0
    normal = float(np.median(np.abs(data.series.normal))) or 1.0
    return Rig(
        rate=rate,
        stroke=_stroke(data),
        stage_s=_stage_s(data),
        normal=normal,
        v_eps=float(data.series.v_eps),
        n_ref=float(data.series.n_ref),
    )


def speed_grid(v_low: float, max_speed: float) -> tuple[float, ...]:
    """Stage speeds a plan may choose [m/s]: the 1-2-5 series from the decade of ``v_low``
    (the slowest speed the logs saw, to within 5 %) up to ``max_speed``, and ``max_speed``."""
    lo = 10.0 ** np.floor(np.log10(max(v_low, 1e-9)) + 0.02)  # 5 % below a decade: that decade
    out = []
    decade = lo
    while decade <= max_speed * (1 + 1e-12):
        for m in (1.0, 2.0, 5.0):
            v = m * decade
            if v < max_speed * (1 - 1e-9):
                out.append(float(f"{v:.6g}"))
        decade *= 10.0
    out.append(float(max_speed))
    return tuple(sorted(set(out)))


def stage_lengths(rig: Rig, max_stage_s: float) -> tuple[float, ...]:
    """Stage lengths a plan may choose [s]: the logs' own and the ladder, up to ``max_stage_s``."""
    own = float(f"{rig.stage_s:.4g}")
    ladder = [own] + [s for s in STAGE_LADDER_S if s > own]
    return tuple(s for s in ladder if s <= max_stage_s * (1 + 1e-12))
