"""Plain-text reports for the terminal: fit results, term tables, generic tables.

Built apart from the numbers (free functions on the dicts that ``to_dict()``
and the database return), so the CLI only prints.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Sequence


def _num(x: Any, digits: int = 5) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def format_table(rows: Sequence[dict], columns: Sequence[str]) -> str:
    """Fixed-width table of ``rows`` (dicts) with the given columns."""
    cells = [[_num(r.get(c)) for c in columns] for r in rows]
    widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
    line = "  ".join(c.ljust(w) for c, w in zip(columns, widths))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(out)


def format_fit(doc: dict) -> str:
    """A readable report of one fit: parameters ± stderr with units, metrics, warnings."""
    head = f"model {doc['model']}  ({doc.get('method', '?')}, seed {doc.get('seed', '?')})"
    if doc.get("fit_id") is not None or doc.get("id") is not None:
        head += f"  fit id {doc.get('fit_id', doc.get('id'))}"
    lines = [head]
    if not doc.get("success", True):
        lines.append(f"NOT CONVERGED: {doc.get('message', '')}")
    logs = doc.get("logs", [])
    if logs:
        lines.append(f"logs ({len(logs)}):")
        for lg in logs:
            combo = "/".join(str(lg.get(k) or "?") for k in ("steel", "fluid", "rock"))
            lines.append(
                f"  {lg.get('path')}  [{lg.get('kind')}, {combo}, {lg.get('n_rows', '?')} rows]"
            )
            if lg.get("unused_columns"):
                lines.append(f"    not used: {', '.join(lg['unused_columns'])}")
    lines.append("parameters:")
    width = max((len(n) for n in doc["params"]), default=4)
    for name, p in doc["params"].items():
        se = p.get("stderr")
        rel = f"  ({100 * se / abs(p['value']):.2g} %)" if se is not None and p["value"] else ""
        pm = f" ± {_num(se, 3)}" if se is not None else " ± -"
        unit = "" if p.get("unit") in ("-", None) else f" {p['unit']}"
        lines.append(f"  {name.ljust(width)} = {_num(p['value'], 6)}{pm}{unit}{rel}")
    m = doc.get("metrics", {})
    unit = "-" if doc.get("target", "force") == "coefficient" else "N"
    lines.append(
        "metrics: rmse {} {}, nrmse {}, r2 {}, AIC {}, BIC {}, n {}".format(
            _num(m.get("rmse")),
            unit,
            _num(m.get("nrmse")),
            _num(m.get("r2"), 6),
            _num(m.get("aic"), 7),
            _num(m.get("bic"), 7),
            _num(m.get("n")),
        )
    )
    if doc.get("level_kind") == "force":
        lines.append("friction levels: forces in N (no normal force known)")
    if doc.get("restarts") is not None:
        lines.append(
            f"global search: {doc['restarts']} local refinements, {doc.get('agree', '?')} "
            "reached the best rmse (within 0.1 %)"
        )
    sign = doc.get("sign") or {}
    if sign.get("flipped"):
        share = sign.get("positive_work_share")
        pct = f" (positive-work share {100 * share:.0f} %)" if share is not None else ""
        lines.append(f"sign: the friction force was flipped to aotkit's convention{pct}")
    if doc.get("elapsed_s") is not None:
        lines.append(f"time: {doc['elapsed_s']:.2f} s, {doc.get('nfev', '?')} model evaluations")
    warns = doc.get("warnings") or []
    lines.append("warnings: none" if not warns else "warnings:")
    lines += [f"  - {w}" for w in warns]
    return "\n".join(lines)


def format_terms(terms: Iterable) -> str:
    """Table of friction terms: role, formula, and each parameter with unit and bounds."""
    out = []
    for t in terms:
        role = t.role + (f" ({t.stage})" if t.stage else "")
        out.append(f"{t.name}  [{role}]{'' if t.builtin else '  (user term)'}")
        out.append(f"    {t.summary}")
        for p in t.params:
            scale = ", log scale" if p.log else ""
            out.append(
                f"    {p.name:<8} [{p.unit}]  default {p.default:g}, "
                f"bounds [{p.lower:g}, {p.upper:g}]{scale}  {p.doc}"
            )
    return "\n".join(out)
