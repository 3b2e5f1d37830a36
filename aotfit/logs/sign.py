"""Which way the friction force points: the positive-work share and the ``auto`` sign rule.

aotkit's convention (``docs/log-format.md``, *Sign rule*): the friction force is
signed like the sliding velocity, F·v > 0. It is the force the drive needs to keep
the specimen moving; the friction on the specimen is its negative. A log that
records the force the other way round (the friction acting on the specimen, as
FrictionModels.jl's example does) has F·v < 0 while sliding: read in aotkit's
convention its friction would do *positive* work on the moving specimen.

``positive_work_share`` is the share of the sliding power |F·v| carried by samples
with F·v < 0. Sliding samples are those with |v| > max(3 σ_v, 5 % of the 99th
percentile of |v|), σ_v a robust noise estimate of v (the median absolute
deviation of its first differences, / 0.6745 / √2; zero for curve logs, whose rows
are stages, not samples in time). Rule ``auto``: flip when the share exceeds
:data:`FLIP_ABOVE`; between :data:`AMBIGUOUS_FROM` and it, keep the log as recorded
and flag it as ambiguous. The thresholds sit between what
``scripts/measure_sign_shares.py`` measures for correctly signed logs (at most 0.40,
a Dahl log with pre-sliding 3 times its amplitude) and for the shared real file
(0.82).
"""

from __future__ import annotations

import numpy as np

FLIP_ABOVE = 0.6
AMBIGUOUS_FROM = 0.4


def velocity_noise(v: np.ndarray) -> float:
    """Robust noise estimate σ_v of a sampled velocity [m/s] (MAD of first differences)."""
    if v.size < 3:
        return 0.0
    d = np.diff(v)
    return float(np.median(np.abs(d - np.median(d)))) / 0.6745 / np.sqrt(2.0)


def sliding(v: np.ndarray, time_series: bool = True) -> np.ndarray:
    """Mask of the samples that clearly slide: |v| > max(3 σ_v, 0.05 P99 |v|)."""
    speed = np.abs(v)
    if speed.size == 0:
        return np.zeros(0, dtype=bool)
    sigma = velocity_noise(v) if time_series else 0.0
    return speed > max(3.0 * sigma, 0.05 * float(np.percentile(speed, 99)))


def positive_work_share(v: np.ndarray, f: np.ndarray, time_series: bool = True) -> float | None:
    """Share of the sliding power |F v| in samples with F·v < 0; None if nothing slides.

    ``positive_work_share(v, -f) == 1 - positive_work_share(v, f)`` whenever the
    sliding power is not zero.
    """
    v = np.asarray(v, dtype=np.float64)
    f = np.asarray(f, dtype=np.float64)
    mask = sliding(v, time_series)
    power = f[mask] * v[mask]
    total = float(np.sum(np.abs(power)))
    if not mask.any() or not total > 0 or not np.isfinite(total):
        return None
    return min(1.0, max(0.0, float(np.sum(-power[power < 0])) / total))


def decide(mode: str, share: float | None) -> tuple[bool, bool]:
    """``(flipped, ambiguous)`` under sign rule `mode` for a positive-work share."""
    if mode == "flip":
        return True, False
    if mode == "as-is" or share is None:
        return False, False
    if share > FLIP_ABOVE:
        return True, False
    return False, share >= AMBIGUOUS_FROM
