"""Plain text of the diagnosis results: comparison tables, the diagnosis, explain steps."""

from __future__ import annotations

import math


def _f(x: float, digits: int = 4) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def format_comparison(cmp_) -> str:
    """The comparison table as text."""
    rows = [
        f"{'model':28s} {'k':>3s} {'rmse':>10s} {'nrmse':>9s} {'AIC':>11s} {'BIC':>11s} "
        f"{'ΔBIC':>9s} {'CV rmse':>10s}"
    ]
    for m in cmp_.models:
        mt = m.metrics
        rows.append(
            f"{m.model:28s} {m.k:3d} {_f(mt['rmse']):>10s} {_f(mt['nrmse'], 3):>9s} "
            f"{mt['aic']:11.1f} {mt['bic']:11.1f} {cmp_.delta_bic(m.model):9.1f} "
            f"{_f(mt['cv_rmse']):>10s}"
        )
    rows.append(f"best (lowest BIC): {cmp_.best}")
    for m in cmp_.models:
        for w in m.warnings:
            rows.append(f"warning [{m.model}]: {w}")
    return "\n".join(rows)


def format_diagnosis(d, next_command: str | None = None) -> str:
    """The diagnosis as text: metrics, where it fails, candidates, verdict, next step."""
    mt = d.metrics
    out = [
        f"model {d.model}: rmse {_f(mt['rmse'])}, nrmse {_f(mt['nrmse'], 3)}, "
        f"BIC {mt['bic']:.1f}, CV rmse {_f(mt['cv_rmse'])}",
    ]
    if d.warnings:
        out += ["", "warnings:"] + [f"  - {w}" for w in d.warnings]
    out += ["", "where it fails:"]
    out += [f"  {r.sentence()}" for r in d.where]
    out += ["", "candidate effects (a finding needs ΔBIC < -10 and the CV rmse down >= 2 %):"]
    out += format_candidates(d.candidates())
    if d.nuisance:
        out.append("  (n: a nuisance, kept in the model while the others were tested)")
    out += ["", f"verdict: {d.verdict}"]
    for nz in d.nuisance:
        out.append(f"replicate scatter: {nz.signature.text if nz.signature else nz.evidence}")
    if d.top is not None:
        out.append(f"next: add {d.top.effect} -> {d.top.suggested_model}")
        if next_command:
            out.append(f"      {next_command}")
    if d.applied is not None:
        a = d.applied.metrics
        out += [
            "",
            f"applied {d.applied.model}:",
            f"  rmse {_f(mt['rmse'])} -> {_f(a['rmse'])}, BIC {mt['bic']:.1f} -> {a['bic']:.1f}",
        ]
        for name, p in d.applied.params.items():
            se = f" ± {p.stderr:.3g}" if p.stderr is not None else ""
            unit = "" if p.unit == "-" else f" {p.unit}"
            out.append(f"  {name:8s} {p.value:.5g}{se}{unit}")
    return "\n".join(out)


def format_candidates(rows, indent: str = "  ") -> list[str]:
    """The candidate table (:meth:`aotfit.diagnose.Diagnosis.candidates`) as text lines.

    A tested candidate takes two lines (its scores; its residual signature) and a third
    when it does not count (the reason); a candidate not tested one line with the reason.
    The JSON of ``--json`` is the same rows, so the two say the same.
    """
    out = []
    for c in rows:
        if not c["tested"]:
            out.append(f"{indent}  {c['effect']:14s} not tested: {c['reason']}")
            continue
        mark = ("n" if c["nuisance"] else "*") if c["counted"] else " "
        cv = c["cv_rmse_after"]
        before = _cv_before(c)
        cv_text = "—" if cv is None else f"{_f(cv)}{before}"
        out.append(
            f"{indent}{mark} {c['effect']:14s} ΔBIC {c['delta_bic']:10.1f}  "
            f"rmse {_f(c['rmse_after'])}  CV rmse {cv_text}"
        )
        out.append(f"{indent}    {c['signature'] or c['evidence']}")
        if not c["counted"]:
            out.append(f"{indent}    not counted: {c['reason']}")
    return out


def _cv_before(c) -> str:
    gain = c.get("cv_gain")
    return "" if gain is None else f" ({-100 * gain:+.1f} %)"


def format_step(s) -> str:
    """One line of :func:`aotfit.diagnose.explain` output."""
    if s.added is None:
        return f"{s.model}: rmse {_f(s.rmse)}, CV rmse {_f(s.cv_rmse)} (start)"
    return (
        f"{s.model}: rmse {_f(s.rmse)}, CV rmse {_f(s.cv_rmse)}, ΔBIC {s.delta_bic:.1f} "
        f"— added {s.added}: {s.evidence}"
    )
