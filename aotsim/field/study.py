"""The study's statements about ΔWOB, checked against this model's answers.

The study reports, for its 30 kN, 16 Hz tool on JHW-X (``datasets/wells/jhw-x-study.toml``
states its model literally), a handful of findings. Each :class:`Statement` here is one
of them, read as a test that a set of ΔWOB values passes or fails; :func:`check_table`
applies the ones a ΔWOB table can decide (one row per combination) under both readings
of the index (:mod:`aotsim.solver.wob`), :func:`check_ratio` and :func:`check_rising`
the two that need runs with the tool's force or frequency changed.

Readings that are ours, not the study's words, are said in each statement's ``reading``:
"others 2–10 kN" counts every combination but G105/OBM/shale; "shale ordering per fluid"
is read as shale giving the largest ΔWOB of the three rocks for each steel and fluid (the
study's top combination is on shale); "S135 slightly below G105" as the median over the
fluid–rock pairs of S135's change against G105 lying within 0 to −10 % (pair by pair it
cannot hold together with the other statements: G105/OBM/shale at 17.7 kN and every other
combination at 2–10 kN put S135/OBM/shale at least 44 % below it); "the study's order of
magnitude" for the top value is 10–30 kN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

__all__ = [
    "TOP_COMBO",
    "TOP_VALUE_N",
    "Verdict",
    "check_table",
    "check_ratio",
    "check_rising",
]

#: the study's largest combination and its ΔWOB [N]
TOP_COMBO = "G105/OBM/shale"
TOP_VALUE_N = 17.7e3
#: the study's range for every other combination [N]
OTHERS_N = (2e3, 10e3)
#: "the study's order of magnitude" for the top value [N] (our reading)
ORDER_N = (10e3, 30e3)
#: "slightly below": S135 within this fraction under G105 (our reading)
SLIGHTLY = 0.10
INDICES = ("net", "static_to_dynamic")


@dataclass(frozen=True)
class Verdict:
    """One statement of the study under one index: what this model gives, held or not."""

    statement: str
    reading: str
    index: str
    model: str
    held: bool
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "statement": self.statement,
            "reading": self.reading,
            "index": self.index,
            "model": self.model,
            "held": self.held,
            "reason": self.reason,
        }


def _kn(x: float) -> str:
    return f"{x / 1e3:.1f} kN"


def _values(rows: Sequence[Mapping[str, Any]], index: str) -> dict[str, float]:
    """combo -> ΔWOB [N] under ``index`` from wob rows (``to_dict()`` form)."""
    out = {}
    for r in rows:
        v = (r.get("indices") or {}).get(f"{index}_N")
        if v is not None:
            out[str(r["combo"])] = float(v)
    return out


def _split(combo: str) -> tuple[str, str, str]:
    steel, fluid, rock = combo.split("/")
    return steel, fluid, rock


def check_table(rows: Sequence[Mapping[str, Any]]) -> list[Verdict]:
    """The statements a ΔWOB table decides, under each index (rows as ``ComboRow.to_dict()``).

    A statement that needs a combination the table lacks is reported as not held, with
    the missing combinations named.
    """
    out: list[Verdict] = []
    for index in INDICES:
        val = _values(rows, index)
        out += _top(val, index) + _others(val, index) + _pairs(val, index)
    return out


def _top(val: Mapping[str, float], index: str) -> list[Verdict]:
    s1 = "G105/OBM/shale gives the largest ΔWOB"
    s2 = "its ΔWOB is 17.7 kN"
    if TOP_COMBO not in val:
        why = f"no {TOP_COMBO} row"
        return [
            Verdict(s1, "of all combinations in the table", index, "-", False, why),
            Verdict(s2, "within 10–30 kN (the study's order of magnitude)", index, "-", False, why),
        ]
    best = max(val, key=val.get)
    g105 = {c: v for c, v in val.items() if c.startswith("G105/")}
    best_g = max(g105, key=g105.get)
    top = val[TOP_COMBO]
    held1 = best == TOP_COMBO
    reason1 = "" if held1 else f"the largest is {best} ({_kn(val[best])})"
    if not held1 and best_g == TOP_COMBO:
        reason1 += f"; {TOP_COMBO} is the largest of the G105 rows"
    held2 = ORDER_N[0] <= top <= ORDER_N[1]
    reason2 = "" if held2 else f"{_kn(top)}, {top / TOP_VALUE_N:.1f}× the study's"
    return [
        Verdict(s1, "of all combinations in the table", index, f"{best} {_kn(val[best])}", held1,
                reason1),
        Verdict(s2, "within 10–30 kN (the study's order of magnitude)", index, _kn(top), held2,
                reason2),
    ]  # fmt: skip


def _others(val: Mapping[str, float], index: str) -> list[Verdict]:
    s = "the other combinations give 2–10 kN"
    rest = {c: v for c, v in val.items() if c != TOP_COMBO}
    if not rest:
        return [Verdict(s, "every combination but G105/OBM/shale", index, "-", False, "no rows")]
    lo, hi = min(rest.values()), max(rest.values())
    held = OTHERS_N[0] <= lo and hi <= OTHERS_N[1]
    out = [c for c, v in rest.items() if not OTHERS_N[0] <= v <= OTHERS_N[1]]
    reason = "" if held else f"{len(out)} of {len(rest)} outside"
    return [
        Verdict(s, "every combination but G105/OBM/shale", index,
                f"{lo / 1e3:.1f}–{hi / 1e3:.1f} kN", held, reason)
    ]  # fmt: skip


def _pairs(val: Mapping[str, float], index: str) -> list[Verdict]:
    """OBM > WBM, shale first per fluid, S135 slightly below G105."""
    out = []
    # OBM > WBM for each steel and rock
    pairs = [(c, c.replace("/OBM/", "/WBM/")) for c in val if "/OBM/" in c]
    pairs = [(o, w) for o, w in pairs if w in val]
    bad = [f"{o.replace('/OBM', '')}: {_kn(val[o])} vs {_kn(val[w])}" for o, w in pairs
           if not val[o] > val[w]]  # fmt: skip
    out.append(
        Verdict("OBM gives more ΔWOB than WBM", "for every steel and rock in the table", index,
                f"{len(pairs) - len(bad)} of {len(pairs)} pairs", bool(pairs) and not bad,
                "; ".join(bad) if bad else ("" if pairs else "no OBM/WBM pairs"))
    )  # fmt: skip
    # shale the largest rock, per steel and fluid
    groups: dict[tuple[str, str], dict[str, float]] = {}
    for c, v in val.items():
        steel, fluid, rock = _split(c)
        groups.setdefault((steel, fluid), {})[rock] = v
    full = {k: g for k, g in groups.items() if len(g) == 3}
    bad = [f"{s}/{f}: {max(g, key=g.get)}" for (s, f), g in sorted(full.items())
           if max(g, key=g.get) != "shale"]  # fmt: skip
    out.append(
        Verdict("shale gives the most ΔWOB of the three rocks",
                "for each steel and fluid (the study's top is on shale)", index,
                f"{len(full) - len(bad)} of {len(full)} groups", bool(full) and not bad,
                ("largest: " + "; ".join(bad)) if bad else ("" if full else "no full group"))
    )  # fmt: skip
    # S135 slightly below G105
    pairs = [(c, c.replace("G105/", "S135/")) for c in val if c.startswith("G105/")]
    pairs = [(g, s) for g, s in pairs if s in val]
    rel = sorted((val[s] - val[g]) / val[g] for g, s in pairs if val[g] != 0)
    med = (rel[(len(rel) - 1) // 2] + rel[len(rel) // 2]) / 2 if rel else float("nan")
    held = bool(rel) and -SLIGHTLY <= med <= 0.0
    out.append(
        Verdict("S135 gives slightly less than G105", "the median change of S135 against G105 "
                "over the fluid–rock pairs within 0 to −10 %", index,
                f"median {med:+.1%} ({rel[0]:+.1%} … {rel[-1]:+.1%})" if rel else "-", held,
                "" if held else (f"median {med:+.1%}" if rel else "no G105/S135 pairs"))
    )  # fmt: skip
    return out


def check_ratio(
    base: Mapping[str, float], force: Mapping[str, float], freq: Mapping[str, float], k: float
) -> list[Verdict]:
    """ "The tool's force matters more than its frequency": ΔWOB with F_0 × k against f × k.

    Each argument maps an index name to ΔWOB [N] (``SimResult.indices`` without ``_N``).
    """
    out = []
    for index in INDICES:
        b, f, w = base[index], force[index], freq[index]
        held = (f - b) > (w - b)
        out.append(
            Verdict(
                "the tool's force raises ΔWOB more than its frequency",
                f"F_0 × {k:g} against f × {k:g} on {TOP_COMBO}",
                index,
                f"F_0: {b / 1e3:.1f} → {f / 1e3:.1f} kN; f: → {w / 1e3:.1f} kN",
                held,
                "" if held else "the frequency raises it more",
            )
        )
    return out


def check_rising(series: Sequence[tuple[float, Mapping[str, float]]]) -> list[Verdict]:
    """ "Higher frequency helps a little": ΔWOB rises at each step of ``[(f, {index: N})]``."""
    out = []
    fs = [f for f, _ in series]
    for index in INDICES:
        ys = [v[index] for _, v in series]
        drops = [
            f"{fs[i]:g} → {fs[i + 1]:g} Hz" for i in range(len(ys) - 1) if not ys[i + 1] > ys[i]
        ]
        out.append(
            Verdict(
                "ΔWOB rises with the tool's frequency",
                f"at each step of {', '.join(f'{f:g}' for f in fs)} Hz on {TOP_COMBO}",
                index,
                " / ".join(f"{y / 1e3:.1f}" for y in ys) + " kN",
                not drops,
                ("falls " + ", ".join(drops)) if drops else "",
            )
        )
    return out
