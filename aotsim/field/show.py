"""How the field answer's results show themselves in a notebook: HTML tables (no script,
nothing to execute), short text, and data frames with units in the column names.

:class:`~aotsim.field.combos.WobTable`, :class:`~aotsim.field.sweep.SweepResult` and
:class:`~aotsim.solver.wob.SimResult` call these from ``_repr_html_``, ``__repr__`` and
``to_pandas``; their ``.plot()`` draws with :mod:`aotsim.field.figures` /
:mod:`aotsim.solver.figures`, the functions the HTML report and ``--plots`` use.
"""

from __future__ import annotations

import math
from typing import Any

from aotfit.htmlout import html_table

__all__ = ["html_table", "wob_frame", "wob_html", "wob_text", "sweep_frame", "sweep_html"]


#: the SI symbol of the base-unit strings a swept key carries (``Vary.unit``)
_SI = {
    "kilogram * meter / second ** 2": "N",
    "1 / second": "Hz",
    "meter": "m",
    "meter / second": "m/s",
    "kilogram / second ** 2": "N/m",
    "kilogram": "kg",
    "second": "s",
    "meter ** 3 / second": "m³/s",
    "kilogram / meter ** 3": "kg/m³",
    "kilogram / second": "N·s/m",
    "kilogram / meter / second": "Pa·s",
    "": "-",
}


def _kn(x: float | None, digits: int = 1) -> str | None:
    return None if x is None or not math.isfinite(x) else f"{x / 1e3:.{digits}f}"


# --------------------------------------------------------------------------- wob table
def wob_frame(table: Any):
    """One row per combination, SI units in the column names (``delta_wob [N]`` …)."""
    import pandas as pd

    recs = []
    for r in table.rows:
        band = r.band or {}
        recs.append(
            {
                "combo": r.combo,
                "model": r.model,
                "fit_id": r.fit_id,
                "index": r.index,
                "delta_wob [N]": r.delta_wob_N,
                "net [N]": r.indices.get("net_N"),
                "static_to_dynamic [N]": r.indices.get("static_to_dynamic_N"),
                "interval_low [N]": r.delta_wob_lo_N,
                "interval_high [N]": r.delta_wob_hi_N,
                "band_low [N]": band.get("low_N"),
                "band_high [N]": band.get("high_N"),
                "vibration_length [m]": r.vibration_length_m,
                "friction_pre [N]": r.friction_pre_N,
                "friction_avg [N]": r.friction_avg_N,
                "hookload_avg [N]": r.hookload_avg_N,
                "flags": ",".join(r.flags),
            }
        )
    return pd.DataFrame.from_records(recs).set_index("combo") if recs else pd.DataFrame()


def wob_html(table: Any) -> str:
    """The ΔWOB rows in kN with both indices, interval, band and flags."""
    rows = [
        (
            r.combo,
            r.model,
            _kn(r.delta_wob_N, 2),
            _kn(r.indices.get("net_N")),
            _kn(r.indices.get("static_to_dynamic_N")),
            None
            if r.delta_wob_lo_N is None
            else f"{_kn(r.delta_wob_lo_N)}–{_kn(r.delta_wob_hi_N)}",
            None if r.band is None else f"{_kn(r.band['low_N'])}–{_kn(r.band['high_N'])}",
            ", ".join(r.flags),
        )
        for r in table.rows
    ]
    index = table.rows[0].index if table.rows else "net"
    notes = [f"missing (no fit): {', '.join(table.missing)}"] if table.missing else []
    notes += [f"{r.combo}: {n}" for r in table.rows for n in r.notes]
    return html_table(
        ["combination", "model", f"ΔWOB [kN] ({index})", "net [kN]", "static→dynamic [kN]",
         "90 % [kN]", "band [kN]", "flags"],
        rows,
        f"ΔWOB per combination on {table.case}",
        notes[:20] + ([f"… {len(notes) - 20} more notes in .to_dict()"] if len(notes) > 20 else []),
    )  # fmt: skip


def wob_text(table: Any) -> str:
    """A line that fits a screen: the case, the rows, the ΔWOB range and what is missing."""
    if not table.rows:
        return f"WobTable({table.case}: no rows; missing {len(table.missing)})"
    vals = [r.delta_wob_N for r in table.rows]
    flagged = sum(bool(r.flags) for r in table.rows)
    return (
        f"WobTable({table.case}: {len(table.rows)} combinations, ΔWOB {min(vals) / 1e3:.1f}–"
        f"{max(vals) / 1e3:.1f} kN ({table.rows[0].index}), {flagged} flagged, "
        f"{len(table.missing)} missing)"
    )


# --------------------------------------------------------------------------- sweep
def sweep_frame(result: Any):
    """One row per point: the swept keys (SI), ``delta_wob [N]`` and both indices."""
    import pandas as pd

    keys = [v.key for v in result.varies]
    recs = []
    for r in result.rows:
        recs.append(
            {"combo": r["combo"]}
            | {f"{k} [{_SI.get(v.unit, v.unit)}]": r[k] for k, v in zip(keys, result.varies)}
            | {
                "delta_wob [N]": r.get("delta_wob_N"),
                "net [N]": r.get("delta_wob_net_N"),
                "static_to_dynamic [N]": r.get("delta_wob_static_to_dynamic_N"),
                "vibration_length [m]": r.get("vibration_length_m"),
                "wall_speed [m/s]": r.get("wall_speed_m_s"),
            }
        )
    return pd.DataFrame.from_records(recs)


def sweep_html(result: Any) -> str:
    """The best point per combination and the size of the sweep."""
    from aotsim.field.figures import axis_label, display

    best = result.best()
    rows = []
    for combo, r in best.items():
        where = ", ".join(f"{axis_label(v)} {r[v.key] * display(v)[0]:g}" for v in result.varies)
        rows.append((combo, where, _kn(r.get("delta_wob_N")), _kn(r.get("delta_wob_net_N")),
                     _kn(r.get("delta_wob_static_to_dynamic_N"))))  # fmt: skip
    return html_table(
        ["combination", "best point", f"ΔWOB [kN] ({result.index})", "net [kN]",
         "static→dynamic [kN]"],
        rows,
        f"sweep of {result.case}: {len(result.rows)} points ({result.skipped} resumed), "
        f"{', '.join(v.key for v in result.varies)}",
    )  # fmt: skip
