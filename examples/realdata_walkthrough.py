"""The identify -> diagnose loop on a real reciprocating test, read exactly as published.

The file is FrictionModels.jl's example data (MIT), bundled as published in
``datasets/real/`` (see its README for the source and the licence notice):
42 579 rows at 200 Hz, tab-separated, ``Time [s]  Normal [uN]  Position [mm]
Friction [uN]``, with the friction force recorded in the opposite sign to aotkit's
convention. This script does what ``aotfit explain FILE --model coulomb`` does:

1. reads the file (``--force-sign auto`` notices the sign and flips it);
2. diagnoses Coulomb, adds the top finding, refits, and repeats until the verdict is
   ``adequate`` or ``--max-steps`` terms were added;
3. writes the text of every diagnosis, an HTML report and the PNG figures into OUT.

The figures in ``docs/diagnostics.md`` ("A real log") come from this script.

Run: ``python examples/realdata_walkthrough.py [OUT_DIR] [--max-steps N]``
(default ``realdata-out``, 3 steps).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from aotfit.diagnose import explain
from aotfit.logs import read_log
from aotfit.report import format_diagnosis, format_step, write_pngs, write_report

REPO = Path(__file__).resolve().parents[1]
FILE = REPO / "datasets" / "real" / "frictionmodels_test_data_2.txt"


def main(out: Path, max_steps: int) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    log = read_log(FILE)  # exactly what `aotfit explain FILE` reads
    for w in log.warnings:
        print(f"reader: {w}")
    ex = explain(
        "coulomb", [log], max_steps=max_steps, on_step=lambda s: print(format_step(s), flush=True)
    )
    for i, d in enumerate(ex.diagnoses, start=1):
        print(f"===== diagnosis {i}: --model {d.model}")
        print(format_diagnosis(d))
        write_pngs(d, out / f"diag{i}_{d.model.replace('+', '_')}")
    write_report(ex, out / "explain.html")
    write_pngs(ex, out / "explain")
    return {
        "flipped": bool(log.provenance.get("sign", {}).get("flipped")),
        "steps": [(s.model, round(s.rmse, 4)) for s in ex.steps],
        "verdict": ex.verdict,
    }


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", type=Path, default=Path("realdata-out"))
    ap.add_argument("--max-steps", type=int, default=3)
    a = ap.parse_args()
    print(main(a.out, a.max_steps))
