#!/usr/bin/env python
"""The main job on the bundled data (``make demo``).

1. Fit every steel–fluid–rock combination of ``datasets/logs`` into a fresh
   SQLite database: ``stribeck`` on the three tribometer replicates jointly,
   ``dahl`` on the shaker logs where a combination has them.
2. Diagnose report for one combination (G105/OBM/shale, starting from stribeck).
3. ΔWOB table for all 12 combinations on the JHW-X case (the latest stribeck fit
   of each), with an HTML report and a bar chart (runs on ``--workers`` threads).
4. A sweep of oscillator force amplitude × frequency for one combination, on a
   local Dask cluster, with a heat map.
5. An index page linking the reports.

Usage: ``python scripts/demo.py [--out demo-out] [--full]``. ``--full`` is the
full-length version: it regenerates the tribometer logs with the real protocol
(13 stages × 180 s), draws 20 parameter sets per combination for the ΔWOB
intervals, and sweeps a 5 × 5 grid (about an hour on 2 cores).
"""

from __future__ import annotations

import argparse
import html
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "datasets" / "wells" / "jhw-x.toml"
DIAGNOSE_COMBO = "G105/OBM/shale"


def _say(msg: str) -> None:
    print(msg, flush=True)


def fit_all(logs_dir: Path, db_path: Path, seed: int) -> list[dict]:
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
        for (combo, kind), logs in sorted(
            groups.items(), key=lambda kv: (kv[0][1] != "shaker", kv[0][0])
        ):
            spec = "stribeck" if kind == "tribometer" else "dahl"
            res = fit(spec, logs, seed=seed, progress=sys.stderr.isatty())
            doc = res.to_dict()
            fit_id = db.record_fit(res, [lg.describe() | {"meta": dict(lg.meta)} for lg in logs])
            rows.append({"id": fit_id, "combo": combo, "kind": kind, "doc": doc})
            _say(
                f"  fitted {spec:<9} {combo:<22} {len(logs)} {kind} logs "
                f"rmse {res.metrics['rmse']:.3f} N  ({res.elapsed_s:.1f} s)"
            )
    return rows


def param_table(rows: list[dict]) -> str:
    names = ["mu_c", "mu_s", "v_s", "delta", "sigma0", "alpha"]
    head = f"{'id':>3}  {'combination':<22} {'model':<13}" + "".join(f"{n:>21}" for n in names)
    lines = [head + f"{'rmse [N]':>10}", "-" * (len(head) + 10)]
    for r in sorted(rows, key=lambda r: (r["combo"], r["kind"] != "tribometer")):
        p = r["doc"]["params"]
        cells = []
        for n in names:
            if n not in p:
                cells.append(" " * 21)
                continue
            v, se = p[n]["value"], p[n]["stderr"]
            cells.append(f"{(f'{v:.4g} ± {se:.2g}' if se is not None else f'{v:.4g} ± -'):>21}")
        lines.append(
            f"{r['id']:>3}  {r['combo']:<22} {r['doc']['model']:<13}"
            + "".join(cells)
            + f"{r['doc']['metrics']['rmse']:>10.4f}"
        )
    return "\n".join(lines)


def diagnose_report(logs_dir: Path, out: Path, seed: int) -> Path | None:
    """Diagnosis of stribeck on one combination's tribometer logs, as an HTML report."""
    from aotfit.diagnose import diagnose
    from aotfit.logs import read_log

    steel, fluid, rock = DIAGNOSE_COMBO.split("/")
    logs = [
        read_log(p)
        for p in sorted((logs_dir / "tribometer").glob(f"{steel}_{fluid}_{rock}_r*.csv"))
    ]
    diag = diagnose("stribeck", logs, seed=seed, apply=True)
    _say(f"  verdict for stribeck on {DIAGNOSE_COMBO}: {diag.verdict}")
    for f in diag.findings[:3]:
        _say(
            f"    {f.effect}: ΔBIC {f.delta_bic:.0f}, "
            f"rmse {f.rmse_before:.4g} → {f.rmse_after:.4g} N"
        )
    for r in diag.where[:2]:
        _say(f"    {r.sentence()}")
    from aotfit.report import write_report

    path = out / f"diagnose_{steel}_{fluid}_{rock}.html"
    write_report(diag, path, title=f"Diagnosis of stribeck on {DIAGNOSE_COMBO}")
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description="Run aotkit's main job on the bundled data.")
    ap.add_argument("--out", default="demo-out", help="output folder")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--full", action="store_true", help="the full-length version (about 1 h)")
    ap.add_argument("--workers", type=int, default=2, help="Dask workers for the sweep")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    logs_dir = ROOT / "datasets" / "logs"
    if args.full:
        import subprocess

        logs_dir = out / "logs-full"
        _say(f"[0/5] full-length logs (13 stages × 180 s) -> {logs_dir}")
        subprocess.run(
            [
                sys.executable,
                str(ROOT / "scripts" / "make_datasets.py"),
                "--out",
                str(logs_dir),
                "--stage-duration",
                "180",
            ],
            check=True,
        )
    db_path = out / "aotfit.sqlite"
    for suffix in ("", "-wal", "-shm"):
        Path(str(db_path) + suffix).unlink(missing_ok=True)

    _say(f"[1/5] fitting the logs in {logs_dir} into {db_path}")
    rows = fit_all(logs_dir, db_path, args.seed)
    _say("\n" + param_table(rows) + "\n")
    from aotfit.db import Database

    with Database(db_path) as db:
        (out / "parameter_sets.json").write_text(db.export("json", all_fits=True) + "\n")

    _say(f"[2/5] diagnosing stribeck on {DIAGNOSE_COMBO}")
    diag_html = diagnose_report(logs_dir, out, args.seed)

    _say("[3/5] ΔWOB for every combination on JHW-X (latest stribeck fit of each)")
    from aotsim.case import load_case
    from aotsim.cli_field import format_wob_table, load_sets, write_wob_report
    from aotsim.combos import combo_wob

    case = load_case(CASE)
    sets, _ = load_sets(str(db_path), None, "stribeck")
    table = combo_wob(
        case,
        sets,
        samples=20 if args.full else 0,
        seed=args.seed,
        workers=args.workers,
        scheduler="threads",  # no cluster to start for 12 runs and their bands
        progress=sys.stderr.isatty(),
        model="stribeck",
    )
    _say(format_wob_table(table))
    (out / "wob.json").write_text(json.dumps(table.to_dict(), indent=2) + "\n")
    wob_html = write_wob_report(table, out / "wob.html")

    n = 5 if args.full else 3
    _say(f"[4/5] sweep: force amplitude × frequency ({n} × {n}) for {DIAGNOSE_COMBO}")
    from aotsim.sweep import parse_vary, plot_sweep, sweep

    varies = [
        parse_vary(f"oscillator.force_amplitude=10kN:50kN:{n}"),
        parse_vary(f"oscillator.frequency=8Hz:24Hz:{n}"),
    ]
    res = sweep(
        case,
        varies,
        {DIAGNOSE_COMBO: sets[DIAGNOSE_COMBO]},
        workers=args.workers,
        out=out / "sweep.csv",
        progress=sys.stderr.isatty(),
    )
    pngs = plot_sweep(res, out / "sweep-plots")
    best = res.best()[DIAGNOSE_COMBO]
    _say(
        f"  best: ΔWOB {best['delta_wob_N'] / 1e3:.1f} kN at "
        f"{best['oscillator.force_amplitude'] / 1e3:.0f} kN, {best['oscillator.frequency']:.0f} Hz"
    )

    _say("[5/5] index page")
    links = [
        ("Parameter sets (JSON)", "parameter_sets.json"),
        ("ΔWOB table", wob_html.name),
        ("ΔWOB table (JSON)", "wob.json"),
        ("Sweep results (CSV)", "sweep.csv"),
    ]
    if diag_html:
        links.insert(0, (f"Diagnosis of stribeck on {DIAGNOSE_COMBO}", diag_html.name))
    links += [(f"Sweep heat map {p.stem}", f"sweep-plots/{p.name}") for p in pngs]
    items = "".join(f"<li><a href='{html.escape(h)}'>{html.escape(t)}</a></li>" for t, h in links)
    (out / "index.html").write_text(
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>aotkit demo</title></head>"
        f"<body><h1>aotkit demo</h1><ul>{items}</ul></body></html>\n",
        encoding="utf-8",
    )
    _say(f"\ndone in {time.perf_counter() - t0:.0f} s. Outputs in {out.resolve()}:")
    _say(f"  {out / 'index.html'}  (links every report)")
    _say(f"  {db_path}  (parameter database)")


if __name__ == "__main__":
    main()
