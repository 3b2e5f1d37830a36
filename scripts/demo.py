#!/usr/bin/env python
"""The main job on the bundled data (``make demo``).

1. Fit and diagnose every steel–fluid–rock combination of ``datasets/logs``
   into a fresh SQLite database: ``stribeck`` on the three tribometer replicates
   jointly, then ``aotfit diagnose`` from that fit (the replicate scatter tested
   first, as a nuisance), and the refit with the model the diagnosis asks for
   (``stribeck+replicate+viscous`` on the water-based muds, for example);
   ``dahl`` on the shaker logs where a combination has them. The combinations
   run on a local Dask cluster of ``--workers`` processes; the database is
   written in this process. One combination's diagnosis (``--diagnose``) is
   written as an HTML report.
2. ΔWOB table for all 12 combinations on the JHW-X case, each with the model its
   diagnosis asked for (stribeck where it found stribeck adequate), with the
   model-form band, an HTML report and a bar chart (runs on ``--workers``
   threads).
3. A sweep of oscillator force amplitude × frequency for one combination
   (G105/OBM/shale), on the same Dask cluster, with a heat map.
4. An index page linking the reports.

Usage: ``python scripts/demo.py [--out demo-out] [--full]``. ``--full`` is the
full-length version: it regenerates the tribometer logs with the real protocol
(13 stages × 180 s), draws 20 parameter sets per combination for the ΔWOB
intervals, and sweeps a 5 × 5 grid (about an hour on 2 cores).
"""

from __future__ import annotations

import argparse
import html
import json
import math
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "datasets" / "wells" / "jhw-x.toml"
DIAGNOSE_COMBO = "G105/WBM/shale"
#: the sweep's combination; an OBM one: its runs settle in 15-19 s simulated, a WBM
#: one's (with the viscous term its diagnosis asks for) in 45-57 s (docs/performance.md)
SWEEP_COMBO = "G105/OBM/shale"


def _say(msg: str) -> None:
    print(msg, flush=True)


def _described(logs) -> list[dict]:
    return [lg.describe() | {"meta": dict(lg.meta)} for lg in logs]


def fit_and_diagnose(combo: str, paths: list[str], seed: int, report: str | None) -> dict:
    """One combination's tribometer logs: the stribeck fit, its diagnosis, the refit asked for.

    Runs on a Dask worker; returns plain data (the fits as ``to_dict()``) for the
    database, which only the main process writes.
    """
    from aotfit.diagnose import diagnose
    from aotfit.identify import fit
    from aotfit.logs import read_log

    from aotsim.field.band import UNDETECTED_TERMS

    t0 = time.perf_counter()
    logs = [read_log(p) for p in paths]
    base = fit("stribeck", logs, seed=seed)
    diag = diagnose("stribeck", logs, seed=seed, apply=True, base=base)
    # the refits of terms the diagnosis tested and did not count, whose detection limit
    # the model-form band runs (aotsim.field.psets.undetected_fits)
    untold = [
        f.fit.to_dict()
        for f in diag.tested
        if not f.counts and not f.nuisance and f.fit is not None and f.effect in UNDETECTED_TERMS
    ]
    if report:
        from aotfit.report import write_report

        write_report(diag, report, title=f"Diagnosis of stribeck on {combo}")
    return {
        "combo": combo,
        "logs": _described(logs),
        "base": base.to_dict(),
        "refit": diag.applied.to_dict() if diag.applied is not None else None,
        "untold": untold,
        "verdict": diag.verdict,
        "nuisance": [f.effect for f in diag.nuisance],
        "findings": [
            (f.effect, f.delta_bic, f.rmse_before, f.rmse_after) for f in diag.findings[:3]
        ],
        "where": [r.sentence() for r in diag.where[:2]],
        "elapsed_s": time.perf_counter() - t0,
    }


def fit_shaker(combo: str, paths: list[str], seed: int) -> dict:
    """``dahl`` on one combination's shaker logs (on a Dask worker)."""
    from aotfit.identify import fit
    from aotfit.logs import read_log

    logs = [read_log(p) for p in paths]
    res = fit("dahl", logs, seed=seed)
    return {"combo": combo, "logs": _described(logs), "fit": res.to_dict()}


def fit_all(logs_dir: Path, db_path: Path, seed: int, client, out: Path) -> tuple:
    """Fit and diagnose every combination on ``client``'s workers; store every fit.

    Returns the parameter-table rows; per combination, the id of the fit the ΔWOB
    table uses (the diagnosed refit, or the stribeck fit when it is adequate); and
    the workers' results by (combination, log kind).
    """
    from dask.distributed import as_completed

    from aotfit.db import Database
    from aotfit.logs import read_log

    groups: dict[tuple[str, str], list[str]] = defaultdict(list)
    for kind in ("tribometer", "shaker"):
        for path in sorted((logs_dir / kind).glob("*.csv")):
            groups[(read_log(path).combo, kind)].append(str(path))
    futures = []
    for (combo, kind), paths in sorted(groups.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        if kind == "tribometer":
            report = out / f"diagnose_{combo.replace('/', '_')}.html"
            report = str(report) if combo == DIAGNOSE_COMBO else None
            futures.append(client.submit(fit_and_diagnose, combo, paths, seed, report))
        else:
            futures.append(client.submit(fit_shaker, combo, paths, seed))
    done = {}
    for fut in as_completed(futures):
        r = fut.result()
        kind = "tribometer" if "base" in r else "shaker"
        done[(r["combo"], kind)] = r
        if kind == "tribometer":
            model = r["refit"]["model"] if r["refit"] else "stribeck"
            top = f"ΔBIC {r['findings'][0][1]:.0f}" if r["findings"] else ""
            if r["nuisance"]:
                top += " (scatter)"
            _say(
                f"  {r['combo']:<22} {r['verdict']:<18} {top:<22} -> {model}  "
                f"({r['elapsed_s']:.1f} s)"
            )
    rows, chosen = [], {}
    with Database(db_path) as db:  # written here, in one order, whatever the finishing order
        for (combo, kind), r in sorted(done.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            # the undetected-term refits first: the chosen fit stays the latest of its combination
            docs = [r["fit"]] if kind == "shaker" else [*r["untold"], r["base"], r["refit"]]
            for doc in docs:
                if doc is None:
                    continue
                fid = db.record_fit(doc, r["logs"])
                rows.append({"id": fid, "combo": combo, "kind": kind, "doc": doc})
                if kind == "tribometer":
                    chosen[combo] = fid  # the refit, recorded after the base, when there is one
    return rows, chosen, done


def param_table(rows: list[dict]) -> str:
    names = ["mu_c", "mu_s", "v_s", "delta", "c_v", "sigma0", "alpha"]
    head = f"{'id':>3}  {'combination':<22} {'model':<26}" + "".join(f"{n:>21}" for n in names)
    lines = [head + f"{'rmse [N]':>10}", "-" * (len(head) + 10)]
    for r in sorted(rows, key=lambda r: (r["combo"], r["kind"] != "tribometer", r["id"])):
        p = r["doc"]["params"]
        cells = []
        for n in names:
            if n not in p:
                cells.append(" " * 21)
                continue
            v, se = p[n]["value"], p[n]["stderr"]
            cells.append(f"{(f'{v:.4g} ± {se:.2g}' if se is not None else f'{v:.4g} ± -'):>21}")
        lines.append(
            f"{r['id']:>3}  {r['combo']:<22} {r['doc']['model']:<26}"
            + "".join(cells)
            + f"{r['doc']['metrics']['rmse']:>10.4f}"
        )
    return "\n".join(lines)


def diagnosis_summary(done: dict) -> str:
    """The diagnosed combination's findings and where stribeck fails, as printed lines."""
    r = done[(DIAGNOSE_COMBO, "tribometer")]
    lines = [f"  verdict for stribeck on {DIAGNOSE_COMBO}: {r['verdict']}"]
    if r["nuisance"]:
        lines.append(f"    nuisance: {', '.join(r['nuisance'])} (kept while the terms are tested)")
    for effect, dbic, before, after in r["findings"]:
        lines.append(f"    {effect}: ΔBIC {dbic:.0f}, rmse {before:.4g} → {after:.4g} N")
    lines += [f"    {w}" for w in r["where"]]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description="Run aotkit's main job on the bundled data.")
    ap.add_argument("--out", default="demo-out", help="output folder")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--full", action="store_true", help="the full-length version (about 1 h)")
    ap.add_argument("--workers", type=int, default=2, help="Dask workers (and threads for ΔWOB)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    stamps: list[tuple[str, float]] = []
    logs_dir = ROOT / "datasets" / "logs"
    if args.full:
        import subprocess

        logs_dir = out / "logs-full"
        _say(f"[0/4] full-length logs (13 stages × 180 s) -> {logs_dir}")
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
    for old in out.glob("diagnose_*.html"):
        old.unlink()

    from dask.distributed import Client

    from aotsim.field.runner import local_cluster

    cluster = local_cluster(args.workers)
    client = Client(cluster)
    stamps.append(("start-up", time.perf_counter() - t0))
    try:
        _say(
            f"[1/4] fitting and diagnosing every combination in {logs_dir} "
            f"({args.workers} Dask workers) into {db_path}"
        )
        rows, chosen, done = fit_all(logs_dir, db_path, args.seed, client, out)
        _say("\n" + param_table(rows) + "\n")
        _say(diagnosis_summary(done))
        from aotfit.db import Database

        with Database(db_path) as db:
            (out / "parameter_sets.json").write_text(db.export("json", all_fits=True) + "\n")
        stamps.append(("fits and diagnoses", time.perf_counter() - t0))

        _say("[2/4] ΔWOB for every combination on JHW-X (the model each diagnosis asked for)")
        from aotsim.case import load_case
        from aotsim.cli.field import format_wob_table, write_wob_report
        from aotsim.field.combos import combo_wob
        from aotsim.field.psets import fit_id, read_sets

        case = load_case(CASE)
        src = read_sets(str(db_path), None)
        sets = {c: next(s for s in src.every[c] if fit_id(s) == fid) for c, fid in chosen.items()}
        table = combo_wob(
            case,
            sets,
            samples=20 if args.full else 0,
            seed=args.seed,
            workers=args.workers,
            scheduler="threads",  # in this process: no data to ship for 12 runs and their bands
            progress=sys.stderr.isatty(),
            competing={c: src.competing(c, s) for c, s in sets.items()},
            undetected={c: src.undetected(c, s) for c, s in sets.items()},
        )
        _say(format_wob_table(table))
        (out / "wob.json").write_text(json.dumps(table.to_dict(), indent=2) + "\n")
        wob_html = write_wob_report(table, out / "wob.html")
        stamps.append(("ΔWOB table", time.perf_counter() - t0))

        n = 5 if args.full else 3
        _say(f"[3/4] sweep: force amplitude × frequency ({n} × {n}) for {SWEEP_COMBO}")
        from aotsim.field.sweep import parse_vary, plot_sweep, sweep

        varies = [
            parse_vary(f"oscillator.force_amplitude=10kN:50kN:{n}"),
            parse_vary(f"oscillator.frequency=8Hz:24Hz:{n}"),
        ]
        res = sweep(
            case,
            varies,
            {SWEEP_COMBO: sets[SWEEP_COMBO]},
            scheduler=cluster.scheduler_address,
            out=out / "sweep.csv",
            progress=sys.stderr.isatty(),
        )
        stamps.append(("sweep", time.perf_counter() - t0))
    finally:
        client.close()
        cluster.close()
    pngs = plot_sweep(res, out / "sweep-plots")
    best = res.best()[SWEEP_COMBO]
    osc = case.oscillator
    here = next(
        r
        for r in res.rows
        if math.isclose(r["oscillator.force_amplitude"], osc.force_amplitude)
        and math.isclose(r["oscillator.frequency"], osc.frequency)
    )
    row = next(r for r in table.rows if r.combo == SWEEP_COMBO)
    _say(
        f"  at the table's tool ({osc.force_amplitude / 1e3:.0f} kN, {osc.frequency:.0f} Hz): "
        f"ΔWOB {here['delta_wob_net_N'] / 1e3:.1f} kN net, "
        f"{here['delta_wob_static_to_dynamic_N'] / 1e3:.1f} kN static→dynamic (the table: "
        f"{row.indices['net_N'] / 1e3:.1f} / {row.indices['static_to_dynamic_N'] / 1e3:.1f} kN)"
    )
    _say(
        f"  best of the grid: ΔWOB {best['delta_wob_net_N'] / 1e3:.1f} kN net, "
        f"{best['delta_wob_static_to_dynamic_N'] / 1e3:.1f} kN static→dynamic at "
        f"{best['oscillator.force_amplitude'] / 1e3:.0f} kN, {best['oscillator.frequency']:.0f} Hz"
        " (another tool than the table's)"
    )

    _say("[4/4] index page")
    diag_html = out / f"diagnose_{DIAGNOSE_COMBO.replace('/', '_')}.html"
    links = [
        (f"Diagnosis of stribeck on {DIAGNOSE_COMBO}", diag_html.name),
        ("Parameter sets (JSON)", "parameter_sets.json"),
        ("ΔWOB table", wob_html.name),
        ("ΔWOB table (JSON)", "wob.json"),
        ("Sweep results (CSV)", "sweep.csv"),
    ]
    links += [(f"Sweep heat map {p.stem}", f"sweep-plots/{p.name}") for p in pngs]
    items = "".join(f"<li><a href='{html.escape(h)}'>{html.escape(t)}</a></li>" for t, h in links)
    (out / "index.html").write_text(
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>aotkit demo</title></head>"
        f"<body><h1>aotkit demo</h1><ul>{items}</ul></body></html>\n",
        encoding="utf-8",
    )
    total = time.perf_counter() - t0
    prev = 0.0
    parts = []
    for name, t in stamps:
        parts.append(f"{name} {t - prev:.0f} s")
        prev = t
    _say(f"\ndone in {total:.0f} s ({', '.join(parts)}). Outputs in {out.resolve()}:")
    _say(f"  {out / 'index.html'}  (links every report)")
    _say(f"  {db_path}  (parameter database)")


if __name__ == "__main__":
    main()
