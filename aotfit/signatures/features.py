"""What the residual breakdowns and signatures are computed on: per-sample features of the
data (speed, direction, time since reversal, slip since reversal, phase, stage, load) and
the two result types, :class:`Region` and :class:`Signature`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aotfit.data import FitData, time_since_reversal

#: a region is "concentrated" when its share of the squared error is this many times its
#: share of the samples
LIFT = 1.25


@dataclass(frozen=True)
class Region:
    """A region of the data and the part of the squared error it carries."""

    region: str  # plain words, e.g. "the first 0.2 s after each reversal"
    share: float  # fraction of the total squared error
    rmse: float  # rmse of the samples in the region
    fraction: float  # fraction of the samples
    partition: str  # which breakdown: velocity, direction, reversal, phase, slip, time, load

    def to_dict(self) -> dict:
        return {"region": self.region, "share": self.share, "rmse": self.rmse}

    def sentence(self) -> str:
        return (
            f"{100 * self.share:.0f} % of the squared error is in {self.region} "
            f"({100 * self.fraction:.0f} % of the samples, rmse {self.rmse:.3g})"
        )


@dataclass(frozen=True)
class Signature:
    """How the base residual shows one effect: a strength in [0, 1] and a sentence."""

    effect: str
    strength: float
    text: str


# ---------------------------------------------------------------------------- features
class Features:
    """Per-sample quantities the breakdowns and signatures are computed on."""

    def __init__(self, data: FitData):
        s = data.series
        self.data = data
        self.v = s.v
        self.speed = np.abs(s.v)
        self.sgn = np.where(s.v >= 0, 1.0, -1.0)
        self.t = s.t
        self.steady = s.steady
        self.unit = "" if data.target == "coefficient" else "N"
        self.tsr = time_since_reversal(s.t, s.v, s.starts)
        self.slip = _slip_since_reversal(s.dx, self.tsr)
        self.stage = data.stage
        self.log_index = data.log_index
        self.normal = np.abs(s.normal)
        kinds = [lg.kind for lg in data.logs]
        self.shaker = all(k == "shaker" for k in kinds)
        self.has_stages = not self.shaker and np.unique(self.stage).size > 1
        self.phase = self._phase() if self.shaker else None
        # typical time between reversals (half a stroke pair or half a vibration cycle)
        rev = np.flatnonzero(self.tsr == 0)
        gaps = np.diff(s.t[rev]) if rev.size > 2 else np.array([])
        gaps = gaps[gaps > 0]
        self.half_period = float(np.median(gaps)) if gaps.size else float(np.ptp(s.t) or 1.0)
        self.n_reversals = int(rev.size)
        self.tss, self.n_steps = time_since_velocity_step(s.t, s.v, s.starts)
        # every log a one-direction test (aotfit.logs.velocity): a zero where the noise
        # would have reversed a derived velocity is no reversal
        vel = [lg.provenance.get("velocity") or {} for lg in data.logs]
        self.one_direction = bool(vel) and all(d.get("one_direction") for d in vel)

    def _phase(self) -> np.ndarray:
        out = np.zeros_like(self.t)
        for i, lg in enumerate(self.data.logs):
            m = self.log_index == i
            f = float(lg.meta.get("frequency") or 0.0)
            if f > 0:
                out[m] = np.mod(self.t[m] * f, 1.0) * 360.0
        return out

    def stage_speed(self) -> dict[float, float]:
        return {st: float(np.median(self.speed[self.stage == st])) for st in np.unique(self.stage)}

    def load_groups(self) -> np.ndarray:
        """Group id per sample by normal load (rounded to 2 % steps)."""
        with np.errstate(divide="ignore"):
            q = np.round(np.log(np.maximum(self.normal, 1e-12)) / np.log(1.02))
        return q


#: a velocity step: the median speed of consecutive blocks changes by this factor
STEP_FACTOR = 1.5


def time_since_velocity_step(
    t: np.ndarray, v: np.ndarray, starts: np.ndarray, n_blocks: int = 200
) -> tuple[np.ndarray, int]:
    """Seconds since the last velocity step (since the log start before the first), and
    the number of steps.

    Each log is cut into ``n_blocks`` blocks of equal sample count; a step starts the
    block whose median speed differs from the previous block's by more than a factor
    :data:`STEP_FACTOR` (a reversal, speed through zero, is not a step in this sense:
    the blocks around it hold both directions' speeds).
    """
    out = np.empty_like(t)
    count = 0
    for i in range(len(starts) - 1):
        lo, hi = int(starts[i]), int(starts[i + 1])
        edges = np.linspace(lo, hi, min(n_blocks, hi - lo) + 1).astype(np.int64)
        med = np.array(
            [np.median(np.abs(v[a:b])) if b > a else 0.0 for a, b in zip(edges[:-1], edges[1:])]
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = med[1:] / med[:-1]
        jumps = np.flatnonzero((ratio > STEP_FACTOR) | (ratio < 1.0 / STEP_FACTOR)) + 1
        jumps = [j for j in jumps if j - 1 not in jumps]  # a step spread over two blocks
        count += len(jumps)
        last = np.full(hi - lo, lo, dtype=np.int64)
        for j in jumps:
            last[edges[j] - lo :] = edges[j]
        out[lo:hi] = t[lo:hi] - t[last]
    return out, count


def _slip_since_reversal(dx: np.ndarray, tsr: np.ndarray) -> np.ndarray:
    out = np.empty_like(dx)
    acc = 0.0
    for k in range(len(dx)):
        acc = 0.0 if tsr[k] == 0 else acc + abs(dx[k])
        out[k] = acc
    return out


def _speed_text(v: float) -> str:
    mm = v * 1e3
    return "0 mm/s" if abs(mm) < 1e-6 else f"{mm:.3g} mm/s"


def _time_text(t: float) -> str:
    if t < 1.0:
        return f"{t * 1e3:.3g} ms" if t < 0.1 else f"{t:.2g} s"
    return f"{t:.3g} s"


def _len_text(x: float) -> str:
    return f"{x * 1e6:.3g} µm" if x < 1e-3 else f"{x * 1e3:.3g} mm"


def _q(x: float, unit: str) -> str:
    return f"{x:+.3g} {unit}".rstrip()
