#!/usr/bin/env python
"""The study's statements beside what its case gives (docs/validation.md, "Against the study").

Runs ``datasets/wells/jhw-x-study.toml`` (the study's model stated literally) with the
parameter sets of the demo's ΔWOB table (default ``tests/aotsim/data/diagnosed_fits.json``:
each combination with the model the diagnosis asks for), without the band:

* all twelve combinations (one run each gives both readings of the index);
* G105/OBM/shale with F_0 × 1.5 and with f × 1.5 (force against frequency);
* G105/OBM/shale at 8, 24 and 32 Hz (with the table's 16 Hz: the frequency trend);
* G105/OBM/shale with the 30 kN read as peak-to-peak (F_0 = 15 kN).

Each statement is checked under both readings (:mod:`aotsim.field.study`). The results go
to ``tests/aotsim/data/against_study.json``; the table between the
``<!-- study:begin -->`` / ``<!-- study:end -->`` markers of docs/validation.md is
rendered from that file (:func:`render`), and ``tests/aotsim/test_study.py`` checks both:
the page against the file, and the file against a fresh run of G105/OBM/shale.

Usage: ``.venv/bin/python scripts/against_study.py [--params FILE] [--threads 2]``
(17 JHW-X runs at Δs = 0.6 m: about 8 min on two cores).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "datasets" / "wells" / "jhw-x-study.toml"
PARAMS = ROOT / "tests" / "aotsim" / "data" / "diagnosed_fits.json"
OUT = ROOT / "tests" / "aotsim" / "data" / "against_study.json"
DOC = ROOT / "docs" / "validation.md"
BEGIN, END = "<!-- study:begin -->", "<!-- study:end -->"
TOP = "G105/OBM/shale"
#: the extra runs of the top combination: label -> case overrides
EXTRA = {
    "force x1.5": {"oscillator.force_amplitude": "45 kN"},
    "frequency x1.5": {"oscillator.frequency": "24 Hz"},
    "8 Hz": {"oscillator.frequency": "8 Hz"},
    "32 Hz": {"oscillator.frequency": "32 Hz"},
    "peak-to-peak": {"oscillator.force_amplitude": "15 kN"},
}


def _indices(row) -> dict[str, float]:
    """``{"net": N, "static_to_dynamic": N}`` from a runner result row."""
    return {
        "net": row["delta_wob_net_N"],
        "static_to_dynamic": row["delta_wob_static_to_dynamic_N"],
    }


def measure(params: Path, threads: int) -> dict:
    """Run everything and return the document written to ``OUT``."""
    from aotsim.case import load_case
    from aotsim.field.combos import combo_wob
    from aotsim.field.psets import read_sets
    from aotsim.field.runner import Task, execute

    t0 = time.perf_counter()
    case = load_case(CASE)
    src = read_sets(None, str(params))
    table = combo_wob(case, src.latest, band=False, scheduler="threads", workers=threads)
    rows = [{"combo": r.combo, "model": r.model, "indices": dict(r.indices)} for r in table.rows]
    tasks = [Task(i, TOP, over, "OBM", src.latest[TOP]) for i, over in enumerate(EXTRA.values())]
    res = execute(case, tasks, scheduler="threads", workers=threads)
    extra = {label: _indices(res[i]) for i, label in enumerate(EXTRA)}
    base = next(
        {k[: -len("_N")]: v for k, v in r["indices"].items()} for r in rows if r["combo"] == TOP
    )
    p2p = extra.pop("peak-to-peak")
    return {
        "case": str(CASE.relative_to(ROOT)),
        "params": str(params.resolve().relative_to(ROOT)) if params.resolve().is_relative_to(ROOT)
        else str(params),
        "rows": rows,
        "top": {"combo": TOP, "base": base, **extra},
        "peak_to_peak": {"force_amplitude_N": 15e3, **p2p},
        "elapsed_s": time.perf_counter() - t0,
    }  # fmt: skip


def judge(doc: dict) -> list:
    """Every statement of :mod:`aotsim.field.study` on the measured numbers of ``doc``."""
    from aotsim.field.study import check_ratio, check_rising, check_table

    top = doc["top"]
    verdicts = check_table(doc["rows"])
    verdicts += check_ratio(top["base"], top["force x1.5"], top["frequency x1.5"], 1.5)
    by_f = [(8.0, top["8 Hz"]), (16.0, top["base"]), (24.0, top["frequency x1.5"])]
    return verdicts + check_rising(by_f + [(32.0, top["32 Hz"])])


def render(doc: dict) -> str:
    """The Markdown between the markers: one row per statement, both readings side by side."""
    by: dict[str, dict] = {}
    for v in (v.to_dict() for v in judge(doc)):
        by.setdefault(v["statement"], {"reading": v["reading"]})[v["index"]] = v
    lines = [
        f"`{doc['case']}` with the sets of `{doc['params']}`, no band "
        "(`scripts/against_study.py`; `tests/aotsim/test_study.py` checks this table against "
        "the file it is rendered from, and that file against a fresh run).",
        "",
        "| the study | read as | net: this case | | static→dynamic: this case | | why not |",
        "|---|---|---|---|---|---|---|",
    ]
    for statement, d in by.items():
        n, s = d["net"], d["static_to_dynamic"]
        why = "; ".join(
            f"{k}: {v['reason']}"
            for k, v in (("net", n), ("static→dynamic", s))
            if v["reason"] and not v["held"]
        )
        lines.append(
            f"| {statement} | {d['reading']} | {n['model']} | {'held' if n['held'] else 'not held'}"
            f" | {s['model']} | {'held' if s['held'] else 'not held'} | {why} |"
        )
    p = doc["peak_to_peak"]
    lines += [
        "",
        f"The 30 kN read as peak-to-peak (F_0 = 15 kN, `--set oscillator.force_amplitude=15kN`): "
        f"{TOP} {p['net'] / 1e3:.1f} kN net, {p['static_to_dynamic'] / 1e3:.1f} kN "
        "static→dynamic.",
    ]
    return "\n".join(lines) + "\n"


def updated(text: str, doc: dict) -> str:
    """``text`` with the block between the markers replaced by :func:`render`."""
    i, j = text.index(BEGIN), text.index(END)
    return text[: i + len(BEGIN)] + "\n" + render(doc) + text[j:]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=PARAMS)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--doc-only", action="store_true", help="re-render the page from --out")
    a = ap.parse_args()
    if a.doc_only:
        doc = json.loads(a.out.read_text(encoding="utf-8"))
    else:
        doc = measure(a.params, a.threads)
        a.out.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {a.out} ({doc['elapsed_s']:.0f} s)")
    DOC.write_text(updated(DOC.read_text(encoding="utf-8"), doc), encoding="utf-8")
    print(f"wrote {DOC}")
    print(render(doc))


if __name__ == "__main__":
    main()
