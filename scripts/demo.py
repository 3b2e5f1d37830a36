#!/usr/bin/env python
"""The main job on the bundled data (``make demo``).

1. Fit every steel–fluid–rock combination of ``datasets/logs``: ``stribeck`` on
   the three tribometer replicates jointly, and ``dahl`` on the shaker logs
   where a combination has them, into a fresh SQLite database.
2. Print the fitted parameter table and export the parameter sets (JSON) that
   the drill-string solver reads.

Usage: ``python scripts/demo.py [--out demo-out] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _fit_all(logs_dir: Path, db_path: Path, seed: int) -> list[dict]:
    from aotfit.db import Database
    from aotfit.identify import fit
    from aotfit.logs import read_log

    groups: dict[tuple[str, str], list] = defaultdict(list)
    for kind in ("tribometer", "shaker"):
        for path in sorted((logs_dir / kind).glob("*.csv")):
            log = read_log(path)
            groups[(log.combo, kind)].append(log)
    rows = []
    with Database(db_path) as db:
        for (combo, kind), logs in sorted(groups.items()):
            spec = "stribeck" if kind == "tribometer" else "dahl"
            res = fit(spec, logs, seed=seed, progress=sys.stderr.isatty())
            doc = res.to_dict()
            descs = [lg.describe() | {"meta": dict(lg.meta)} for lg in logs]
            fit_id = db.record_fit(doc, descs)
            rows.append({"id": fit_id, "combo": combo, "kind": kind, "doc": doc})
            print(f"  fitted {spec:<9} {combo:<22} {len(logs)} {kind} logs "
                  f"rmse {res.metrics['rmse']:.3f} N  ({res.elapsed_s:.1f} s)", flush=True)
    return rows


def _table(rows: list[dict]) -> str:
    names = ["mu_c", "mu_s", "v_s", "delta", "sigma0", "alpha"]
    head = f"{'id':>3}  {'combination':<22} {'model':<13}" + "".join(f"{n:>22}" for n in names)
    lines = [head + f"{'rmse [N]':>10}", "-" * (len(head) + 10)]
    for r in rows:
        p = r["doc"]["params"]
        cells = []
        for n in names:
            if n not in p:
                cells.append(f"{'':>22}")
                continue
            v, se = p[n]["value"], p[n]["stderr"]
            txt = f"{v:.4g} ± {se:.2g}" if se is not None else f"{v:.4g} ± -"
            cells.append(f"{txt:>22}")
        lines.append(f"{r['id']:>3}  {r['combo']:<22} {r['doc']['model']:<13}" + "".join(cells)
                     + f"{r['doc']['metrics']['rmse']:>10.4f}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description="Run aotkit's main job on the bundled data.")
    ap.add_argument("--out", default="demo-out", help="output folder (made fresh)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--logs", default=str(ROOT / "datasets" / "logs"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    db_path = out / "aotfit.sqlite"
    for suffix in ("", "-wal", "-shm"):
        Path(str(db_path) + suffix).unlink(missing_ok=True)
    t0 = time.perf_counter()
    print(f"[1/2] fitting the bundled logs in {args.logs} into {db_path}")
    rows = _fit_all(Path(args.logs), db_path, args.seed)
    print()
    print(_table(rows))
    print()
    from aotfit.db import Database

    with Database(db_path) as db:
        export = db.export("json", all_fits=True)
    sets_path = out / "parameter_sets.json"
    sets_path.write_text(export + "\n", encoding="utf-8")
    print(f"[2/2] parameter sets: {sets_path} ({len(json.loads(export)['sets'])} fits)")
    print(f"done in {time.perf_counter() - t0:.1f} s; outputs in {out.resolve()}")


if __name__ == "__main__":
    main()
