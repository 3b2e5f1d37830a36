#!/usr/bin/env python
"""Fit each bundled combination with the model ``aotfit diagnose`` asks for (issue 9, finding c).

For every steel–fluid–rock combination of ``datasets/logs/tribometer``:

1. ``aotfit diagnose`` from ``stribeck`` on each replicate alone (the joint
   diagnosis of the three is dominated by their level scatter, docs/diagnostics.md);
2. the model asked for by the majority of the replicates (the suggested model of a
   replicate whose verdict is not ``adequate``, else ``stribeck``);
3. that model fitted to the three replicates jointly, stored in a fresh SQLite
   database; before it, for each term of :data:`aotsim.field.band.UNDETECTED_TERMS`
   (viscous) that a replicate's diagnosis tested and did not count, the model plus that
   term fitted jointly too (the refit whose detection limit the model-form band runs,
   :func:`aotsim.field.psets.undetected_fits`; recorded first, so the chosen model stays
   the latest fit of the combination); all exported (``aotfit db export --all``) with
   each set's replicate verdicts under ``provenance.extra.diagnosis`` and the fitted
   speed range (the largest |v| of the fitted logs) as ``constants.v_max``; every log
   path in it relative to the repository (the database keeps the paths of the machine
   that fitted, a golden file must not: a clone elsewhere has no such folder).

The export is ``tests/aotsim/data/diagnosed_fits.json`` (read by
``tests/aotsim/test_validation.py::test_c_with_the_models_the_diagnosis_asks_for``).
Usage: ``nice .venv/bin/python scripts/diagnosed_fits.py [--out FILE]`` (about 10 min
on two shared cores).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "aotsim" / "data" / "diagnosed_fits.json"


def annotate(doc: dict, verdicts: dict[str, list[dict]] | None = None) -> dict:
    """Add each set's fitted speed range (``constants.v_max``) and the verdicts.

    The range is what ``aotsim`` compares the wall's sliding speed with
    (:func:`aotsim.field.flags.fitted_range`); ``aotfit fit`` does not record it yet, so it is
    read here from the fitted logs: their largest |v|.
    """
    import numpy as np

    from aotfit.logs import read_log

    for s in doc["sets"]:
        combo = f"{s['steel']}/{s['fluid']}/{s['rock']}"
        speeds = np.concatenate(
            [np.abs(read_log(ROOT / "datasets" / "logs" / "tribometer" / Path(lg["path"]).name).v)
             for lg in s["provenance"]["logs"]]
        )  # fmt: skip
        s["constants"] = {"v_max": float(np.max(speeds))}
        if verdicts is not None:
            s["provenance"].setdefault("extra", {})["diagnosis"] = verdicts[combo]
    return doc


def relative_paths(node, root: Path = ROOT):
    """Every ``"path"`` value under ``root`` made relative to it (POSIX form), in place.

    The export carries each fitted log's path as the fitting machine saw it (absolute);
    a golden file holds the repository-relative path instead. Paths outside ``root`` are
    left as they are. Returns ``node``.
    """
    if isinstance(node, dict):
        for key, value in node.items():
            if key == "path" and isinstance(value, str) and Path(value).is_absolute():
                try:
                    node[key] = Path(value).resolve().relative_to(root.resolve()).as_posix()
                except ValueError:
                    pass
            else:
                relative_paths(value, root)
    elif isinstance(node, list):
        for item in node:
            relative_paths(item, root)
    return node


def main() -> None:
    from aotfit.db import Database
    from aotfit.diagnose import diagnose
    from aotfit.identify import fit
    from aotfit.logs import read_log
    from aotsim.field.band import UNDETECTED_TERMS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    groups: dict[str, list] = defaultdict(list)
    for path in sorted((ROOT / "datasets" / "logs" / "tribometer").glob("*.csv")):
        log = read_log(path)
        groups[log.combo].append((path, log))
    verdicts: dict[str, list[dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        db_path = Path(tmp) / "fits.sqlite"
        with Database(db_path) as db:
            for combo, items in sorted(groups.items()):
                t0 = time.perf_counter()
                rows = []
                untold: set[str] = set()
                for path, log in items:
                    d = diagnose("stribeck", [log], seed=args.seed)
                    untold |= {
                        f.effect
                        for f in d.tested
                        if not f.counts and not f.nuisance and f.effect in UNDETECTED_TERMS
                    }
                    top = d.top
                    rows.append(
                        {
                            "log": path.name,
                            "verdict": d.verdict,
                            "suggested_model": d.suggested_model,
                            "top": None
                            if top is None
                            else {"effect": top.effect, "delta_bic": top.delta_bic},
                        }
                    )
                spec = Counter(r["suggested_model"] for r in rows).most_common(1)[0][0]
                logs = [lg for _, lg in items]
                described = [lg.describe() | {"meta": dict(lg.meta)} for lg in logs]
                for term in sorted(untold - set(spec.split("+"))):
                    db.record_fit(fit(f"{spec}+{term}", logs, seed=args.seed), described)
                res = fit(spec, logs, seed=args.seed)
                db.record_fit(res, described)
                verdicts[combo] = rows
                print(
                    f"{combo:<22} {spec:<18} "
                    + ", ".join(f"{r['log']}: {r['verdict']}" for r in rows)
                    + f"  ({time.perf_counter() - t0:.0f} s)",
                    flush=True,
                )
            doc = json.loads(db.export("json", all_fits=True))
    annotate(doc, verdicts)
    relative_paths(doc)
    doc["note"] = (
        "Each bundled combination fitted with the model aotfit diagnose asks for, starting "
        "from stribeck on each replicate (scripts/diagnosed_fits.py)."
    )
    Path(args.out).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
