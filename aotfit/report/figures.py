"""Figures of the diagnosis results, drawn on matplotlib's Agg canvas (no pyplot state)."""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from aotfit.data import time_since_reversal

MAX_POINTS = 6000
COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _figure(w=9.0, h=3.6):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=90, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _thin(n: int) -> np.ndarray:
    return np.arange(0, n, max(1, int(math.ceil(n / MAX_POINTS))))


def kind_of(obj) -> str:
    """``"comparison"``, ``"diagnosis"`` or ``"explanation"``: the result's ``report_kind``
    (a class attribute, so that this package need not import :mod:`aotfit.diagnose`,
    whose results draw themselves with these functions)."""
    kind = getattr(obj, "report_kind", None)
    if kind not in ("comparison", "diagnosis", "explanation"):
        raise TypeError(f"no report for {type(obj).__name__}")
    return kind


def _fits_of(obj) -> list[tuple[str, Any]]:
    """(label, FitResult) pairs to draw, first = the reference model."""
    kind = kind_of(obj)
    if kind == "comparison":
        return [(m.model, m.fit) for m in obj.models]
    if kind == "diagnosis":
        out = [(obj.model, obj.base)]
        out += [(f.suggested_model, f.fit) for f in obj.findings[:2] if f.fit is not None]
        if obj.applied is not None and obj.applied.model not in [o[0] for o in out]:
            out.append((obj.applied.model, obj.applied))
        return out
    return [(d.model, d.base) for d in obj.diagnoses]


def _data_of(obj):
    return obj.diagnoses[0].data if kind_of(obj) == "explanation" else obj.data


def draw_measured(ax, data, fits):
    """Measured (grey points) and every model (lines) against elapsed time, on ``ax``."""
    t = _elapsed(data)
    idx = _thin(data.n)
    ax.plot(t[idx], data.y[idx], ".", ms=1.5, color="0.5", label="measured")
    for i, (label, res) in enumerate(fits):
        ax.plot(
            t[idx], (res.residuals + data.y)[idx], "-", lw=0.8, color=COLORS[i % 6], label=label
        )
    ax.set_xlabel("elapsed time [s]")
    ax.set_ylabel(_ylabel(data))
    ax.legend(fontsize=7, loc="best")
    ax.set_title("measured vs model")
    return ax


def fig_time(data, fits):
    fig = _figure(9.5, 5.4)
    gs = fig.add_gridspec(2, 2)
    draw_measured(fig.add_subplot(gs[0, :]), data, fits)
    bottom = [fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[1, 1])]
    t = _elapsed(data)
    # zoom 1: around the slowest-stage reversal (or the first reversal)
    tsr = time_since_reversal(data.series.t, data.series.v, data.series.starts)
    rev = np.flatnonzero((tsr == 0) & (np.arange(data.n) > 0))
    zooms = []
    if rev.size:
        k = rev[min(len(rev) - 1, len(rev) // 2)]
        dtm = float(np.median(np.diff(t[rev]))) if rev.size > 2 else float(np.ptp(t)) / 10
        zooms.append(("zoom on a reversal", k, 0.3 * dtm))
        zooms.append(("one cycle", k, 1.1 * dtm))
    else:
        zooms.append(("start", 0, float(np.ptp(t)) / 20))
        zooms.append(("end", data.n - 1, float(np.ptp(t)) / 20))
    for j, (title, k, half) in enumerate(zooms[:2]):
        ax = bottom[j]
        m = np.abs(t - t[k]) <= half
        ax.plot(t[m], data.y[m], ".", ms=2.5, color="0.5")
        for i, (label, res) in enumerate(fits):
            ax.plot(t[m], (res.residuals + data.y)[m], "-", lw=1.0, color=COLORS[i % 6])
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("elapsed time [s]")
    return fig


def _elapsed(data) -> np.ndarray:
    """Time along the concatenated logs (each log continues where the previous ended)."""
    t = data.series.t.copy()
    off = 0.0
    for lo, hi in data.series.segments():
        t[lo:hi] = t[lo:hi] - t[lo] + off
        off = t[hi - 1] + (t[hi - 1] - t[hi - 2] if hi - lo > 1 else 1.0)
    return t


def _ylabel(data) -> str:
    return "friction coefficient [-]" if data.target == "coefficient" else "friction force [N]"


def fig_stribeck(data, fits):
    """:func:`draw_stribeck` on its own figure."""
    fig = _figure(7.5, 4.2)
    draw_stribeck(fig.add_subplot(1, 1, 1), data, fits)
    return fig


def draw_stribeck(ax, data, fits):
    """Steady sliding levels |F|/N ± 2 SE per stage and direction, measured and modelled.

    The measured points and the models' points are means over the *same* sliding
    samples (:mod:`aotfit.steady`); each model's steady curve is drawn through them
    (forward; backward dotted where the model's two directions differ).
    """
    from aotfit.models import Series, parse_spec
    from aotfit.steady import group_levels, steady_groups

    v = data.series.v
    groups = steady_groups(data)
    for direction, marker in ((1, "o"), (-1, "s")):
        gs = [g for g in groups if g.direction == direction]
        if not gs:
            continue
        mu, err = group_levels(data, gs, data.y)
        ax.errorbar(
            [g.speed * 1e3 for g in gs],
            mu,
            yerr=err,
            fmt=marker,
            ms=4,
            color="k",
            mfc="none",
            label=f"measured, {'forward' if direction > 0 else 'backward'}",
        )
        for i, (label, res) in enumerate(fits):
            level, _ = group_levels(data, gs, res.residuals + data.y)
            ax.plot(
                [g.speed * 1e3 for g in gs],
                level,
                "x",
                ms=5,
                color=COLORS[i % 6],
                gid=f"model-{i}-{'forward' if direction > 0 else 'backward'}",
            )
    speed = np.abs(v)
    vmin = max(float(np.min(speed[speed > 0])) if np.any(speed > 0) else 1e-5, 1e-6)
    grid = np.geomspace(max(vmin, 1e-3 * speed.max()), speed.max(), 200)
    normal = np.abs(data.series.normal)
    n_ref = float(np.median(normal[normal > 0])) if np.any(normal > 0) else 1.0
    per_n = n_ref if data.target == "force" else 1.0
    for i, (label, res) in enumerate(fits):
        # the curve of the mean log: a replicate term (one level per log, mean 1) is left out
        model = parse_spec("+".join(t for t in res.model.split("+") if t != "replicate"))
        values = {k: v for k, v in res.values.items() if k in model.names}
        curves = []
        for direction in (1.0, -1.0):
            s = Series.from_segments(
                [
                    (
                        np.full_like(grid, np.median(data.series.t)),
                        direction * grid,
                        np.full_like(grid, n_ref),
                    )
                ],
                steady=True,
                v_eps=data.series.v_eps,
                n_ref=data.series.n_ref,
                per_normal=data.series.per_normal,
            )
            with np.errstate(all="ignore"):
                curves.append(np.abs(model.evaluate(values, s)) / per_n)
        if len(values) < len(res.values):
            label += " (mean replicate)"
        ax.plot(grid * 1e3, curves[0], "-", color=COLORS[i % 6], label=label)
        if np.nanmax(np.abs(curves[1] - curves[0])) > 5e-3 * np.nanmax(np.abs(curves[0])):
            ax.plot(grid * 1e3, curves[1], ":", color=COLORS[i % 6])
    ax.set_xscale("log")
    ax.set_xlabel("sliding speed [mm/s]")
    ax.set_ylabel("|F| / N [-]" if data.target == "force" else _ylabel(data))
    ax.set_title("steady sliding levels ± 2 SE (o, s) and the models (x, lines)")
    ax.legend(fontsize=7)
    return ax


def fig_hysteresis(data, fits):
    """:func:`draw_hysteresis` on its own figure."""
    fig = _figure(7.0, 4.6)
    draw_hysteresis(fig.add_subplot(1, 1, 1), data, fits)
    return fig


def draw_hysteresis(ax, data, fits):
    """Force against displacement over the last two cycles, measured and every model."""
    lg = data.logs[0]
    m = data.log_index == 0
    x = lg.x if lg.x is not None else np.cumsum(data.series.dx[m])
    f_hz = float(lg.meta.get("frequency") or 0.0)
    tt = data.series.t[m]
    sel = (tt >= tt.max() - 2.0 / f_hz) if f_hz > 0 else np.ones_like(tt, dtype=bool)
    ax.plot(x[sel] * 1e6, data.y[m][sel], ".", ms=2, color="0.5", label="measured")
    for i, (label, res) in enumerate(fits):
        ax.plot(
            x[sel] * 1e6,
            (res.residuals + data.y)[m][sel],
            "-",
            lw=1.0,
            color=COLORS[i % 6],
            label=label,
        )
    ax.set_xlabel("displacement [µm]")
    ax.set_ylabel(_ylabel(data))
    ax.set_title("force–displacement hysteresis (last two cycles)")
    ax.legend(fontsize=7)
    return ax


#: what :func:`draw_residuals` can put on the x axis
RESIDUAL_AXES = ("velocity", "time since reversal", "elapsed time")


def draw_residuals(ax, data, res, regions=(), against="velocity"):
    """Measured − model of ``res`` against velocity, time since reversal or elapsed time,
    the most concentrated failing region (``regions[0]``) in red."""
    e = -res.residuals
    idx = _thin(data.n)
    if against == "velocity":
        xv, xl = data.series.v * 1e3, "velocity [mm/s]"
    elif against == "time since reversal":
        xv = time_since_reversal(data.series.t, data.series.v, data.series.starts)
        xl = "time since reversal [s]"
    elif against == "elapsed time":
        xv, xl = _elapsed(data), "elapsed time [s]"
    else:
        raise ValueError(f"against must be one of {RESIDUAL_AXES}, got {against!r}")
    hot = _region_mask(data, regions[0]) if regions else None
    ax.plot(xv[idx], e[idx], ".", ms=1.5, color="0.4")
    if hot is not None:
        h = idx[hot[idx]]
        ax.plot(xv[h], e[h], ".", ms=1.5, color=COLORS[0], label=regions[0].region)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel(xl)
    if against == "time since reversal" and xv.max() > 0:
        ax.set_xscale("symlog", linthresh=max(1e-3, float(np.quantile(xv, 0.05)) or 1e-3))
    ax.set_ylabel("measured − model")
    if hot is not None:
        ax.legend(fontsize=7, loc="upper left")
    return ax


def fig_residuals(data, res, regions=()):
    fig = _figure(9.5, 3.4)
    axs = fig.subplots(1, 3, sharey=True)
    for ax, against in zip(axs, RESIDUAL_AXES):
        draw_residuals(ax, data, res, regions, against)
    for ax in axs[1:]:
        ax.set_ylabel("")
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    hot = bool(regions) and _region_mask(data, regions[0]) is not None
    fig.suptitle(
        f"residuals of {res.model}" + (" (failing region in red)" if hot else ""),
        fontsize=10,
    )
    return fig


def _region_mask(data, region):
    from aotfit.signatures import Features, partitions

    for name, regs in partitions(Features(data)):
        for label, m in regs:
            if label == region.region:
                return m
    return None


def fig_steps(ex):
    """:func:`draw_steps` on its own figure."""
    fig = _figure(7.5, 3.6)
    draw_steps(fig.add_subplot(1, 1, 1), ex)
    return fig


def draw_steps(ax, ex):
    """The rmse and CV rmse of every step of an explanation: the error falling."""
    x = np.arange(len(ex.steps))
    ax.plot(x, [s.rmse for s in ex.steps], "o-", label="rmse")
    ax.plot(x, [s.cv_rmse for s in ex.steps], "s--", label="cross-validated rmse")
    ax.set_xticks(x, [s.model for s in ex.steps], rotation=15, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("rmse")
    ax.set_title("watch the error fall")
    ax.legend(fontsize=8)
    return ax


def figures(obj) -> list[tuple[str, str, Any]]:
    """``(file stem, caption, Figure)`` for every figure of the report of ``obj``."""
    data = _data_of(obj)
    fits = _fits_of(obj)
    out = [
        (
            "time",
            "Measured vs model over time, with zooms on a reversal and one cycle",
            fig_time(data, fits),
        )
    ]
    kinds = {lg.kind for lg in data.logs}
    if "tribometer" in kinds or "curve" in kinds:
        out.append(("stribeck", "Stribeck curve", fig_stribeck(data, fits)))
    if "shaker" in kinds:
        out.append(
            ("hysteresis", "Force–displacement hysteresis loops", fig_hysteresis(data, fits))
        )
    regions = obj.where if kind_of(obj) == "diagnosis" else ()
    out.append(
        ("residuals", "Residuals of the first model", fig_residuals(data, fits[0][1], regions))
    )
    if kind_of(obj) == "explanation":
        out.append(("steps", "rmse and CV rmse of every step", fig_steps(obj)))
        for i, d in enumerate(obj.diagnoses[1:], start=1):
            out.append(
                (
                    f"residuals_step{i}",
                    f"Residuals after step {i}",
                    fig_residuals(data, d.base, d.where),
                )
            )
    return out


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def write_pngs(obj, folder: str | Path) -> list[Path]:
    """PNG-only mode: every figure of the report as ``folder/<stem>.png``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for stem, _, fig in figures(obj):
        p = folder / f"{stem}.png"
        p.write_bytes(_png(fig))
        out.append(p)
    return out
