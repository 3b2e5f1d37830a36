"""From logs to the arrays a fit works on: target, weights, blocks for cross-validation.

The *target* of a fit is one of

``force``
    the friction force [N], when every log carries a force and a normal force
    (a column, or ``normal_load`` metadata); the parameters are coefficients;
``coefficient``
    the friction coefficient [-] (curve logs, coefficient-only tribometer logs).
    When every log also carries its normal force (a ``normal_force`` column, or
    ``normal_load``), the model sees it and predicts F/N (``Series.per_normal``): a
    load sweep tested for ``load_exponent`` as μ = mu·(N/N_ref)^(β−1), the
    residuals still in μ; without a load the model sees N = 1 (the same μ
    whenever ``load_exponent`` is absent);
``force_level``
    the friction force [N] of logs that carry no normal force at all (a band-brake
    damper, a robot joint, a rig without a load cell). The model sees N = 1, so
    its friction "coefficients" (``mu_c``, ``mu_s``, …) are force levels in N and
    its force-like parameters are as fitted. Nothing invents a normal force; give
    a known constant with ``--normal-load`` to fit coefficients instead.

Mixing targets in one fit is refused.

Initial state: a fit of raw samples starts every segment's dynamic state at the
measured force of its first sample (:meth:`aotfit.models.Series.with_start_forces`),
so a log that starts from rest (F = 0) is fitted from rest; the same holds for
the new segments of cross-validation folds and of the swarm's windows.

Modes
-----
raw
    Every sample of every log (the default for tribometer and shaker logs).
stages
    Per-stage steady means of tribometer logs (``--stages``). Rule: within a
    stage, a sample is *steady* when its speed is within 5 % of the stage's
    plateau speed (the median speed of the stage) and at least 20 % of the
    stage's median stroke duration has passed since the last reversal. The
    steady samples are averaged per stage and sliding direction into one point
    (mean force, mean velocity, mean normal force, standard error); the model
    is evaluated at its steady state.
curve
    Curve logs are steady data already.

Blocks (for blocked cross-validation): whole velocity stages for tribometer
logs, whole vibration cycles for shaker logs, one block per point for curves;
several logs are held out whole when there are at least three logs
(``block``). ``inner_block`` always holds the blocks within the logs: a model
with one level per log (the ``replicate`` term) is cross-validated on those,
since a held-out log's own level cannot be predicted from the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aotfit.errors import FitInputError
from aotfit.logs import CANONICAL_COLUMNS, Log
from aotfit.models import Series, velocity_resolution


@dataclass(frozen=True, eq=False)
class FitData:
    """Everything a fit needs from its logs (SI arrays, one entry per sample)."""

    series: Series
    y: np.ndarray  # measured friction force [N] or coefficient [-]
    w: np.ndarray  # residual weights (1 unless standard errors are known)
    target: str  # "force" | "coefficient" | "force_level"
    mode: str  # "raw" | "stages" | "curve"
    log_index: np.ndarray  # which log each sample comes from
    stage: np.ndarray  # stage number per sample (0 where unknown)
    block: np.ndarray  # cross-validation block id per sample
    logs: tuple[Log, ...]
    inner_block: np.ndarray | None = None  # blocks within the logs (never whole logs)
    #: per log: the columns it carries that this fit does not use -> why (see unused_columns)
    unused: tuple[dict[str, str], ...] = ()

    def __post_init__(self) -> None:
        if self.inner_block is None:
            object.__setattr__(self, "inner_block", self.block)

    @property
    def n(self) -> int:
        return len(self.y)

    @property
    def kinds(self) -> set[str]:
        return {lg.kind for lg in self.logs}

    @property
    def n_logs(self) -> int:
        return len(self.logs)

    def subset(self, mask: np.ndarray) -> "FitData":
        """The samples where ``mask`` holds; new segments start at their measured force."""
        mask = np.asarray(mask, dtype=bool)
        series = self.series.subset(mask)
        if not series.steady:
            series = series.with_start_forces(self.y[mask])
        return FitData(
            series,
            self.y[mask],
            self.w[mask],
            self.target,
            self.mode,
            self.log_index[mask],
            self.stage[mask],
            self.block[mask],
            self.logs,
            self.inner_block[mask],
            self.unused,
        )

    def decimate(self, max_samples: int) -> "FitData":
        """Every m-th sample so that at most ``max_samples`` remain (static models only)."""
        if self.n <= max_samples:
            return self
        m = int(np.ceil(self.n / max_samples))
        mask = np.zeros(self.n, dtype=bool)
        mask[::m] = True
        return self.subset(mask)

    def windows(self, max_samples: int, n_windows: int = 8) -> "FitData":
        """``n_windows`` contiguous blocks spread evenly over the data, ``max_samples`` in all.

        For models with a state (Dahl, LuGre, rate-and-state), which every-m-th-sample
        thinning would break: inside a block the sample sequence is intact, and the
        state restarts at each block's first sample (steady sliding), as at the start of
        a log.
        """
        if self.n <= max_samples:
            return self
        width = max(max_samples // n_windows, 2)
        starts = np.linspace(0, self.n - width, n_windows).astype(np.int64)
        mask = np.zeros(self.n, dtype=bool)
        for lo in starts:
            mask[lo : lo + width] = True
        return self.subset(mask)


def target_of(log: Log) -> str:
    """``force``, ``coefficient`` or ``force_level`` (see the module docstring)."""
    if log.kind != "curve" and log.friction is not None and log.normal is not None:
        return "force"
    if log.kind == "curve" or "friction_coefficient" in log.columns:
        return "coefficient"
    return "force_level"


def _target_of(logs: list[Log]) -> str:
    targets = [target_of(lg) for lg in logs]
    if len(set(targets)) == 1:
        return targets[0]
    words = {
        "force": "force with a normal force",
        "coefficient": "coefficient",
        "force_level": "force, no normal force",
    }
    names = ", ".join(f"{lg.path} ({words[t]})" for lg, t in zip(logs, targets))
    raise FitInputError(
        "cannot fit logs of different kinds of target together: "
        + names
        + "; give the logs without a normal force one with --normal-load"
    )


def _cycle_blocks(log: Log) -> np.ndarray:
    """Block id per sample: vibration cycles (shaker) or stages/strokes (tribometer)."""
    if log.kind == "shaker":
        f = log.meta.get("frequency")
        if f:
            return np.floor((log.t - log.t[0]) * float(f)).astype(np.int64)
        return _reversal_blocks(log.v, per=2)
    if log.stage is not None:
        return np.asarray(np.round(log.stage), dtype=np.int64)
    return _reversal_blocks(log.v, per=max(2, int(np.ceil(_n_reversals(log.v) / 10))))


def _n_reversals(v: np.ndarray) -> int:
    s = np.sign(v)
    s = s[s != 0]
    return int(np.count_nonzero(np.diff(s)))


def _reversal_blocks(v: np.ndarray, per: int) -> np.ndarray:
    s = np.sign(v)
    for i in range(1, len(s)):  # carry the sign through exact zeros
        if s[i] == 0:
            s[i] = s[i - 1]
    rev = np.concatenate([[0], np.cumsum(np.diff(s) != 0)])
    return (rev // per).astype(np.int64)


def time_since_reversal(t: np.ndarray, v: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Seconds since the velocity last changed sign (since the log start before the first)."""
    out = np.empty_like(t)
    for i in range(len(starts) - 1):
        lo, hi = int(starts[i]), int(starts[i + 1])
        s = np.sign(v[lo:hi])
        flips = np.flatnonzero(np.diff(s) != 0) + 1
        last = np.zeros(hi - lo, dtype=np.int64)
        last[flips] = flips
        last = np.maximum.accumulate(last)
        tt = t[lo:hi]
        out[lo:hi] = tt - tt[last]
    return out


def unused_columns(log: Log, target: str, per_normal: bool) -> dict[str, str]:
    """The columns of ``log`` a fit with this target does not use, each with the reason.

    Used: the velocity (and the position or displacement it was derived from; a shaker's
    displacement, which the report's loops draw), ``time``, ``stage``, the friction the
    target takes (``friction_force``, or ``friction_coefficient`` for a coefficient
    target), the normal force where the model sees it, and a curve's
    ``friction_coefficient_std`` and ``n`` (its weights). Everything else a log carries
    is named, so that no column is dropped without a word.
    """
    used = {"velocity", "time", "stage"}
    if log.kind == "shaker":
        used.add("displacement")
    elif log.velocity_derived:
        used.add("position")
    used.add("friction_coefficient" if target == "coefficient" else "friction_force")
    if target == "force" or per_normal:
        used.add("normal_force")
    if log.kind == "curve" and "friction_coefficient_std" in log.columns:
        used |= {"friction_coefficient_std", "n"}
    out = {}
    for name in log.columns:
        if name in used:
            continue
        if name not in CANONICAL_COLUMNS:
            out[name] = "no canonical name: map it with --column or a profile if it is one"
        elif name == "normal_force":
            out[name] = "the other logs of the fit carry no normal force"
        elif name in ("friction_force", "friction_coefficient"):
            kept = "friction_coefficient" if target == "coefficient" else "friction_force"
            out[name] = f"the fit takes {kept}"
        elif name in ("position", "displacement"):
            out[name] = "the log has a velocity column"
        else:
            out[name] = f"not used by a fit of {log.kind} logs"
    return out


def _known_load(logs: list[Log], target: str) -> bool:
    """Coefficient logs that all carry a normal force: the model sees it (per_normal)."""
    return target == "coefficient" and all(lg.normal is not None for lg in logs)


def _stage_means(log: Log, target: str, per_normal: bool = False) -> dict[str, np.ndarray]:
    if log.kind != "tribometer" or log.stage is None:
        raise FitInputError(f"{log.path}: --stages needs a tribometer log with a stage column")
    y_all = log.mu if target == "coefficient" else log.friction
    normal = log.normal if target == "force" or per_normal else np.ones(log.n_rows)
    starts = np.array([0, log.n_rows])
    tsr = time_since_reversal(log.t, log.v, starts)
    out = {k: [] for k in ("v", "y", "normal", "sem", "stage", "t")}
    for st in np.unique(log.stage):
        in_stage = log.stage == st
        speed = np.abs(log.v[in_stage])
        plateau = float(np.median(speed))
        strokes = _reversal_blocks(log.v[in_stage], per=1)
        n_strokes = max(1, int(strokes.max()) + 1)
        stroke_time = (log.t[in_stage][-1] - log.t[in_stage][0]) / n_strokes
        steady = (np.abs(speed - plateau) <= 0.05 * plateau) & (tsr[in_stage] >= 0.2 * stroke_time)
        for direction in (1.0, -1.0):
            sel = steady & (np.sign(log.v[in_stage]) == direction)
            if np.count_nonzero(sel) < 3:
                continue
            yy = y_all[in_stage][sel]
            out["v"].append(float(np.mean(log.v[in_stage][sel])))
            out["y"].append(float(np.mean(yy)))
            out["normal"].append(float(np.mean(normal[in_stage][sel])))
            out["sem"].append(float(np.std(yy, ddof=1) / np.sqrt(len(yy))))
            out["stage"].append(float(st))
            out["t"].append(float(np.mean(log.t[in_stage][sel])))
    if len(out["v"]) < 2:
        raise FitInputError(f"{log.path}: fewer than two steady stage means (--stages)")
    return {k: np.asarray(v) for k, v in out.items()}


def joint_velocity_resolution(segments) -> float:
    """v_eps of a joint fit [m/s]: the finest of the logs' own velocity resolutions.

    :func:`aotfit.models.velocity_resolution` of all samples at once would be at least
    1e-4 of the fastest log's top speed: a log at 300 mm/s fitted with logs from
    0.1 mm/s would blur the sign of their slowest stage by 4 % (0.03 mm/s against
    0.1 mm/s), more than their noise. Each log resolves its own velocity; the
    smoothing of the sign must not be coarser than the finest of them.
    """
    return min(velocity_resolution(np.asarray(v, dtype=float)) for _, v, _ in segments)


def rig_stiffness(logs: list[Log]) -> float:
    """The rig stiffness k [1/m] the logs give (metadata ``stiffness``), 0 when none does.

    It couples rate-and-state to the load point (:mod:`aotfit.models.ratestate`); logs
    fitted together must agree on it.
    """
    values = {
        float(lg.meta["stiffness"]) for lg in logs if isinstance(lg.meta.get("stiffness"), float)
    }
    if len(values) > 1:
        raise FitInputError(
            "the logs give different rig stiffnesses ("
            f"{', '.join(f'{v:g}' for v in sorted(values))}"
            " 1/m): fit them apart, or give one stiffness"
        )
    if values and len(values) == 1 and any("stiffness" not in lg.meta for lg in logs):
        raise FitInputError("some logs give a rig stiffness and some do not: fit them apart")
    return values.pop() if values else 0.0


def prepare(logs: list[Log] | tuple[Log, ...], *, stages: bool = False) -> FitData:
    """Arrays for a (joint) fit of ``logs``.

    Raises
    ------
    FitInputError
        No logs, mixed force/coefficient targets, ``stages`` on logs without stages.
    """
    logs = list(logs)
    if not logs:
        raise FitInputError("no logs to fit")
    target = _target_of(logs)
    per_normal = _known_load(logs, target)
    steady = stages or all(lg.kind == "curve" for lg in logs)
    if any(lg.kind == "curve" for lg in logs) and not steady:
        raise FitInputError(
            "curve logs can only be fitted together with other curve logs or --stages"
        )
    segs, ys, ws, li, stg, blk, inner = [], [], [], [], [], [], []
    block_offset = 0
    whole_log_blocks = len(logs) >= 3
    for i, lg in enumerate(logs):
        if stages and lg.kind == "tribometer":
            m = _stage_means(lg, target, per_normal)
            segs.append((m["t"], m["v"], m["normal"]))
            ys.append(m["y"])
            sem = m["sem"]
            ws.append(1.0 / np.maximum(sem, 1e-12 + 1e-3 * np.median(sem)))
            stg.append(m["stage"])
            b = np.round(m["stage"]).astype(np.int64)
        elif lg.kind == "curve":
            mu = lg.mu
            normal = lg.normal if per_normal else np.ones(lg.n_rows)
            segs.append((np.arange(lg.n_rows, dtype=float), lg.v, normal))
            ys.append(mu)
            std = lg.columns.get("friction_coefficient_std")
            cnt = lg.columns.get("n")
            if std is not None:
                sem = std / np.sqrt(cnt if cnt is not None else 1.0)
                ws.append(1.0 / np.maximum(sem, 1e-12 + 1e-3 * np.median(sem)))
            else:
                ws.append(np.ones(lg.n_rows))
            stg.append(np.zeros(lg.n_rows))
            b = np.arange(lg.n_rows, dtype=np.int64)
        else:
            normal = lg.normal if target == "force" or per_normal else np.ones(lg.n_rows)
            segs.append((lg.t, lg.v, normal))
            ys.append(lg.mu if target == "coefficient" else lg.friction)
            ws.append(np.ones(lg.n_rows))
            stg.append(lg.stage if lg.stage is not None else np.zeros(lg.n_rows))
            b = _cycle_blocks(lg)
        n_i = len(ys[-1])
        li.append(np.full(n_i, i, dtype=np.int64))
        b = b - b.min()
        inner.append(b + block_offset)
        block_offset += int(b.max()) + 1
        blk.append(np.full(n_i, i, dtype=np.int64) if whole_log_blocks else inner[-1])
    w = np.concatenate(ws)
    w = w / np.mean(w)
    series = Series.from_segments(
        segs,
        steady=steady,
        v_eps=joint_velocity_resolution(segs),
        per_normal=per_normal,
        stiffness=rig_stiffness(logs),
    )
    y = np.concatenate(ys).astype(float)
    if not steady:
        series = series.with_start_forces(y)
    return FitData(
        series,
        y,
        w,
        target,
        "stages" if stages else ("curve" if steady else "raw"),
        np.concatenate(li),
        np.concatenate(stg).astype(float),
        np.concatenate(blk),
        tuple(logs),
        np.concatenate(inner),
        tuple(unused_columns(lg, target, per_normal) for lg in logs),
    )
