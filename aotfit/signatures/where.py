"""*Where* a fitted model fails: the squared error broken down by region (velocity stage or
band, sliding direction, time and slip since the last reversal, the start of each log,
phase of the vibration cycle, elapsed test time, log, normal load), and the replicate
scatter between logs."""

from __future__ import annotations

from pathlib import Path


import numpy as np

from aotfit.data import FitData
from aotfit.signatures.features import (
    LIFT,
    Features,
    Region,
    _len_text,
    _speed_text,
    _time_text,
)


# ---------------------------------------------------------------------------- where it fails
def partitions(f: Features) -> list[tuple[str, list[tuple[str, np.ndarray]]]]:
    """The breakdowns of the samples into named regions (masks)."""
    out: list[tuple[str, list[tuple[str, np.ndarray]]]] = []
    if f.has_stages:
        regs = [
            (f"velocity stage {st:g} ({_speed_text(sp)})", f.stage == st)
            for st, sp in f.stage_speed().items()
        ]
    else:
        edges = np.unique(np.quantile(f.speed, np.linspace(0, 1, 6)))
        idx = np.clip(np.searchsorted(edges, f.speed, side="right") - 1, 0, len(edges) - 2)
        regs = [
            (f"speeds {_speed_text(edges[i])}–{_speed_text(edges[i + 1])}", idx == i)
            for i in range(len(edges) - 1)
        ]
    out.append(("velocity", regs))
    out.append(
        (
            "direction",
            [("forward sliding (v > 0)", f.v > 0), ("backward sliding (v < 0)", f.v <= 0)],
        )
    )
    if not f.steady and f.n_reversals > 2 and not f.one_direction:
        tau = 0.1 * f.half_period
        out.append(
            (
                "reversal",
                [
                    (f"the first {_time_text(tau)} after each reversal", f.tsr < tau),
                    (
                        f"{_time_text(tau)}–{_time_text(3 * tau)} after each reversal",
                        (f.tsr >= tau) & (f.tsr < 3 * tau),
                    ),
                    (f"more than {_time_text(3 * tau)} after a reversal", f.tsr >= 3 * tau),
                ],
            )
        )
        stroke = (
            float(np.median(f.slip[f.tsr > 0.9 * f.half_period]))
            if np.any(f.tsr > 0.9 * f.half_period)
            else float(np.max(f.slip))
        )
        if stroke > 0:
            out.append(
                (
                    "slip",
                    [
                        (
                            f"the first {_len_text(0.05 * stroke)} of slip after each reversal",
                            f.slip < 0.05 * stroke,
                        ),
                        (
                            f"slip {_len_text(0.05 * stroke)}–{_len_text(0.25 * stroke)}"
                            " after a reversal",
                            (f.slip >= 0.05 * stroke) & (f.slip < 0.25 * stroke),
                        ),
                    ],
                )
            )
    if not f.steady:
        start = _startup_mask(f)
        if start is not None:
            mask, span = start
            out.append(
                (
                    "start",
                    [
                        (f"the first {_time_text(span)} of each log (the start-up)", mask),
                        (f"after the first {_time_text(span)} of each log", ~mask),
                    ],
                )
            )
    if f.phase is not None:
        out.append(
            (
                "phase",
                [
                    (
                        f"phase {a}–{a + 45}° of the vibration cycle",
                        (f.phase >= a) & (f.phase < a + 45),
                    )
                    for a in range(0, 360, 45)
                ],
            )
        )
    if not f.steady:
        edges = np.linspace(f.t.min(), f.t.max(), 6)
        idx = np.clip(np.searchsorted(edges, f.t, side="right") - 1, 0, 4)
        out.append(
            (
                "time",
                [(f"test time {edges[i]:.3g}–{edges[i + 1]:.3g} s", idx == i) for i in range(5)],
            )
        )
    if len(f.data.logs) > 1:
        out.append(
            (
                "log",
                [
                    (f"log {Path(lg.path).name}", f.log_index == i)
                    for i, lg in enumerate(f.data.logs)
                ],
            )
        )
    groups = f.load_groups()
    if np.unique(groups).size > 1:
        regs = []
        for g in np.unique(groups):
            m = groups == g
            regs.append((f"normal load {np.median(f.normal[m]):.3g} N", m))
        out.append(("load", regs))
    return out


def _startup_mask(f: Features) -> tuple[np.ndarray, float] | None:
    """Samples of the start-up of each log: the first two half-periods (stroke or
    vibration), at most a tenth of the log; None when that would be the whole log."""
    t_log = np.zeros_like(f.t)
    for i in np.unique(f.log_index):
        m = f.log_index == i
        t_log[m] = f.t[m] - f.t[m].min()
    duration = float(np.median([np.ptp(t_log[f.log_index == i]) for i in np.unique(f.log_index)]))
    span = min(2.0 * f.half_period, 0.1 * duration)
    if not span > 0:
        return None
    return t_log < span, span


def where(
    data: FitData, residual: np.ndarray, *, features: Features | None = None, max_regions: int = 8
) -> list[Region]:
    """Regions that carry clearly more than their share of the squared error, largest first.

    From every breakdown, the region with the highest ratio of error share to
    sample share is kept when that ratio is at least :data:`LIFT`; the list is
    sorted by error share. When no region stands out, the single most
    concentrated one is returned so that the answer is never empty.
    """
    f = features or Features(data)
    r2 = np.asarray(residual, dtype=float) ** 2
    total = float(r2.sum()) or 1.0
    n = len(r2)
    best: list[tuple[float, Region]] = []
    for name, regs in partitions(f):
        cands = []
        for label, m in regs:
            cnt = int(np.count_nonzero(m))
            if cnt == 0 or cnt == n:
                continue
            share = float(r2[m].sum()) / total
            frac = cnt / n
            reg = Region(label, share, float(np.sqrt(r2[m].mean())), frac, name)
            cands.append((share / frac, reg))
        if cands:
            best.append(max(cands, key=lambda c: c[0]))
    hot = [r for lift, r in best if lift >= LIFT]
    scatter = replicate_scatter(f, np.asarray(residual, dtype=float))
    if scatter is not None:
        hot.append(scatter)
    if not hot and best:
        hot = [max(best, key=lambda c: c[0])[1]]
    return sorted(hot, key=lambda r: -r.share)[:max_regions]


#: per-log level differences are reported when they carry this share of the squared error
SCATTER_SHARE = 0.2


def replicate_scatter(f: Features, residual: np.ndarray) -> Region | None:
    """Differences in level between the logs (replicate scatter), when they matter.

    The part of the squared error that per-log (and, with stages, per-log-and-stage)
    mean residuals explain. No term of a model shared by all logs can remove it,
    and with whole logs held out it dominates the cross-validated rmse; a finding
    can then improve the fit of every log (ΔBIC) yet hardly the prediction of an
    unseen one.
    """
    if len(f.data.logs) < 2:
        return None
    total = float(np.dot(residual, residual)) or 1.0
    # a level difference is odd in v: group by log, stage and sliding direction
    stage = np.round(f.stage).astype(np.int64) if f.has_stages else 0
    key = (f.log_index * 100_000 + stage) * 2 + (f.sgn > 0)
    _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    means = np.bincount(inv, weights=residual) / counts
    # what remains of those means once the groups are pooled over the logs is misfit of
    # the shared model, not scatter between the logs
    pooled_key = stage * 2 + (f.sgn > 0)
    _, pinv, pcounts = np.unique(pooled_key, return_inverse=True, return_counts=True)
    pooled = np.bincount(pinv, weights=residual) / pcounts
    between = means[inv] - pooled[pinv]
    share = float(np.dot(between, between)) / total
    if share < SCATTER_SHARE:
        return None
    odd = residual * f.sgn
    per_log = np.bincount(f.log_index, weights=odd) / np.bincount(f.log_index)
    level = float(np.mean(np.abs(f.data.y))) or 1.0
    spread = float(np.ptp(per_log))
    return Region(
        f"friction-level differences between the logs (replicate scatter: the "
        f"logs' mean residual along the sliding direction spans {spread:.3g} "
        f"{f.unit}, {100 * spread / level:.1f} % of the mean friction; no term "
        "shared by the logs removes it, and with whole logs held out it weighs on "
        "the cross-validated rmse)",
        share,
        float(np.sqrt(np.mean(between**2))),
        1.0,
        "logs",
    )
