"""How aotfit's results show themselves in a notebook: an HTML table (``_repr_html_``), a
short text (``__repr__``), a data frame with units in the column names (``to_pandas``)
and one panel of the report's figures on a given Axes (``.plot``).

:class:`~aotfit.identify.FitResult`, :class:`~aotfit.diagnose.Comparison`,
:class:`~aotfit.diagnose.Diagnosis` and :class:`~aotfit.diagnose.Explanation` call these;
the panels are the functions the HTML report draws with (:mod:`aotfit.report.figures`).
"""

from __future__ import annotations

import math
from typing import Any

from aotfit.htmlout import html_table

__all__ = ["KINDS", "plot", "fit_html", "fit_frame", "result_html", "result_frame", "short"]

#: the panels :func:`plot` draws: measured vs model, residuals (against velocity, time
#: since reversal or elapsed time), the Stribeck curve, hysteresis loops, the error fall
KINDS = ("measured", "residuals", "stribeck", "hysteresis", "steps")


def _num(x: Any, fmt: str = ".4g") -> str | None:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return None
    return format(x, fmt)


def _unit(target: str) -> str:
    return "N" if target in ("force", "force_level") else "-"


# --------------------------------------------------------------------------- figures
def plot(obj: Any, ax: Any = None, kind: str | None = None, against: str = "velocity") -> Any:
    """One panel of ``obj``'s report on ``ax`` (a new pyplot figure when None); the Axes.

    ``kind`` (default ``"steps"`` for an explanation, else ``"measured"``): one of
    :data:`KINDS`. ``against`` sets the residuals' x axis (``"velocity"``, ``"time since
    reversal"``, ``"elapsed time"``).
    """
    from aotfit.report.figures import (
        _data_of,
        _fits_of,
        draw_hysteresis,
        draw_measured,
        draw_residuals,
        draw_steps,
        draw_stribeck,
        kind_of,
    )

    report = kind_of(obj)
    kind = kind or ("steps" if report == "explanation" else "measured")
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if kind == "steps" and report != "explanation":
        raise ValueError("kind 'steps' is the error fall of an explanation (aotfit explain)")
    if ax is None:
        import matplotlib.pyplot as plt

        size = {"measured": (9, 3.6), "residuals": (7, 3.6)}.get(kind, (7, 4.2))
        ax = plt.figure(figsize=size, layout="constrained").add_subplot()
    if kind == "steps":
        return draw_steps(ax, obj)
    data, fits = _data_of(obj), _fits_of(obj)
    if kind == "measured":
        return draw_measured(ax, data, fits)
    if kind == "stribeck":
        return draw_stribeck(ax, data, fits)
    if kind == "hysteresis":
        if not any(lg.kind == "shaker" for lg in data.logs):
            raise ValueError("kind 'hysteresis' needs a shaker log")
        return draw_hysteresis(ax, data, fits)
    regions = obj.where if report == "diagnosis" else ()
    draw_residuals(ax, data, fits[0][1], regions, against)
    ax.set_title(f"residuals of {fits[0][0]}", fontsize=10)
    return ax


# --------------------------------------------------------------------------- a fit
def fit_frame(res: Any):
    """One row per parameter: value, standard error, relative error, unit, bound flag."""
    import pandas as pd

    at = {b["param"]: b.get("side") for b in res.at_bound}
    rows = []
    for name, p in res.params.items():
        rel = abs(p.stderr / p.value) if p.stderr is not None and p.value else None
        rows.append(
            {
                "param": name,
                "value": p.value,
                "stderr": p.stderr,
                "rel_stderr [-]": rel,
                "unit": p.unit,
                "varied": p.vary,
                "at_bound": at.get(name),
            }
        )
    return pd.DataFrame.from_records(rows).set_index("param")


def fit_html(res: Any) -> str:
    """The parameters ± standard error with their units and flags, the metrics, warnings."""
    at = {b["param"]: f"at its {b.get('side')} bound" for b in res.at_bound}
    rows = [
        (name, _num(p.value), _num(p.stderr, ".2g"), p.unit, "" if p.vary else "fixed",
         at.get(name, ""))
        for name, p in res.params.items()
    ]  # fmt: skip
    m = res.metrics
    u = _unit(res.target)
    cap = (
        f"fit {res.model} to {len(res.logs)} log(s): rmse {_num(m.get('rmse'))} {u}, "
        f"nrmse {_num(m.get('nrmse'), '.3g')}, BIC {_num(m.get('bic'), '.1f')}"
        + ("" if res.success else f" — not converged: {res.message}")
    )
    return html_table(["parameter", "value", "stderr", "unit", "", "flag"], rows, cap, res.warnings)


# --------------------------------------------------------------------------- results
def result_frame(obj: Any):
    """A diagnosis: one row per candidate effect (the candidate table); a comparison: one
    row per model; an explanation: one row per step. Units in the column names."""
    import pandas as pd

    from aotfit.report.figures import kind_of

    kind = kind_of(obj)
    if kind == "diagnosis":
        u = _unit(obj.base.target if obj.base is not None else "force")
        rows = [
            {
                "effect": c["effect"],
                "tested": c["tested"],
                "counted": c["counted"],
                "delta_bic [-]": c.get("delta_bic"),
                f"rmse_after [{u}]": c.get("rmse_after"),
                f"cv_rmse_after [{u}]": c.get("cv_rmse_after"),
                "reason": c.get("reason"),
                "evidence": c.get("evidence"),
            }
            for c in obj.candidates()
        ]
        return pd.DataFrame.from_records(rows).set_index("effect")
    if kind == "comparison":
        rows = [
            {"model": s.model, "k": s.k, "delta_bic [-]": obj.delta_bic(s.model)}
            | {f"{k} [-]" if k in ("nrmse", "r2", "aic", "bic") else k: v
               for k, v in s.metrics.items()}
            for s in obj.models
        ]  # fmt: skip
        return pd.DataFrame.from_records(rows).set_index("model")
    rows = [
        {"step": i, "model": s.model, "k": s.k, "rmse": s.rmse, "cv_rmse": s.cv_rmse,
         "delta_bic [-]": s.delta_bic, "added": s.added, "evidence": s.evidence}
        for i, s in enumerate(obj.steps)
    ]  # fmt: skip
    return pd.DataFrame.from_records(rows).set_index("step")


def result_html(obj: Any) -> str:
    """The result's table and its verdict (no script)."""
    from aotfit.report.figures import kind_of

    kind = kind_of(obj)
    if kind == "diagnosis":
        rows = []
        for c in obj.candidates():
            cv = c.get("cv_gain")
            rows.append((
                c["effect"],
                "yes" if c["counted"] else ("no" if c["tested"] else "not tested"),
                _num(c.get("delta_bic"), ".1f"),
                _num(c.get("rmse_after")),
                None if cv is None else f"{-cv:+.1%}",
                c.get("reason") or c.get("evidence") or "",
            ))  # fmt: skip
        m = obj.metrics
        cap = f"diagnosis of {obj.model}: rmse {_num(m.get('rmse'))}, verdict: {obj.verdict}" + (
            f" → {obj.suggested_model}" if obj.suggested_model != obj.model else ""
        )
        where = [f"where it fails: {r.sentence()}" for r in obj.where[:2]]
        return html_table(
            ["effect", "counted", "ΔBIC", "rmse after", "CV rmse change", "why / evidence"],
            rows, cap, [*where, *obj.warnings],
        )  # fmt: skip
    if kind == "comparison":
        rows = [
            (s.model, s.k, _num(s.metrics.get("rmse")), _num(s.metrics.get("bic"), ".1f"),
             _num(obj.delta_bic(s.model), ".1f"), "best" if s.model == obj.best else "")
            for s in obj.models
        ]  # fmt: skip
        return html_table(["model", "k", "rmse", "BIC", "ΔBIC", ""], rows, "comparison")
    rows = [
        (s.model, s.k, _num(s.rmse), _num(s.cv_rmse), _num(s.delta_bic, ".1f"), s.added or "")
        for s in obj.steps
    ]
    cap = f"explain: {obj.final_model}, verdict: {obj.verdict}"
    return html_table(["model", "k", "rmse", "CV rmse", "ΔBIC", "added"], rows, cap)


def short(obj: Any) -> str:
    """A line that fits a screen."""
    from aotfit.report.figures import kind_of

    kind = kind_of(obj)
    if kind == "diagnosis":
        counted = [c["effect"] for c in obj.candidates() if c["counted"]]
        return (
            f"Diagnosis({obj.model}: {obj.verdict}; rmse {_num(obj.metrics.get('rmse'))}; "
            f"counted: {', '.join(counted) or 'none'})"
        )
    if kind == "comparison":
        return f"Comparison({len(obj.models)} models, best {obj.best})"
    return (
        f"Explanation({' → '.join(s.model for s in obj.steps)}; {obj.verdict}; rmse "
        f"{_num(obj.steps[0].rmse)} → {_num(obj.steps[-1].rmse)})"
    )
