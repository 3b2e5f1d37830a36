"""The self-contained HTML report: tables and the figures embedded as base64 PNG."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from aotfit.report.figures import _data_of, _fits_of, _png, figures, kind_of
from aotfit.report.text import _f

_CSS = """body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;
font-size:90%;text-align:right}th{background:#eee}td.l{text-align:left}img{max-width:100%}
.warn{color:#a40}.ok{color:#070}.bad{color:#a00}"""


def _table(head, rows) -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in head)
    body = "".join(
        "<tr>"
        + "".join(
            f"<td class='l'>{html.escape(str(c))}</td>"
            if j == 0
            else f"<td>{html.escape(str(c))}</td>"
            for j, c in enumerate(r)
        )
        + "</tr>"
        for r in rows
    )
    return f"<table><tr>{h}</tr>{body}</table>"


def _params_html(res) -> str:
    rows = [
        (n, f"{p.value:.5g}", "—" if p.stderr is None else f"{p.stderr:.3g}", p.unit)
        for n, p in res.params.items()
    ]
    out = f"<h3>{html.escape(res.model)}</h3>" + _table(
        ("parameter", "value", "stderr", "unit"), rows
    )
    out += "".join(f"<p class='warn'>⚠ {html.escape(w)}</p>" for w in res.warnings)
    return out


def _comparison_html(cmp_) -> str:
    rows = [
        (
            m.model,
            m.k,
            _f(m.metrics["rmse"]),
            _f(m.metrics["nrmse"], 3),
            f"{m.metrics['aic']:.1f}",
            f"{m.metrics['bic']:.1f}",
            f"{cmp_.delta_bic(m.model):.1f}",
            _f(m.metrics["cv_rmse"]),
        )
        for m in cmp_.models
    ]
    return (
        "<h2>Comparison</h2>"
        + _table(("model", "k", "rmse", "nrmse", "AIC", "BIC", "ΔBIC", "CV rmse"), rows)
        + f"<p>best (lowest BIC): <b>{html.escape(cmp_.best)}</b></p>"
    )


def _diagnosis_html(d) -> str:
    cls = "ok" if d.adequate else "bad"
    out = [
        f"<h2>Diagnosis of {html.escape(d.model)}</h2>",
        f"<p>rmse {_f(d.metrics['rmse'])}, CV rmse {_f(d.metrics['cv_rmse'])}, "
        f"BIC {d.metrics['bic']:.1f}. Verdict: <b class='{cls}'>{html.escape(d.verdict)}</b>"
        + (f" — next model: <code>{html.escape(d.suggested_model)}</code>" if d.top else "")
        + "</p>",
        "<h3>Where it fails</h3><ul>",
    ]
    out += [f"<li>{html.escape(r.sentence())}</li>" for r in d.where]
    out.append("</ul><h3>Candidate effects</h3>")
    rows = [
        (
            ("✔ " if f.counts else "") + f.effect,
            f"{f.delta_bic:.1f}",
            _f(f.rmse_after),
            _f(f.cv_rmse_after),
            "—" if not math.isfinite(f.cv_gain) else f"{-100 * f.cv_gain:+.1f} %",
        )
        for f in d.tested
    ]
    out.append(_table(("effect", "ΔBIC", "rmse after", "CV rmse after", "CV change"), rows))
    out.append(
        "<p>A finding (✔) needs ΔBIC &lt; −10 and the cross-validated rmse down by "
        "at least 2 %.</p><ul>"
    )
    out += [f"<li><b>{html.escape(f.effect)}</b>: {html.escape(f.evidence)}</li>" for f in d.tested]
    out += [f"<li>{html.escape(n)}: not tested — {html.escape(w)}</li>" for n, w in d.skipped]
    out.append("</ul>")
    return "".join(out)


def render_html(obj, title: str | None = None) -> str:
    """The report of a Comparison, Diagnosis or Explanation as one HTML string."""
    kind = kind_of(obj)
    parts = []
    if kind == "comparison":
        title = title or "aotfit compare"
        parts.append(_comparison_html(obj))
    elif kind == "diagnosis":
        title = title or f"aotfit diagnose {obj.model}"
        parts.append(_diagnosis_html(obj))
    elif kind == "explanation":
        title = title or "aotfit explain"
        rows = [
            (
                s.model,
                s.k,
                _f(s.rmse),
                _f(s.cv_rmse),
                "—" if s.delta_bic is None else f"{s.delta_bic:.1f}",
                s.added or "—",
            )
            for s in obj.steps
        ]
        parts.append(
            "<h2>Steps</h2>" + _table(("model", "k", "rmse", "CV rmse", "ΔBIC", "added"), rows)
        )
        parts += [
            f"<p><b>{html.escape(s.added)}</b>: {html.escape(s.evidence)}</p>"
            for s in obj.steps
            if s.added
        ]
        parts.append(
            f"<p>verdict: <b>{html.escape(obj.verdict)}</b> "
            f"(final model {html.escape(obj.final_model)})</p>"
        )
        parts += [_diagnosis_html(d) for d in obj.diagnoses]
    else:
        raise TypeError(f"no report for {type(obj).__name__}")
    data = _data_of(obj)
    logs = ", ".join(html.escape(f"{lg.path} ({lg.kind}, {lg.n_rows} rows)") for lg in data.logs)
    parts.insert(0, f"<p>logs: {logs}; target: {data.target}; mode: {data.mode}</p>")
    for stem, caption, fig in figures(obj):
        b64 = base64.b64encode(_png(fig)).decode("ascii")
        parts.append(
            f"<figure><img id='fig-{stem}' alt='{html.escape(caption)}' "
            f"src='data:image/png;base64,{b64}'><figcaption>{html.escape(caption)}"
            f"</figcaption></figure>"
        )
    parts.append("<h2>Parameters</h2>")
    parts += [_params_html(res) for _, res in _fits_of(obj)]
    return (
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>"
        f"{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>{''.join(parts)}</body></html>"
    )


def write_report(obj, path: str | Path, title: str | None = None) -> Path:
    """Write the self-contained HTML report of ``obj`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_html(obj, title), encoding="utf-8")
    return path
